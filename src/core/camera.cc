#include "terranav/core/camera.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "terranav/core/error.h"

namespace terranav {
namespace {

void CheckPositive(const std::string& name, const char* field, double v) {
  TN_CHECK(std::isfinite(v) && v > 0, InvalidArgument,
           name << "." << field << "=" << v << ": must be finite and > 0");
}
void CheckFinite(const std::string& name, const char* field, double v) {
  TN_CHECK(std::isfinite(v), InvalidArgument,
           name << "." << field << "=" << v << ": must be finite");
}

}  // namespace

void PinholeCamera::Validate(const std::string& name) const {
  // 65536 px a side is ample for any sensor and bounds every per-pixel and per-column loop.
  TN_CHECK(width > 0 && width <= 65536, InvalidArgument,
           name << ".width=" << width << ": must be in [1, 65536]");
  TN_CHECK(height > 0 && height <= 65536, InvalidArgument,
           name << ".height=" << height << ": must be in [1, 65536]");
  CheckPositive(name, "fx", fx);
  CheckPositive(name, "fy", fy);
  // A focal length from 0.01 to 1000 times the larger image side: fields of view from 177.7 down
  // to 0.057 degrees. Outside, a pinhole model is not what the numbers mean (a typing error, or
  // 1e20 and 1e-300 that overflow the projections downstream).
  const double side = std::max(width, height);
  for (const auto& [field, f] : {std::pair{"fx", fx}, std::pair{"fy", fy}}) {
    TN_CHECK(f >= 0.01 * side && f <= 1000 * side, InvalidArgument,
             name << "." << field << "=" << f << ": must be in [" << 0.01 * side << ", "
                  << 1000 * side << "] px (0.01 to 1000 times the larger image side "
                  << static_cast<int>(side) << " px)");
  }
  CheckFinite(name, "cx", cx);
  CheckFinite(name, "cy", cy);
  // The principal point within one image size of the image (cropped images put it outside, but
  // not farther than that: the optical axis would be outside the lens's field).
  TN_CHECK(cx >= -width && cx <= 2.0 * width, InvalidArgument,
           name << ".cx=" << cx << ": must be in [" << -width << ", " << 2 * width
                << "] px (within one image width of the image)");
  TN_CHECK(cy >= -height && cy <= 2.0 * height, InvalidArgument,
           name << ".cy=" << cy << ": must be in [" << -height << ", " << 2 * height
                << "] px (within one image height of the image)");
  CheckFinite(name, "distortion.k1", distortion.k1);
  CheckFinite(name, "distortion.k2", distortion.k2);
  CheckFinite(name, "distortion.p1", distortion.p1);
  CheckFinite(name, "distortion.p2", distortion.p2);
  CheckFinite(name, "distortion.k3", distortion.k3);
  // Decentring of real lenses is of order 1e-3; 0.1 is far beyond any lens the model fits.
  for (const auto& [field, p] :
       {std::pair{"distortion.p1", distortion.p1}, std::pair{"distortion.p2", distortion.p2}}) {
    TN_CHECK(std::abs(p) <= 0.1, InvalidArgument,
             name << "." << field << "=" << p << ": must be in [-0.1, 0.1]");
  }
  // Radial distortion over the image (out to the farthest corner, in normalised coordinates):
  // the radius must grow monotonically (else undistortion is not a function) and the radial
  // factor stay within [1/4, 4] (stronger lenses need a fisheye or rational model, and values
  // such as k1 = 1e6 make the rectified images black).
  double r_max = 0;
  for (double u : {-0.5, width - 0.5})
    for (double v : {-0.5, height - 0.5})
      r_max = std::max(r_max, std::hypot((u - cx) / fx, (v - cy) / fy));
  const Distortion& d = distortion;
  for (int i = 1; i <= 64; ++i) {
    const double r = r_max * i / 64.0, r2 = r * r;
    const double factor = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double slope = 1 + r2 * (3 * d.k1 + r2 * (5 * d.k2 + r2 * 7 * d.k3));
    TN_CHECK(factor >= 0.25 && factor <= 4 && slope > 0, InvalidArgument,
             name << ".distortion (k1=" << d.k1 << ", k2=" << d.k2 << ", k3=" << d.k3
                  << "): at normalised radius " << r << " inside the image the radial factor is "
                  << factor << (slope > 0 ? "" : " and the radius folds back")
                  << "; must stay in [0.25, 4] and grow with the radius");
  }
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k;
}

Eigen::Vector2d PinholeCamera::Distort(const Eigen::Vector2d& u) const {
  const Distortion& d = distortion;
  const double x = u.x(), y = u.y();
  const double r2 = x * x + y * y;
  const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
  return {x * radial + 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x),
          y * radial + d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y};
}

