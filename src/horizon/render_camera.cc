// Camera horizon curves from profiles: the azimuth fan a posed camera sees, and per column the
// row where the pixel ray's elevation crosses the horizon elevation of its azimuth.
#include <algorithm>
#include <cmath>
#include <limits>

#include "horizon/internal/render_stages.h"
#include "terranav/core/error.h"

namespace terranav::horizon {

namespace internal {
namespace {

double WrapTwoPi(double a) {
  a = std::fmod(a, 2 * M_PI);
  return a < 0 ? a + 2 * M_PI : a;
}
double WrapPi(double a) {
  a = WrapTwoPi(a);
  return a > M_PI ? a - 2 * M_PI : a;
}

bool SeesDirection(const PinholeCamera& cam, const Eigen::Matrix3d& camera_from_world,
                   const Eigen::Vector3d& dir) {
  const Eigen::Vector3d c = camera_from_world * dir;
  if (c.z() <= 1e-9) return false;
  const Eigen::Vector2d p = cam.Project(c);
  return p.x() >= -1 && p.y() >= -1 && p.x() <= cam.width && p.y() <= cam.height;
}

}  // namespace

CameraFan CameraAzimuthFan(const PinholeCamera& camera, const CameraPose& pose,
                           double max_step_rad) {
  const Eigen::Matrix3d wfc = pose.WorldFromCameraRotation();
  CameraFan fan;
  fan.step_rad = max_step_rad;
  const int full = static_cast<int>(std::ceil(2 * M_PI / max_step_rad - 1e-9));
  if (SeesDirection(camera, wfc.transpose(), Eigen::Vector3d::UnitZ()) ||
      SeesDirection(camera, wfc.transpose(), -Eigen::Vector3d::UnitZ())) {
    fan.start_azimuth_rad = 0;
    fan.count = full;
    return fan;
  }
  const Eigen::Vector3d axis = wfc.col(2);
  const double az_c = std::atan2(axis.x(), axis.y());
  double lo = 0, hi = 0;
  auto visit = [&](double u, double v) {
    const Eigen::Vector3d d = wfc * camera.Unproject(Eigen::Vector2d(u, v));
    const double rel = WrapPi(std::atan2(d.x(), d.y()) - az_c);
    lo = std::min(lo, rel);
    hi = std::max(hi, rel);
  };
  const int w = camera.width, h = camera.height;
  for (int u = 0; u < w; u += 8) {
    visit(u, -0.5);
    visit(u, h - 0.5);
  }
  for (int v = 0; v < h; v += 8) {
    visit(-0.5, v);
    visit(w - 0.5, v);
  }
  visit(w - 0.5, -0.5);
  visit(w - 0.5, h - 0.5);
  if (hi - lo > 1.9 * M_PI) {
    fan.start_azimuth_rad = 0;
    fan.count = full;
    return fan;
  }
  // Boundary samples every 8 px may miss an extreme by a fraction of a pixel: pad by 16 px.
  const double pad = 16.0 / std::max(camera.fx, camera.fy) + 2 * max_step_rad;
  fan.start_azimuth_rad = az_c + lo - pad;
  fan.count = std::min(full, static_cast<int>(std::ceil((hi - lo + 2 * pad) / max_step_rad)) + 1);
  return fan;
}

HorizonCurve CurveFromProfile(const PinholeCamera& camera, const CameraPose& pose,
                              const HorizonProfile& profile) {
  const Eigen::Matrix3d wfc = pose.WorldFromCameraRotation();
  const int n = static_cast<int>(profile.size());
  const bool full = profile.azimuth_step_rad * n >= 2 * M_PI - 1e-9;
  auto horizon_at = [&](double az) -> double {
    double d = WrapTwoPi(az - profile.start_azimuth_rad) / profile.azimuth_step_rad;
    // Clamped before the cast: a non-finite or huge d must never index out of the profile.
    if (!(d >= 0)) d = 0;
    d = std::min(d, static_cast<double>(n));
    int i = static_cast<int>(std::floor(d));
    double a = d - i;
    int j = i + 1;
    if (full) {
      i %= n;
      j %= n;
    } else if (i >= n - 1) {
      i = j = n - 1;
      a = 0;
    }
    const float ei = profile.elevation_rad[static_cast<size_t>(i)],
                ej = profile.elevation_rad[static_cast<size_t>(j)];
    const double hi = std::isnan(ei) ? -M_PI / 2 : ei, hj = std::isnan(ej) ? -M_PI / 2 : ej;
    return (1 - a) * hi + a * hj;
  };
  auto sky_margin = [&](double u, double v) -> double {
    const Eigen::Vector3d d = wfc * camera.Unproject(Eigen::Vector2d(u, v));
    const double el = std::atan2(d.z(), std::hypot(d.x(), d.y()));
    return el - horizon_at(std::atan2(d.x(), d.y()));
  };
  HorizonCurve out;
  out.width = camera.width;
  out.height = camera.height;
  out.eye_z_m = profile.eye_z_m;
  out.row_px.resize(static_cast<size_t>(camera.width));
  const int h = camera.height;
  for (int u = 0; u < camera.width; ++u) {
    const double f_top = sky_margin(u, 0);
    if (f_top <= 0) {
      out.row_px[static_cast<size_t>(u)] = HorizonCurve::kNoSky;
      continue;
    }
    const double f_bottom = sky_margin(u, h - 1);
    if (f_bottom > 0) {
      out.row_px[static_cast<size_t>(u)] = HorizonCurve::kNoGround;
      continue;
    }
    int lo = 0, hi = h - 1;
    double flo = f_top, fhi = f_bottom;
    while (hi - lo > 1) {
      const int mid = (lo + hi) / 2;
      const double fm = sky_margin(u, mid);
      if (fm > 0) {
        lo = mid;
        flo = fm;
      } else {
        hi = mid;
        fhi = fm;
      }
    }
    out.row_px[static_cast<size_t>(u)] = static_cast<float>(lo + flo / (flo - fhi));
  }
  SetCurveAngles(
      out, camera,
      Rigid3d(wfc, Eigen::Vector3d(pose.position.x_m, pose.position.y_m, profile.eye_z_m)));
  return out;
}

}  // namespace internal
}  // namespace terranav::horizon
