// Disparity to point cloud through Q, range limit, 3x3 morphological opening, PLY writer.
#include "terranav/stereo/point_cloud.h"

#include <cmath>
#include <cstring>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {

void PointCloudOptions::Validate() const {
  TN_CHECK(max_range_m > 0 && !std::isnan(max_range_m), InvalidArgument,
           "PointCloudOptions.max_range_m=" << max_range_m << ": must be > 0");
}

void MorphologicalOpen3x3(ImageView<int16_t> d) {
  const int w = d.width(), h = d.height();
  auto valid = [&](int x, int y) {
    return x >= 0 && x < w && y >= 0 && y < h && d(x, y) != kInvalidDisparityQ4;
  };
  // Erosion: a pixel stays when its whole 3x3 neighbourhood is valid (outside counts invalid).
  Image<uint8_t> eroded(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      bool all = true;
      for (int j = -1; j <= 1 && all; ++j)
        for (int i = -1; i <= 1 && all; ++i) all = valid(x + i, y + j);
      eroded(x, y) = all ? 1 : 0;
    }
  // Dilation of the eroded mask: keep the valid pixels next to a surviving one.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (d(x, y) == kInvalidDisparityQ4) continue;
      bool any = false;
      for (int j = -1; j <= 1 && !any; ++j)
        for (int i = -1; i <= 1 && !any; ++i) {
          const int xx = x + i, yy = y + j;
          any = xx >= 0 && xx < w && yy >= 0 && yy < h && eroded(xx, yy);
        }
      if (!any) d(x, y) = kInvalidDisparityQ4;
    }
}

PointCloud DisparityToPointCloud(ImageView<const int16_t> disparity_q4, const RectifiedRig& rig,
                                 ImageView<const uint8_t> colour,
                                 const PointCloudOptions& options) {
  options.Validate();
  TN_CHECK(disparity_q4.width() == rig.width && disparity_q4.height() == rig.height,
           InvalidArgument,
           "DisparityToPointCloud: disparity "
               << disparity_q4.width() << "x" << disparity_q4.height()
               << " does not match the rig's " << rig.width << "x" << rig.height);
  if (!colour.empty())
    CheckSameSize(disparity_q4, colour, "DisparityToPointCloud(disparity, colour)");
  Image<int16_t> d = Image<int16_t>::FromView(disparity_q4);
  if (options.morphological_filter) MorphologicalOpen3x3(d);
  PointCloud cloud;
  const Eigen::Matrix4d& q = rig.Q;
  const double max_range2 = options.max_range_m * options.max_range_m;
  for (int y = 0; y < d.height(); ++y)
    for (int x = 0; x < d.width(); ++x) {
      if (d(x, y) == kInvalidDisparityQ4) continue;
      const Eigen::Vector4d p = q * Eigen::Vector4d(x, y, d(x, y) / 16.0, 1.0);
      if (!(p(3) > 0)) continue;  // at or beyond infinity
      const Eigen::Vector3d xyz = p.head<3>() / p(3);
      if (!(xyz.z() > 0) || xyz.squaredNorm() > max_range2) continue;
      cloud.points_m.push_back(xyz.cast<float>());
      std::array<uint8_t, 3> c{255, 255, 255};
      if (!colour.empty()) {
        if (colour.channels() >= 3) {
          c = {colour(x, y, 2), colour(x, y, 1), colour(x, y, 0)};
        } else {
          c = {colour(x, y), colour(x, y), colour(x, y)};
        }
      }
      cloud.rgb.push_back(c);
      cloud.pixels.push_back({x, y});
    }
  return cloud;
}

void WritePly(const std::string& path, const PointCloud& cloud) {
  TN_CHECK(
      cloud.points_m.size() == cloud.rgb.size(), InvalidArgument,
      "WritePly: " << cloud.points_m.size() << " points but " << cloud.rgb.size() << " colours");
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment terranav stereo point cloud, metres, "
      "rectified left camera frame\nelement vertex " +
      std::to_string(cloud.points_m.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nend_header\n";
  const size_t header = bytes.size();
  bytes.resize(header + cloud.points_m.size() * 15);
  char* out = bytes.data() + header;
  for (size_t i = 0; i < cloud.points_m.size(); ++i) {  // x86 and ARM hosts are little endian
    std::memcpy(out, cloud.points_m[i].data(), 12);
    std::memcpy(out + 12, cloud.rgb[i].data(), 3);
    out += 15;
  }
  WriteFileAtomic(path, bytes);
}

}  // namespace terranav::stereo
