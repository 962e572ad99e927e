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

// Slab test; face_out: 2 axis + (0 low side, 1 high side) of the entry (or exit) face.
double HitBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Eigen::Vector3d& o,
              const Eigen::Vector3d& d, int& face_out) {
  double tmin = -kInf, tmax = kInf;
  int fmin = 0, fmax = 0;
  for (int i = 0; i < 3; ++i) {
    if (d[i] == 0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return kInf;
      continue;
    }
    double ta = (lo[i] - o[i]) / d[i], tb = (hi[i] - o[i]) / d[i];
    int fa = 2 * i, fb = 2 * i + 1;
    if (ta > tb) {
      std::swap(ta, tb);
      std::swap(fa, fb);
    }
    if (ta > tmin) {
      tmin = ta;
      fmin = fa;
    }
    if (tb < tmax) {
      tmax = tb;
      fmax = fb;
    }
  }
  if (tmax < tmin) return kInf;
  if (tmin > kMinT) {
    face_out = fmin;
    return tmin;
  }
  if (tmax > kMinT) {
    face_out = fmax;
    return tmax;
  }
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

double AnalyticScene::Intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                int* face) const {
  double t = HitPlane(*this, o, d);
  int f = std::isfinite(t) ? 0 : -1;
  for (size_t i = 0; i < rocks.size(); ++i) {
    const AnalyticRock& r = rocks[i];
    const int base = 1 + 8 * static_cast<int>(i);
    if (r.kind == AnalyticRock::Kind::kHemisphere) {
      const double th =
          HitSphere(Eigen::Vector3d(r.x_m, r.y_m, PlaneZ(r.x_m, r.y_m)), r.radius_m, o, d);
      if (th < t) {
        t = th;
        f = base;
      }
    } else {
      Eigen::Vector3d lo, hi;
      BoxBounds(*this, r, lo, hi);
      int bf = 0;
      const double tb = HitBox(lo, hi, o, d, bf);
      if (tb < t) {
        t = tb;
        f = base + 1 + bf;
      }
    }
  }
  if (face) *face = f;
  return t;
}

int AnalyticScene::FaceAt(double x_m, double y_m) const {
  int face = 0;
  double z = PlaneZ(x_m, y_m);
  for (size_t i = 0; i < rocks.size(); ++i) {
    const AnalyticRock& r = rocks[i];
    const int base = 1 + 8 * static_cast<int>(i);
    if (r.kind == AnalyticRock::Kind::kHemisphere) {
      const double rho2 = (x_m - r.x_m) * (x_m - r.x_m) + (y_m - r.y_m) * (y_m - r.y_m);
      if (rho2 < r.radius_m * r.radius_m) {
        const double zr = PlaneZ(r.x_m, r.y_m) + std::sqrt(r.radius_m * r.radius_m - rho2);
        if (zr > z) {
          z = zr;
          face = base;
        }
      }
    } else if (std::abs(x_m - r.x_m) <= r.radius_m && std::abs(y_m - r.y_m) <= r.radius_m) {
      const double zr = PlaneZ(r.x_m, r.y_m) + r.height_m;
      if (zr > z) {
        z = zr;
        face = base + 1 + 5;
      }
    }
  }
  return face;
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
        site_from_rect_left *
        Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(rig.baseline_m, 0, 0));
    pair.disparity_right_px = RenderMap(scene, rig, site_from_rect_right, rig.cx_right_px, dcx);
  }
  return pair;
}

Image<int> RenderFaces(const AnalyticScene& scene, const site::RayCastPair& pair, bool left) {
  const stereo::RectifiedRig& rig = pair.rig;
  const Rigid3d site_from_cam =
      left ? pair.site_from_rect_left
           : pair.site_from_rect_left *
                 Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(rig.baseline_m, 0, 0));
  const double cx = left ? rig.cx_left_px : rig.cx_right_px;
  Image<int> faces(rig.width, rig.height, 1, -1);
  const Eigen::Matrix3d rot = site_from_cam.RotationMatrix();
  for (int v = 0; v < rig.height; ++v) {
    for (int u = 0; u < rig.width; ++u) {
      const Eigen::Vector3d ray((u - cx) / rig.f_px, (v - rig.cy_px) / rig.f_px, 1.0);
      scene.Intersect(site_from_cam.translation(), (rot * ray).normalized(), &faces(u, v));
    }
  }
  return faces;
}

Eigen::Vector3d LeftCentre(const site::RayCastPair& pair) {
  return pair.site_from_rect_left.translation();
}

Eigen::Vector3d RightCentre(const site::RayCastPair& pair) {
  return pair.site_from_rect_left * Eigen::Vector3d(pair.rig.baseline_m, 0, 0);
}

terrain::DemGrid MakeGrid(double x0_m, double y0_m, double posting_m, int w, int h) {
  terrain::DemGrid g;
  g.x0_m = x0_m;
  g.y0_m = y0_m;
  g.posting_m = posting_m;
  g.width = w;
  g.height = h;
  return g;
}

}  // namespace terranav::testing
