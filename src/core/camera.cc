#include "terranav/core/camera.h"

#include <cmath>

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
  TN_CHECK(width > 0, InvalidArgument, name << ".width=" << width << ": must be > 0");
  TN_CHECK(height > 0, InvalidArgument, name << ".height=" << height << ": must be > 0");
  CheckPositive(name, "fx", fx);
  CheckPositive(name, "fy", fy);
  CheckFinite(name, "cx", cx);
  CheckFinite(name, "cy", cy);
  CheckFinite(name, "distortion.k1", distortion.k1);
  CheckFinite(name, "distortion.k2", distortion.k2);
  CheckFinite(name, "distortion.p1", distortion.p1);
  CheckFinite(name, "distortion.p2", distortion.p2);
  CheckFinite(name, "distortion.k3", distortion.k3);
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
