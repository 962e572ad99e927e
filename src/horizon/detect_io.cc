// Conversions, camera angles, CSV and overlay output of the horizon detector.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "terranav/core/image_io.h"
#include "terranav/horizon/detect.h"

namespace terranav::horizon {

Image<uint8_t> ToGrey8(ImageView<const uint8_t> image) {
  const int c = image.channels();
  TN_CHECK(c == 1 || c == 3 || c == 4, InvalidArgument,
           "ToGrey8: " << c << " channels; expected 1 (grey), 3 (BGR) or 4 (BGRA)");
  Image<uint8_t> out(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y) {
    const uint8_t* p = image.row(y);
    uint8_t* o = out.row(y);
    for (int x = 0; x < image.width(); ++x) {
      if (c == 1) {
        o[x] = p[x];
      } else {
        // OpenCV's BGR2GRAY in fixed point: (B*1868 + G*9617 + R*4899 + 8192) >> 14.
        const uint8_t* q = p + x * c;
        o[x] = static_cast<uint8_t>((q[0] * 1868 + q[1] * 9617 + q[2] * 4899 + 8192) >> 14);
      }
    }
  }
  return out;
}

Image<uint8_t> ToGrey8(ImageView<const uint16_t> image) {
  const int c = image.channels();
  TN_CHECK(c == 1 || c == 3 || c == 4, InvalidArgument,
           "ToGrey8: " << c << " channels; expected 1 (grey), 3 (BGR) or 4 (BGRA)");
  Image<uint8_t> eight(image.width(), image.height(), c);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width() * c; ++x) {
      eight.row(y)[x] = static_cast<uint8_t>((image.row(y)[x] + 128) / 257);
    }
  }
  return ToGrey8(eight.view());
}

Rigid3d CameraOrientation(double azimuth_rad, double pitch_rad, double roll_rad) {
  Eigen::Matrix3d level;  // columns: camera x (east), y (down), z (north) of a camera facing north
  level << 1, 0, 0,  //
      0, 0, 1,       //
      0, -1, 0;
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(-azimuth_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d pitch = Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d roll = Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Rigid3d(Eigen::Matrix3d(yaw * level * pitch * roll), Eigen::Vector3d::Zero());
}

HorizonAngles HorizonToAngles(const HorizonDetectionResult& result, const PinholeCamera& camera,
                              const Rigid3d& world_from_camera) {
  camera.Validate("camera");
  TN_CHECK(camera.width == result.width && camera.height == result.height, InvalidArgument,
           "HorizonToAngles: camera is " << camera.width << "x" << camera.height << ", image "
                                         << result.width << "x" << result.height);
  HorizonAngles angles;
  const Eigen::Matrix3d rot = world_from_camera.RotationMatrix();
  for (size_t x = 0; x < result.rows.size(); ++x) {
    const Eigen::Vector3d ray =
        rot * camera.Unproject(Eigen::Vector2d(static_cast<double>(x), result.rows[x] - 0.5));
    angles.azimuth_rad.push_back(std::atan2(ray.x(), ray.y()));
    angles.elevation_rad.push_back(std::atan2(ray.z(), std::hypot(ray.x(), ray.y())));
  }
  return angles;
}

void WriteHorizonCsv(const std::string& path, const HorizonDetectionResult& result,
                     const HorizonAngles* angles) {
  std::ostringstream out;
  out << "column,row,confidence" << (angles ? ",azimuth_deg,elevation_deg" : "") << "\n";
  char buf[160];
  for (size_t x = 0; x < result.rows.size(); ++x) {
    std::snprintf(buf, sizeof(buf), "%zu,%.2f,%.3f", x, result.rows[x], result.confidence[x]);
    out << buf;
    if (angles) {
      std::snprintf(buf, sizeof(buf), ",%.4f,%.4f", angles->azimuth_rad[x] * 180.0 / M_PI,
                    angles->elevation_rad[x] * 180.0 / M_PI);
      out << buf;
    }
    out << "\n";
  }
  WriteFileAtomic(path, out.str());
}

Image<uint8_t> DrawHorizonOverlay(ImageView<const uint8_t> grey, const HorizonDetectionResult& r) {
  TN_CHECK(grey.channels() == 1 && grey.width() == r.width && grey.height() == r.height,
           InvalidArgument,
           "DrawHorizonOverlay: image " << grey.width() << "x" << grey.height() << "x"
                                        << grey.channels() << " does not match the result "
                                        << r.width << "x" << r.height);
  Image<uint8_t> out(grey.width(), grey.height(), 3);
  for (int y = 0; y < grey.height(); ++y) {
    for (int x = 0; x < grey.width(); ++x) {
      for (int c = 0; c < 3; ++c) out(x, y, c) = grey(x, y);
    }
  }
  for (int x = 0; x < r.width; ++x) {
    if (!r.has_sky[x] || !r.has_ground[x]) continue;
    const int k = static_cast<int>(std::lround(r.rows[x]));
    // The boundary lies between rows k-1 and k: paint both, red (BGR), brighter when confident.
    const uint8_t red = static_cast<uint8_t>(128 + 127 * r.confidence[x]);
    for (int y = k - 1; y <= k; ++y) {
      if (y < 0 || y >= r.height) continue;
      out(x, y, 0) = 0;
      out(x, y, 1) = 0;
      out(x, y, 2) = red;
    }
  }
  return out;
}

void WriteHorizonOverlayPng(const std::string& path, ImageView<const uint8_t> grey,
                            const HorizonDetectionResult& result) {
  const Image<uint8_t> overlay = DrawHorizonOverlay(grey, result);
  WriteImage(path, overlay.view());
}

}  // namespace terranav::horizon
