// Exact ray-surface intersection for the analytic DEM test scenes (analytic_scene.h).
#include "analytic_scene.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace terranav::testing {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMinT = 1e-9;

double HitPlane(const AnalyticScene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const double g0 = o.z() - s.PlaneZ(o.x(), o.y());
  const double gd = d.z() - s.slope_x * d.x() - s.slope_y * d.y();
  if (gd == 0) return kInf;
  const double t = -g0 / gd;
  return t > kMinT ? t : kInf;
}

double HitSphere(const Eigen::Vector3d& c, double r, const Eigen::Vector3d& o,
                 const Eigen::Vector3d& d) {
  const Eigen::Vector3d oc = o - c;
  const double b = oc.dot(d), cc = oc.squaredNorm() - r * r;
  const double disc = b * b - cc;
  if (disc < 0) return kInf;
  const double sq = std::sqrt(disc);
  const double t1 = -b - sq, t2 = -b + sq;
  if (t1 > kMinT) return t1;
  if (t2 > kMinT) return t2;
  return kInf;
}

double HitBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
              const Eigen::Vector3d& d) {
  double tmin = -kInf, tmax = kInf;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return kInf;
      continue;
    }
    double ta = (lo[i] - o[i]) / d[i], tb = (hi[i] - o[i]) / d[i];
    if (ta > tb) std::swap(ta, tb);
    tmin = std::max(tmin, ta);
    tmax = std::min(tmax, tb);
  }
  if (tmax < tmin) return kInf;
  if (tmin > kMinT) return tmin;
  if (tmax > kMinT) return tmax;
  return kInf;
}

// A box rock reaches from well below the plane (so that a tilted plane never shows under it) to
// its top.
void BoxBounds(const AnalyticScene& s, const AnalyticRock& r, Eigen::Vector3d& lo,
               Eigen::Vector3d& hi) {
  const double top = s.PlaneZ(r.x_m, r.y_m) + r.height_m;
  lo = Eigen::Vector3d(r.x_m - r.radius_m, r.y_m - r.radius_m, top - r.height_m - 10);
  hi = Eigen::Vector3d(r.x_m + r.radius_m, r.y_m + r.radius_m, top);
}

}  // namespace

double AnalyticScene::Height(double x_m, double y_m) const {
  double z = PlaneZ(x_m, y_m);
  for (const AnalyticRock& r : rocks) {
    if (r.kind == AnalyticRock::Kind::kHemisphere) {
      const double rho2 = (x_m - r.x_m) * (x_m - r.x_m) + (y_m - r.y_m) * (y_m - r.y_m);
      if (rho2 < r.radius_m * r.radius_m) {
        z = std::max(z, PlaneZ(r.x_m, r.y_m) + std::sqrt(r.radius_m * r.radius_m - rho2));
      }
    } else if (std::abs(x_m - r.x_m) <= r.radius_m && std::abs(y_m - r.y_m) <= r.radius_m) {
      z = std::max(z, PlaneZ(r.x_m, r.y_m) + r.height_m);
    }
  }
  return z;
}

double AnalyticScene::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
  double t = HitPlane(*this, o, d);
  for (const AnalyticRock& r : rocks) {
    if (r.kind == AnalyticRock::Kind::kHemisphere) {
      t = std::min(t, HitSphere(Eigen::Vector3d(r.x_m, r.y_m, PlaneZ(r.x_m, r.y_m)), r.radius_m,
                                o, d));
    } else {
      Eigen::Vector3d lo, hi;
      BoxBounds(*this, r, lo, hi);
      t = std::min(t, HitBox(lo, hi, o, d));
    }
  }
  return t;
}

bool AnalyticScene::Visible(const Eigen::Vector3d& camera_m, double x_m, double y_m) const {
  const Eigen::Vector3d p(x_m, y_m, Height(x_m, y_m));
  const Eigen::Vector3d d = p - camera_m;
  const double dist = d.norm();
  return Intersect(camera_m, d / dist) >= dist - 1e-6;
}

stereo::RectifiedRig MakeRectifiedRig(int width, int height, double f_px, double baseline_m) {
  stereo::RectifiedRig rig;
  rig.width = width;
  rig.height = height;
  rig.f_px = f_px;
  rig.cx_left_px = rig.cx_right_px = 0.5 * (width - 1);
  rig.cy_px = 0.5 * (height - 1);
  rig.baseline_m = baseline_m;
  rig.UpdateQ();
  return rig;
}

namespace {

Image<float> RenderMap(const AnalyticScene& scene, const stereo::RectifiedRig& rig,
                       const Rigid3d& site_from_cam, double cx_px, double dcx_px) {
  Image<float> map(rig.width, rig.height, 1, 0.0f);
  const Eigen::Matrix3d rot = site_from_cam.RotationMatrix();
  const Eigen::Vector3d o = site_from_cam.translation();
  const Eigen::Vector3d axis = rot.col(2);
  for (int v = 0; v < rig.height; ++v) {
    for (int u = 0; u < rig.width; ++u) {
      const Eigen::Vector3d ray_cam((u - cx_px) / rig.f_px, (v - rig.cy_px) / rig.f_px, 1.0);
      const Eigen::Vector3d dir = (rot * ray_cam).normalized();
      const double t = scene.Intersect(o, dir);
      if (!std::isfinite(t)) continue;  // sky: d = 0
      const double depth = t * dir.dot(axis);
      map(u, v) = static_cast<float>(rig.f_px * rig.baseline_m / depth + dcx_px);
    }
  }
  return map;
}

}  // namespace

site::RayCastPair RenderAnalyticPair(const AnalyticScene& scene, const stereo::RectifiedRig& rig,
                                     const Rigid3d& site_from_rect_left, bool with_right) {
  site::RayCastPair pair;
  pair.rig = rig;
  pair.site_from_rect_left = site_from_rect_left;
  const double dcx = rig.cx_left_px - rig.cx_right_px;
  pair.disparity_left_px = RenderMap(scene, rig, site_from_rect_left, rig.cx_left_px, dcx);
  if (with_right) {
    const Rigid3d site_from_rect_right =
        site_from_rect_left * Rigid3d(Eigen::Matrix3d::Identity(),
                                      Eigen::Vector3d(rig.baseline_m, 0, 0));
    pair.disparity_right_px = RenderMap(scene, rig, site_from_rect_right, rig.cx_right_px, dcx);
  }
  return pair;
}

Eigen::Vector3d LeftCentre(const site::RayCastPair& pair) {
  return pair.site_from_rect_left.translation();
}

Eigen::Vector3d RightCentre(const site::RayCastPair& pair) {
  return pair.site_from_rect_left * Eigen::Vector3d(pair.rig.baseline_m, 0, 0);
}

}  // namespace terranav::testing
