// RayCastDem: validation, the per-pair preparation shared by every backend (double on the host,
// rounded to float once: internal/raycast_stages.h, step 0) and the backend dispatch.
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "site/internal/raycast_stages.h"
#include "terranav/core/error.h"

namespace terranav::site {

// Defaults (raycast.h), and why:
//  reference_height_m = 0: the site frame's origin is on the ground below the pan-tilt unit
//    (ARCHITECTURE.md, Conventions), so the terrain around the lander lies near z = 0; SPEC.md
//    1.4 picks the pair in which the cell "would be visible at height 0".
//  height_min_m = -4, height_max_m = 4: the search band must hold the terrain at every cell; the
//    mast is 1.5 m high and a landing site is level at the scale of the 20 m the rings cover, so
//    +-4 m holds a 20-degree slope out to 11 m and the simulator's crater rims and floors
//    (README.md, "Simulated datasets") while keeping the line short (its samples are the cost).
//  step_px = 0.5: two samples per pixel along L1; the bilinear disparity is piecewise linear
//    between pixel centres, so with at most one kink between two samples the linear refinement
//    (step 7c) is exact on a planar patch and its error elsewhere is the interpolant's curvature
//    over half a pixel.
//  disparity_sigma_px = 0.3: the sub-pixel precision of the census/SGM matcher's parabola fit on
//    textured ground (a third of a pixel); calibrated sigmas need the matcher's own figure, and a
//    caller with a measured one passes it.
//  max_jump_px = 2: across the 2x3 pixel footprint of two adjacent samples, ground seen from the
//    1.5 m mast changes its disparity by about B/h = 0.5/1.5 = 0.33 px per pixel, so a surface
//    spans at most ~1 px; the occluding edges of rocks at the rings' ranges jump by f B (1/Z1 -
//    1/Z2), several pixels. 2 px lies between the two.
//  max_lr_diff_px = 1: the matcher's own left-right consistency bound
//    (StereoMatcherOptions::lr_max_diff_px = 1, terranav/stereo/stereo_matcher.h).
//  border_px = 2: the candidate test keeps the reference point two pixels inside both images so
//    that its bilinear taps (and those of the samples around it) stay inside the maps.
//  vulkan_budget_bytes = 512 MiB: the disparity maps of a full acquisition at 1024 px (two
//    float maps of 4 MiB per pair, ~60 pairs) fit in 512 MiB, within lavapipe's and any discrete
//    GPU's memory; bigger acquisitions are streamed.
void RayCastOptions::Validate() const {
  TN_OPTIONS_SCOPE("RayCastOptions");
  TN_CHECK_OPTION(true, reference_height_m, "must be finite");
  TN_CHECK_OPTION(true, height_min_m, "must be finite");
  TN_CHECK_OPTION_GT(height_max_m, height_min_m);
  TN_CHECK_OPTION(step_px > 0 && step_px <= 4, step_px, "must be in (0, 4]");
  TN_CHECK_OPTION_GT(disparity_sigma_px, 0);
  TN_CHECK_OPTION_GT(max_jump_px, 0);
  TN_CHECK_OPTION_GE(max_lr_diff_px, 0);
  TN_CHECK_OPTION_GE(border_px, 0);
  TN_CHECK_OPTION_GT(vulkan_budget_bytes, 0);
}

namespace {

// The grid's own checks (DemGrid::Validate's rule: finite origin, posting > 0, size > 0).
void CheckGrid(const terrain::DemGrid& grid) {
  TN_CHECK(std::isfinite(grid.x0_m) && std::isfinite(grid.y0_m), InvalidArgument,
           "grid: origin (" << grid.x0_m << ", " << grid.y0_m << ") must be finite");
  TN_CHECK(std::isfinite(grid.posting_m) && grid.posting_m > 0, InvalidArgument,
           "grid.posting_m=" << grid.posting_m << ": must be finite and > 0");
  TN_CHECK(grid.width > 0 && grid.height > 0, InvalidArgument,
           "grid: size " << grid.width << "x" << grid.height << " must be positive");
}

using Point2 = std::array<double, 2>;
struct HalfPlane {
  double a, b, c;  // a x + b y + c >= 0
};

// Sutherland-Hodgman: the part of the convex polygon where the half-plane holds.
std::vector<Point2> Clip(const std::vector<Point2>& poly, const HalfPlane& h) {
  std::vector<Point2> out;
  const size_t n = poly.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % n];
    const double gp = h.a * p[0] + h.b * p[1] + h.c;
    const double gq = h.a * q[0] + h.b * q[1] + h.c;
    if (gp >= 0) out.push_back(p);
    if ((gp >= 0) != (gq >= 0)) {
      const double s = gp / (gp - gq);
      out.push_back({p[0] + s * (q[0] - p[0]), p[1] + s * (q[1] - p[1])});
    }
  }
  return out;
}

