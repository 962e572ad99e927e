// The contact-plane gravity model (terranav/terrain/contact_plane.h).
#include "terranav/terrain/contact_plane.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "terranav/core/error.h"

namespace terranav::terrain {

void ChassisGeometry::Validate() const {
  TN_CHECK(std::isfinite(wheelbase_m) && wheelbase_m > 0, InvalidArgument,
           "ChassisGeometry.wheelbase_m=" << wheelbase_m << ": must be > 0");
  TN_CHECK(std::isfinite(track_m) && track_m > 0, InvalidArgument,
           "ChassisGeometry.track_m=" << track_m << ": must be > 0");
  TN_CHECK(max_tilt_rad > 0 && max_tilt_rad < M_PI / 2, InvalidArgument,
           "ChassisGeometry.max_tilt_rad=" << max_tilt_rad << ": must be in (0, pi/2)");
}

ContactPlaneResult SettleOnContactPlane(const HeightFunction& height_at, double x, double y,
                                        const Eigen::Vector2d& forward_xy,
                                        const ChassisGeometry& chassis) {
  chassis.Validate();
  TN_CHECK(std::isfinite(x) && std::isfinite(y), InvalidArgument,
           "SettleOnContactPlane: position (" << x << ", " << y << ") must be finite");
  TN_CHECK(forward_xy.allFinite() && forward_xy.norm() > 0, InvalidArgument,
           "SettleOnContactPlane: forward_xy (" << forward_xy.x() << ", " << forward_xy.y()
                                                << ") must be a non-zero direction");
  const Eigen::Vector2d f = forward_xy / forward_xy.norm();
  ContactPlaneResult res;
  Eigen::Matrix3d rot;
  rot << f.x(), -f.y(), 0, f.y(), f.x(), 0, 0, 0, 1;
  double a = 0;
  for (int iter = 0; iter < 4; ++iter) {
    Eigen::Matrix<double, 4, 3> design;
    Eigen::Vector4d z;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d wheel((k & 1 ? 0.5 : -0.5) * chassis.wheelbase_m,
                                  (k & 2 ? 0.5 : -0.5) * chassis.track_m, 0);
      const Eigen::Vector3d d = rot * wheel;
      const double h = height_at(x + d.x(), y + d.y());
      if (!std::isfinite(h)) {
        res.termination = ContactPlaneTermination::kOffTerrain;
        res.off_terrain_contact_xy_m = Eigen::Vector2d(x + d.x(), y + d.y());
        return res;
      }
      design.row(k) << 1, d.x(), d.y();
      z(k) = h;
    }
    const Eigen::Vector3d plane = design.colPivHouseholderQr().solve(z);  // z = a + b dx + c dy
    a = plane(0);
    const Eigen::Vector3d n = Eigen::Vector3d(-plane(1), -plane(2), 1).normalized();
    res.tilt_rad = std::acos(std::clamp(n.z(), -1.0, 1.0));
    if (res.tilt_rad > chassis.max_tilt_rad) {
      res.termination = ContactPlaneTermination::kTooSteep;
      return res;
    }
    const Eigen::Vector3d heading(f.x(), f.y(), 0);
    const Eigen::Vector3d fx = (heading - heading.dot(n) * n).normalized();
    rot.col(0) = fx;
    rot.col(1) = n.cross(fx);
    rot.col(2) = n;
  }
  res.success = true;
  res.termination = ContactPlaneTermination::kSettled;
  res.site_from_rover = Rigid3d(rot, Eigen::Vector3d(x, y, a));
  return res;
}

}  // namespace terranav::terrain
