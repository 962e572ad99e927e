// RayCastDem: validation, the per-pair preparation shared by every backend (double on the host,
// rounded to float once: internal/raycast_stages.h, step 0) and the backend dispatch.
#include <algorithm>
#include <cmath>
#include <string>

#include "site/internal/raycast_stages.h"
#include "terranav/core/error.h"
#include "terranav/gpu/context.h"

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
//  second_choice_pairs = true, with the neighbour check of step 10 (internal/raycast_stages.h):
//    measured on the development seed of dem_accuracy_test (seed 101, 256 px, pipeline from
//    images, true head, 2 cm, within 10 m), the second-choice pairs alone filled 1.9 points more
//    of the visible cells (58.1 vs 56.2 % without them) but brought gross outliers: RMS 4.26 vs
//    1.74 cm, maximum 300 vs 20 cm. A check against the other pairs (a cell's second-choice
//    heights kept only where two second-choice pairs agreed within 2, 3 or 5 sigma) gave exactly
//    the figures without them: no cell there was seen by two second-choice pairs. The check
//    against the neighbouring first-choice cells keeps 0.8 of those points (57.0 %) at the RMS
//    and maximum of no second choice (1.74 and 20.2 cm), so it is on by default.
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

// a . p + c >= 0 for a site point p.
struct HalfSpace {
  Eigen::Vector3d a;
  double c;
};

// The [c0, c1) x [r0, r1) cell box of the bounded convex polytope {p: every half-space holds}:
// the bounding box of its vertices, each the feasible solution of three of its planes (a bounded
// polytope's extremes in x and y are at vertices), rounded outwards and widened by one cell.
void PolytopeCellBox(const std::vector<HalfSpace>& hs, const terrain::DemGrid& grid, int& c0,
                     int& c1, int& r0, int& r1) {
  c0 = c1 = r0 = r1 = 0;
  double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY;
  const size_t n = hs.size();
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      for (size_t k = j + 1; k < n; ++k) {
        Eigen::Matrix3d m;
        m.row(0) = hs[i].a.transpose();
        m.row(1) = hs[j].a.transpose();
        m.row(2) = hs[k].a.transpose();
        const double det = m.determinant();
        if (std::abs(det) < 1e-12 * m.rowwise().norm().prod()) continue;  // parallel planes
        const Eigen::Vector3d p = m.inverse() * Eigen::Vector3d(-hs[i].c, -hs[j].c, -hs[k].c);
        bool feasible = p.allFinite();
        for (size_t q = 0; q < n && feasible; ++q) {
          const double g = hs[q].a.dot(p) + hs[q].c;
          feasible = g >= -1e-9 * (hs[q].a.norm() * p.norm() + std::abs(hs[q].c) + 1);
        }
        if (!feasible) continue;
        xmin = std::min(xmin, p.x());
        xmax = std::max(xmax, p.x());
        ymin = std::min(ymin, p.y());
        ymax = std::max(ymax, p.y());
      }
    }
  }
  if (!(xmin <= xmax && ymin <= ymax)) return;
  auto clamp_to = [](double v, int hi) {
    return static_cast<int>(std::clamp(v, 0.0, static_cast<double>(hi)));
  };
  c0 = clamp_to(std::floor(grid.Col(xmin)) - 1, grid.width);
  c1 = clamp_to(std::ceil(grid.Col(xmax)) + 2, grid.width);
  r0 = clamp_to(std::floor(grid.Row(ymax)) - 1, grid.height);
  r1 = clamp_to(std::ceil(grid.Row(ymin)) + 2, grid.height);
  if (c0 >= c1 || r0 >= r1) c0 = c1 = r0 = r1 = 0;
}

void CellBoxes(const RayCastPair& pair, const terrain::DemGrid& grid, const RayCastOptions& options,
               PairConstants& pc) {
  pc.col0 = pc.col1 = pc.row0 = pc.row1 = 0;
  pc.fcol0 = pc.fcol1 = pc.frow0 = pc.frow1 = 0;
  if (pc.width < 2 || pc.height < 2) return;
  const Rigid3d rect_from_site = pair.site_from_rect_left.Inverse();
  const Eigen::Matrix3d rot = rect_from_site.RotationMatrix();
  const Eigen::Vector3d t = rect_from_site.translation();
  const stereo::RectifiedRig& rig = pair.rig;
  const double f = rig.f_px, fb = rig.f_px * rig.baseline_m;
  // k . C + k0 >= 0 with C = rot p + t.
  auto camera = [&](double k1, double k2, double k3, double k0) {
    const Eigen::Vector3d k(k1, k2, k3);
    return HalfSpace{rot.transpose() * k, k.dot(t) + k0};
  };
  auto site = [](double ax, double ay, double az, double c) {
    return HalfSpace{Eigen::Vector3d(ax, ay, az), c};
  };
  // The grid's prism, widened by one posting.
  const double xa = grid.X(-1), xb = grid.X(grid.width), ya = grid.Y(grid.height), yb = grid.Y(-1);
  const std::vector<HalfSpace> prism = {site(1, 0, 0, -xa), site(-1, 0, 0, xb), site(0, 1, 0, -ya),
                                        site(0, -1, 0, yb)};
  auto left_view = [&](double border) {
    const double umax = rig.width - 1 - border, vmax = rig.height - 1 - border;
    return std::vector<HalfSpace>{
        camera(0, 0, 1, -kMinDepthM), camera(f, 0, rig.cx_left_px - border, 0),
        camera(-f, 0, umax - rig.cx_left_px, 0), camera(0, f, rig.cy_px - border, 0),
        camera(0, -f, vmax - rig.cy_px, 0)};
  };
  // First choice: the reference point in both views, border_px inside.
  std::vector<HalfSpace> first = left_view(options.border_px);
  const double border = options.border_px, umax = rig.width - 1 - border;
  first.push_back(camera(f, 0, rig.cx_right_px - border, -fb));
  first.push_back(camera(-f, 0, umax - rig.cx_right_px, fb));
  first.push_back(site(0, 0, 1, -options.reference_height_m));
  first.push_back(site(0, 0, -1, options.reference_height_m));
  first.insert(first.end(), prism.begin(), prism.end());
  PolytopeCellBox(first, grid, pc.col0, pc.col1, pc.row0, pc.row1);
  // Any point of the line's band in the left view (the image clip of step 4 uses [0, W-1]).
  std::vector<HalfSpace> line = left_view(0);
  line.push_back(site(0, 0, 1, -options.height_min_m));
  line.push_back(site(0, 0, -1, options.height_max_m));
  line.insert(line.end(), prism.begin(), prism.end());
  PolytopeCellBox(line, grid, pc.fcol0, pc.fcol1, pc.frow0, pc.frow1);
}

}  // namespace