void CellBox(const RayCastPair& pair, const terrain::DemGrid& grid, const RayCastOptions& options,
             PairConstants& pc) {
  pc.col0 = pc.col1 = pc.row0 = pc.row1 = 0;
  if (pc.width < 2 || pc.height < 2) return;
  const Rigid3d rect_from_site = pair.site_from_rect_left.Inverse();
  const Eigen::Matrix3d rot = rect_from_site.RotationMatrix();
  const Eigen::Vector3d t = rect_from_site.translation();
  const stereo::RectifiedRig& rig = pair.rig;
  const double z = options.reference_height_m, border = options.border_px;
  const double f = rig.f_px, fb = rig.f_px * rig.baseline_m;
  const double umax = rig.width - 1 - border, vmax = rig.height - 1 - border;
  // k1 Cx + k2 Cy + k3 Cz + k0 >= 0, with C = rot (x, y, z) + t.
  auto plane = [&](double k1, double k2, double k3, double k0) {
    const Eigen::Vector3d k(k1, k2, k3);
    const Eigen::Vector3d g = rot.transpose() * k;
    return HalfPlane{g.x(), g.y(), g.z() * z + k.dot(t) + k0};
  };
  const HalfPlane planes[] = {
      plane(0, 0, 1, -kMinDepthM),
      plane(f, 0, rig.cx_left_px - border, 0),
      plane(-f, 0, umax - rig.cx_left_px, 0),
      plane(0, f, rig.cy_px - border, 0),
      plane(0, -f, vmax - rig.cy_px, 0),
      plane(f, 0, rig.cx_right_px - border, -fb),
      plane(-f, 0, umax - rig.cx_right_px, fb),
  };
  const double xa = grid.X(-1), xb = grid.X(grid.width), ya = grid.Y(grid.height), yb = grid.Y(-1);
  std::vector<Point2> poly = {{xa, ya}, {xb, ya}, {xb, yb}, {xa, yb}};
  for (const HalfPlane& h : planes) {
    poly = Clip(poly, h);
    if (poly.empty()) return;
  }
  double xmin = poly[0][0], xmax = xmin, ymin = poly[0][1], ymax = ymin;
  for (const Point2& p : poly) {
    xmin = std::min(xmin, p[0]);
    xmax = std::max(xmax, p[0]);
    ymin = std::min(ymin, p[1]);
    ymax = std::max(ymax, p[1]);
  }
  auto clamp_col = [&](double c) {
    return static_cast<int>(std::clamp(c, 0.0, static_cast<double>(grid.width)));
  };
  auto clamp_row = [&](double r) {
    return static_cast<int>(std::clamp(r, 0.0, static_cast<double>(grid.height)));
  };
  pc.col0 = clamp_col(std::floor(grid.Col(xmin)) - 1);
  pc.col1 = clamp_col(std::ceil(grid.Col(xmax)) + 2);
  pc.row0 = clamp_row(std::floor(grid.Row(ymax)) - 1);
  pc.row1 = clamp_row(std::ceil(grid.Row(ymin)) + 2);
  if (pc.col0 >= pc.col1 || pc.row0 >= pc.row1) pc.col0 = pc.col1 = pc.row0 = pc.row1 = 0;
}

}  // namespace