Eigen::Vector2d PinholeCamera::Undistort(const Eigen::Vector2d& distorted) const {
  if (distortion.IsZero()) return distorted;
  // Fixed-point iteration x <- (x_d - tangential(x)) / radial(x), as cv::undistortPoints does,
  // followed by Gauss-Newton polishing on the residual so that the round trip is exact to 1e-12.
  Eigen::Vector2d u = distorted;
  for (int i = 0; i < 20; ++i) {
    const Distortion& d = distortion;
    const double x = u.x(), y = u.y();
    const double r2 = x * x + y * y;
    const double radial = 1 + r2 * (d.k1 + r2 * (d.k2 + r2 * d.k3));
    const double dx = 2 * d.p1 * x * y + d.p2 * (r2 + 2 * x * x);
    const double dy = d.p1 * (r2 + 2 * y * y) + 2 * d.p2 * x * y;
    u = Eigen::Vector2d((distorted.x() - dx) / radial, (distorted.y() - dy) / radial);
  }
  for (int i = 0; i < 5; ++i) {
    const double h = 1e-7;
    const Eigen::Vector2d r = Distort(u) - distorted;
    if (r.norm() < 1e-15) break;
    Eigen::Matrix2d j;
    j.col(0) = (Distort(u + Eigen::Vector2d(h, 0)) - Distort(u - Eigen::Vector2d(h, 0))) / (2 * h);
    j.col(1) = (Distort(u + Eigen::Vector2d(0, h)) - Distort(u - Eigen::Vector2d(0, h))) / (2 * h);
    u -= j.inverse() * r;
  }
  return u;
}

Eigen::Vector2d PinholeCamera::Project(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d d = Distort(Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return {fx * d.x() + cx, fy * d.y() + cy};
}

Eigen::Vector3d PinholeCamera::Unproject(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d u =
      Undistort(Eigen::Vector2d((pixel.x() - cx) / fx, (pixel.y() - cy) / fy));
  return Eigen::Vector3d(u.x(), u.y(), 1.0).normalized();
}

double PinholeCamera::HorizontalFovRad() const {
  return std::atan((cx + 0.5) / fx) + std::atan((width - 0.5 - cx) / fx);
}
double PinholeCamera::VerticalFovRad() const {
  return std::atan((cy + 0.5) / fy) + std::atan((height - 0.5 - cy) / fy);
}

PinholeCamera PinholeCamera::FromFov(int width, int height, double horizontal_fov_rad) {
  TN_CHECK(
      horizontal_fov_rad > 0 && horizontal_fov_rad < M_PI, InvalidArgument,
      "PinholeCamera::FromFov horizontal_fov_rad=" << horizontal_fov_rad << ": must be in (0, pi)");
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = c.fy = (width / 2.0) / std::tan(horizontal_fov_rad / 2.0);
  c.cx = (width - 1) / 2.0;
  c.cy = (height - 1) / 2.0;
  c.Validate("PinholeCamera::FromFov");
  return c;
}

void StereoRig::Validate(const std::string& name) const {
  left.Validate(name + ".left");
  right.Validate(name + ".right");
  const Eigen::Vector3d& t = right_from_left.translation();
  TN_CHECK(t.allFinite(), InvalidArgument,
           name << ".right_from_left.translation_m has a non-finite element");
  TN_CHECK(BaselineM() > 0, InvalidArgument,
           name << ".right_from_left.translation_m: baseline must be > 0");
}

}  // namespace terranav