CastParams MakeCastParams(const RayCastOptions& o) {
  return {static_cast<float>(o.reference_height_m),
          static_cast<float>(o.height_min_m),
          static_cast<float>(o.height_max_m),
          static_cast<float>(o.step_px),
          static_cast<float>(o.disparity_sigma_px),
          static_cast<float>(o.max_jump_px),
          static_cast<float>(o.max_lr_diff_px),
          static_cast<float>(o.border_px),
          o.second_choice_pairs ? 1 : 0};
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
    CellBoxes(pair, grid, options, pc);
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

void GateSecondChoice(const std::vector<PairConstants>& consts, const CastParams& params,
                      terrain::SiteDem& dem) {
  if (params.second_choice == 0) return;
  const terrain::DemGrid& grid = dem.grid;
  const int w = grid.width, h = grid.height;
  const auto at = [w](int c, int r) { return static_cast<size_t>(r) * w + c; };
  // A cell's heights came from second-choice pairs when its best pair is not a first-choice
  // candidate there (a first-choice cell combines first-choice pairs only).
  std::vector<char> second(static_cast<size_t>(w) * h, 0);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      const int i = static_cast<int>(dem.pair(c, r));
      if (i < 0) continue;
      const PairConstants& pc = consts[static_cast<size_t>(i)];
      second[at(c, r)] =
          !(pc.InBox(c, r) && ref::IsCandidate(pc, params, static_cast<float>(grid.X(c)),
                                               static_cast<float>(grid.Y(r))));
    }
  }
  std::vector<char> drop(second.size(), 0);
  const int radius = kSecondChoiceRadiusCells;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (!second[at(c, r)]) continue;
      const double hc = dem.height_m(c, r), sc = dem.sigma_m(c, r);
      bool agrees = false;
      for (int dr = -radius; dr <= radius && !agrees; ++dr) {
        for (int dc = -radius; dc <= radius && !agrees; ++dc) {
          const int cn = c + dc, rn = r + dr;
          if (cn < 0 || rn < 0 || cn >= w || rn >= h || second[at(cn, rn)]) continue;
          const double hn = dem.height_m(cn, rn);
          if (!std::isfinite(hn)) continue;
          const double sn = dem.sigma_m(cn, rn);
          const double dist_m = grid.posting_m * std::sqrt(static_cast<double>(dr * dr + dc * dc));
          agrees = std::abs(hc - hn) <= kSecondChoiceAgreeSigmas * std::sqrt(sc * sc + sn * sn) +
                                            kSecondChoiceSlope * dist_m;
        }
      }
      drop[at(c, r)] = !agrees;
    }
  }
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (!drop[at(c, r)]) continue;
      dem.height_m(c, r) = NAN;
      dem.sigma_m(c, r) = NAN;
      dem.count(c, r) = 0;
      dem.pair(c, r) = -1;
    }
  }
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
  // kAuto: Vulkan on a GPU, else the fast CPU path (gpu::ResolveBackend, logged once); kVulkan
  // without a device throws DeviceUnavailableError.
  if (gpu::ResolveBackend(backend, &context) == Backend::kVulkan) {
    terrain::SiteDem d = vk::RayCastDem(pairs, consts, params, grid, options.vulkan_budget_bytes,
                                        std::move(context), &report);
    GateSecondChoice(consts, params, d);  // step 10, the same host code for every backend
    return d;
  }
  terrain::SiteDem dem = UnseenDem(grid);
  ScopedStageTimer timer(report, "raycast");
  if (backend == Backend::kCpuReference) {
    ref::RayCastCells(pairs, consts, params, dem);
  } else {
    fast::RayCastCells(pairs, consts, params, dem);
  }
  GateSecondChoice(consts, params, dem);  // step 10
  return dem;
}

}  // namespace terranav::site