CastParams MakeCastParams(const RayCastOptions& o) {
  return {static_cast<float>(o.reference_height_m), static_cast<float>(o.height_min_m),
          static_cast<float>(o.height_max_m),       static_cast<float>(o.step_px),
          static_cast<float>(o.disparity_sigma_px), static_cast<float>(o.max_jump_px),
          static_cast<float>(o.max_lr_diff_px),     static_cast<float>(o.border_px)};
}

std::vector<PairConstants> PreparePairs(const std::vector<RayCastPair>& pairs,
                                        const terrain::DemGrid& grid,
                                        const RayCastOptions& options) {
  std::vector<PairConstants> out(pairs.size());
  for (size_t i = 0; i < pairs.size(); ++i) {
    const RayCastPair& pair = pairs[i];
    PairConstants& pc = out[i];
    const Rigid3d rect_from_site = pair.site_from_rect_left.Inverse();
    const Eigen::Matrix3d rot = rect_from_site.RotationMatrix();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) pc.r[3 * r + c] = static_cast<float>(rot(r, c));
      pc.t[r] = static_cast<float>(rect_from_site.translation()[r]);
    }
    const stereo::RectifiedRig& rig = pair.rig;
    pc.f_px = static_cast<float>(rig.f_px);
    pc.cx_px = static_cast<float>(rig.cx_left_px);
    pc.cy_px = static_cast<float>(rig.cy_px);
    pc.fb_px_m = static_cast<float>(rig.f_px * rig.baseline_m);
    pc.dcx_px = static_cast<float>(rig.cx_left_px - rig.cx_right_px);
    pc.cam_z_m = static_cast<float>(pair.site_from_rect_left.translation().z());
    pc.width = rig.width;
    pc.height = rig.height;
    pc.has_right = pair.disparity_right_px.empty() ? 0 : 1;
    CellBox(pair, grid, options, pc);
  }
  return out;
}

terrain::SiteDem UnseenDem(const terrain::DemGrid& grid) {
  terrain::SiteDem dem;
  dem.grid = grid;
  dem.height_m = Image<float>(grid.width, grid.height, 1, NAN);
  dem.sigma_m = Image<float>(grid.width, grid.height, 1, NAN);
  dem.count = Image<float>(grid.width, grid.height, 1, 0.0f);
  dem.pair = Image<float>(grid.width, grid.height, 1, -1.0f);
  return dem;
}

terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs, const terrain::DemGrid& grid,
                            const RayCastOptions& options, Backend backend,
                            std::shared_ptr<gpu::Context> context, TimingReport* timing) {
  options.Validate();
  CheckGrid(grid);
  for (size_t i = 0; i < pairs.size(); ++i) {
    pairs[i].Validate("pairs[" + std::to_string(i) + "] (ring " + std::to_string(pairs[i].ring) +
                      ", segment " + std::to_string(pairs[i].segment) + ")");
  }
  TimingReport local;
  TimingReport& report = timing ? *timing : local;
  std::vector<PairConstants> consts;
  {
    ScopedStageTimer timer(report, "raycast prepare");
    consts = PreparePairs(pairs, grid, options);
  }
  const CastParams params = MakeCastParams(options);
  // Until the Vulkan stage lands (branch wt-raycast-vk), kAuto is the fast CPU path.
  if (backend == Backend::kVulkan) {
    (void)context;
    throw DeviceUnavailableError("RayCastDem: Vulkan ray casting not built yet");
  }
  terrain::SiteDem dem = UnseenDem(grid);
  ScopedStageTimer timer(report, "raycast");
  if (backend == Backend::kCpuReference) {
    ref::RayCastCells(pairs, consts, params, dem);
  } else {
    fast::RayCastCells(pairs, consts, params, dem);
  }
  return dem;
}

}  // namespace terranav::site
