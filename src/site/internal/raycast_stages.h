// The stages of vertical-line ray casting (terranav/site/raycast.h, SPEC.md 1.4) under one name
// per implementation: ref:: (raycast_cpu.cc, plain loops, the specification;
// Backend::kCpuReference), fast:: (raycast_fast.cc, threads and blocked sample loops;
// Backend::kCpu) and vk:: (raycast_vk.cc, one invocation per cell; Backend::kVulkan). The public
// RayCastDem (raycast.cc) validates, prepares the pairs once (PreparePairs, double on the host)
// and hands the same PairConstants and CastParams to every implementation.
//
// Contract. Every per-cell quantity is float32 (IEEE round to nearest, no contraction of a*b+c:
// -ffp-contract=off on the CPU, `precise` in GLSL); the operations are written below in the order
// and grouping they are evaluated, "a*b+c" meaning (a*b)+c.
//
//  0. Host preparation, per pair (double, then rounded to float once): rect_left_from_site =
//     inverse(site_from_rect_left), rotation rows r[0..8] (row-major) and translation t[0..2];
//     f = f_px, cx = cx_left_px, cy = cy_px, fb = f_px * baseline_m, dcx = cx_left_px -
//     cx_right_px, cam_z = site z of the rectified left camera centre; W, H the rig's size. The
//     cell centre (x, y) = (float(grid.X(col)), float(grid.Y(row))) (double, then rounded).
//  1. Camera point of the site point (x, y, z): the base b = (r[0]*x + r[1]*y) + t[0], likewise
//     rows 1 and 2, and C(z) = b + z * (r[2], r[5], r[8]), i.e. Cx = bx + z*r[2] etc.
//     Projection of a camera point with Cz > 0: s = 1 / Cz (inverse depth), u = (f*Cx)*s + cx,
//     v = (f*Cy)*s + cy, line disparity dl = fb*s + dcx, right column uR = u - dl.
//  2. Candidates: the pair is a first-choice candidate for the cell when C(ref) (ref =
//     reference_height_m) has Cz >= kMinDepthM and border <= u <= W-1-border, border <= v <=
//     H-1-border, border <= uR <= W-1-border (SPEC.md 1.4: the pair in which the cell would be
//     visible at the reference height). With second_choice = 1 (RayCastOptions::
//     second_choice_pairs, the default; step 10 then checks its heights), where no first-choice
//     candidate gives the cell a height (step 9), every other pair is tried in index order (steps
//     3-4 then tell whether the line is in its view at all): at the rings' short ranges a few
//     decimetres of relief move a point by many pixels, so the pair that sees the cell at its true
//     height is often not the one that would see it at the reference height. A pair whose W or H is
//     below 2 is never a candidate (bilinear needs 2x2 taps). The host's cell boxes of each pair
//     (PairConstants) contain every cell for which the first-choice test can pass (col0..row1), and
//     every cell whose line between height_min_m and height_max_m can come into the left view
//     (fcol0..frow1); cells outside a box skip the pair without changing any result.
//  3. Near clip: with a = r[8] (dCz/dz), zh = height_max_m, zl = height_min_m: if a < 0, zh =
//     min(zh, (kMinDepthM - bz) / a); if a > 0, zl = max(zl, (kMinDepthM - bz) / a); if a == 0
//     and bz < kMinDepthM the line is out of view. Out of view also when zh <= zl.
//     The endpoints project (step 1) to (uh, vh, sh, dlh) at zh and (ul, vl, sl, dll) at zl;
//     du = ul - uh, dv = vl - vh, ds = sl - sh, ddl = dll - dlh.
//  4. Image clip (Liang-Barsky on p(t) = (uh + t*du, vh + t*dv), t in [0, 1]): t0 = 0, t1 = 1;
//     for the four (p, q) = (uh, du), ((W-1) - uh, -du), (vh, dv), ((H-1) - vh, -dv) in this
//     order: q == 0 and p < 0: out of view; q > 0: t0 = max(t0, -p / q); q < 0: t1 = min(t1,
//     -p / q). Out of view when t1 <= t0. The clipped ends are put back on the line
//     (perspective-correct, the inverse depth s(t) = sh + t*ds being affine in t): for t = t0 and
//     t1, z(t) = ((zh*sh)*(1 - t) + (zl*sl)*t) / (sh + t*ds), giving za = z(t0) >= zb = z(t1);
//     the samples run between the projections (step 1) of za and zb: (ua, va, sa, dla) and
//     (ub, vb, sb, dlb), du = ub - ua, dv = vb - va, ds = sb - sa, ddl = dlb - dla. (Stepping from
//     the unclipped ends would carry the rounding of their coordinates, thousands of pixels out
//     when the line passes near the camera, into every sample.)
//  5. Samples: len = sqrt(du*du + dv*dv) [px]; N = max(2, int(ceil(len / step)) + 1);
//     dt = 1 / float(N - 1); sample k in [0, N) at t_k = float(k)*dt, u_k = ua + t_k*du, v_k =
//     va + t_k*dv, dl_k = dla + t_k*ddl. k = 0 is the top of the line.
//  6. Bilinear lookup of a map M at (u, v): x0 = min(max(int(floor(u)), 0), W-2), y0 likewise
//     with H-2; fx = min(max(u - float(x0), 0), 1), fy likewise; taps m00 = M(x0, y0), m10 =
//     M(x0+1, y0), m01 = M(x0, y0+1), m11 = M(x0+1, y0+1); invalid when any tap is not finite;
//     else a = m00 + fx*(m10 - m00), b = m01 + fx*(m11 - m01), value = a + fy*(b - a).
//     The tap range of a lookup is [min, max] of its four taps.
//  7. Residual r_k = dl_k - D_L(u_k, v_k) (> 0: the line point is in front of the surface the
//     left camera sees), defined where the lookup is valid. The crossing is at the first valid
//     sample k with r_k <= 0 whose previous valid sample j < k has r_j > 0. Then, in order:
//     (a) j != k - 1 (invalid samples between them: the line meets the surface inside invalid
//     disparity): UNSEEN (kInvalidDisparity); (b) max(tap max of j, k) - min(tap min of j, k) >
//     max_jump_px: UNSEEN (kOccludedLeft: an occluding edge, not a surface); (c) refinement:
//     alpha = r_j / (r_j - r_k), t* = t_j + alpha*(t_k - t_j), u* = ua + t*du, v* = va + t*dv,
//     dl* = dla + t*ddl, s* = sa + t*ds, z* = ((za*sa)*(1 - t*) + (zb*sb)*t*) / s*; (d) uR* = u*
//     - dl* outside [0, W-1]: UNSEEN (kOutsideRight); (e) when the pair has a right map: D_R(uR*,
//     v*) invalid (kInvalidDisparity) or |D_R - dl*| >
//     max_lr_diff_px (kOccludedRight): UNSEEN. No such k: UNSEEN (kNoCrossing). Invalid samples
//     between positive ones are passed over (a hole in the map above the surface hides nothing
//     the line needs), so are non-positive samples before the first positive one (the line's top
//     hidden); the search ends at the first crossing whatever its outcome.
//  8. Sigma (the triangulated point's vertical error for a disparity error sigma_d, for a
//     locally level surface: dP/dd = -Z^2/(f B) * ray, whose vertical part is Z*(z* - cam_z)/(f B)
//     per pixel): Z* = 1 / s*, sigma = max(((sigma_d * Z*) * |z* - cam_z|) / fb, kMinSigmaM).
//  9. Combination over the pairs that saw the cell (the first-choice ones, or where none did and
//     second_choice is 1, the others), in pair index order: w = 1 / (sigma*sigma),
//     sw = sw + w, swh = swh + w*z*, count = count + 1, pair = the first index of the smallest
//     sigma (strict <); height = swh / sw, sigma = sqrt(1 / sw). No pair: UNSEEN (height and
//     sigma NaN, count 0, pair -1).
// 10. Neighbour check of the second-choice cells (second_choice = 1; GateSecondChoice, host code
//     in double after every backend, so the backends' bits stay equal): a cell whose best pair
//     is not a first-choice candidate there keeps its height only when some first-choice cell
//     with a height within kSecondChoiceRadiusCells (a square window; other second-choice cells
//     do not vouch) agrees: |h - h_n| <= kSecondChoiceAgreeSigmas * sqrt(sigma^2 + sigma_n^2) +
//     kSecondChoiceSlope * distance; else the cell is UNSEEN. A second-choice pair does not see
//     the cell at the reference height and its line may meet another surface (outliers of metres
//     on the lander acquisitions), and a cell is rarely seen by two of them, so no other pair can
//     vouch for it: its neighbours can.
#pragma once

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/site/raycast.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::site {

// Lines whose points come closer than this to the camera are clipped (step 3): the lander's own
// structure fills the view that near, and 1/Cz must stay finite.
inline constexpr float kMinDepthM = 0.05f;
// Floor of a pair's sigma (step 8): a line at the camera's own height has no vertical error to
// first order; the floor keeps w = 1/sigma^2 <= 1e8 finite in float (0.1 mm is far below any
// disparity precision at these ranges).
inline constexpr float kMinSigmaM = 1e-4f;

// Step 10's neighbour check. Radius 2 cells: the nearest first-choice cells across the edge of a
// second-choice patch (cells behind a rock's shoulder, one or two cells wide at 2 cm). Three
// sigmas: a two-sided bound that consistent Gaussian errors pass 99.7 % of the time. Slope 1 (45
// degrees) per metre of distance: steeper than the ground the rings see (the search band's
// 20 degrees, raycast.cc), so real relief between the two cells passes, while the outliers are
// metres off at a few centimetres.
inline constexpr int kSecondChoiceRadiusCells = 2;
inline constexpr double kSecondChoiceAgreeSigmas = 3;
inline constexpr double kSecondChoiceSlope = 1;

// Per-pair constants of step 0, as the shader receives them.
struct PairConstants {
  float r[9];  // rotation of rect_left_from_site, row-major
  float t[3];  // translation of rect_left_from_site [m]
  float f_px, cx_px, cy_px;
  float fb_px_m;      // f_px * baseline_m
  float dcx_px;       // cx_left_px - cx_right_px
  float cam_z_m;      // site z of the rectified left camera centre
  int width, height;  // [px]
  int has_right;      // 1: the right map is checked (step 7e)
  // Cell box [col0, col1) x [row0, row1) outside which the first-choice test (step 2) fails, and
  // the box [fcol0, fcol1) x [frow0, frow1) outside which the line is never in the left view;
  // empty (col0 == col1) when no cell can pass.
  int col0, col1, row0, row1;
  int fcol0, fcol1, frow0, frow1;
  bool InBox(int col, int row) const {
    return col >= col0 && col < col1 && row >= row0 && row < row1;
  }
  bool InLineBox(int col, int row) const {
    return col >= fcol0 && col < fcol1 && row >= frow0 && row < frow1;
  }
};

// Per-call float parameters (from RayCastOptions, rounded once).
struct CastParams {
  float ref_z_m, z_min_m, z_max_m;
  float step_px, sigma_px, max_jump_px, max_lr_diff_px, border_px;
  int second_choice;  // 1: second_choice_pairs (step 2)
};

// Why a pair gave no height for a cell (tests tell occlusion from the left and the right apart).
enum class LineOutcome {
  kSeen,
  kNotCandidate,      // step 2
  kOutOfView,         // steps 3-4
  kNoCrossing,        // step 7, no crossing
  kInvalidDisparity,  // step 7a or 7e
  kOccludedLeft,      // step 7b
  kOutsideRight,      // step 7d
  kOccludedRight,     // step 7e
};

struct LineHit {
  LineOutcome outcome = LineOutcome::kNotCandidate;
  float height_m = 0, sigma_m = 0;
};

CastParams MakeCastParams(const RayCastOptions& options);

// Step 0 for each pair, with its cell boxes (double): the bounding box of the polytope {grid
// prism widened by one posting, Cz >= kMinDepthM, the image-border conditions (each linear once
// multiplied by Cz > 0)} with z = reference_height_m and the five first-choice borders (col0..),
// or z in [height_min_m, height_max_m] and the left image's four edges (fcol0..), found from the
// polytope's vertices (every feasible intersection of three of its planes); rounded outwards and
// widened by one cell (float rounding of the per-cell tests).
std::vector<PairConstants> PreparePairs(const std::vector<RayCastPair>& pairs,
                                        const terrain::DemGrid& grid,
                                        const RayCastOptions& options);

// Step 10 on a cast DEM (every backend's, in RayCastDem).
void GateSecondChoice(const std::vector<PairConstants>& consts, const CastParams& params,
                      terrain::SiteDem& dem);

// SiteDem of the grid with every cell UNSEEN (height, sigma NaN; count 0; pair -1).
terrain::SiteDem UnseenDem(const terrain::DemGrid& grid);

// One cell's accumulation over its pairs (step 9).
struct CellAccumulator {
  float sw = 0, swh = 0, best_sigma = 0;
  int count = 0, best_pair = -1;
  void Add(int pair_index, const LineHit& hit);
  // Writes the cell's four bands (UNSEEN when count == 0).
  void Store(terrain::SiteDem& dem, int col, int row) const;
};

// Step 4's clip (Liang-Barsky) of p(t) = (u0 + t*du, v0 + t*dv), t in [0, 1], to the image
// [0, width-1] x [0, height-1]: false when the segment is out of view, else [t0, t1] inside it.
// The one clip of the CPU paths (the shader writes the same operations).
inline bool ClipToImage(float u0, float v0, float du, float dv, int width, int height, float& t0,
                        float& t1) {
  t0 = 0;
  t1 = 1;
  const float ps[4] = {u0, static_cast<float>(width - 1) - u0, v0,
                       static_cast<float>(height - 1) - v0};
  const float qs[4] = {du, -du, dv, -dv};
  for (int i = 0; i < 4; ++i) {
    if (qs[i] == 0) {
      if (ps[i] < 0) return false;
    } else if (qs[i] > 0) {
      t0 = std::max(t0, -ps[i] / qs[i]);
    } else {
      t1 = std::min(t1, -ps[i] / qs[i]);
    }
  }
  return t1 > t0;
}

// Step 8: the hit of a crossing seen in the pair, at height z_m and inverse depth s (1 / Z);
// the one sigma formula of the CPU paths (the shader writes the same operations).
inline LineHit SeenHit(const PairConstants& pc, const CastParams& params, float z_m, float s) {
  const float depth = 1.0f / s;
  LineHit hit;
  hit.outcome = LineOutcome::kSeen;
  hit.height_m = z_m;
  hit.sigma_m =
      std::max(((params.sigma_px * depth) * std::abs(z_m - pc.cam_z_m)) / pc.fb_px_m, kMinSigmaM);
  return hit;
}

namespace ref {

// Steps 1-2 for one cell.
bool IsCandidate(const PairConstants& pc, const CastParams& params, float x_m, float y_m);
// Steps 3-8 for one cell in one pair (the candidate test is not repeated).
LineHit CastLine(const PairConstants& pc, ImageView<const float> left_px,
                 ImageView<const float> right_px, const CastParams& params, float x_m, float y_m);
// Steps 2-9 over the grid (cells in row-major order, pairs in index order, first-choice
// candidates, then where none saw the cell the others).
void RayCastCells(const std::vector<RayCastPair>& pairs, const std::vector<PairConstants>& consts,
                  const CastParams& params, terrain::SiteDem& dem);

}  // namespace ref

namespace fast {

// Per pair: the smallest and largest finite disparity of each kTilePx x kTilePx tile of the left
// map (+inf / -inf where a tile has none). A block of samples whose line disparity lies above
// every tap it can read (or, before any positive sample, below) cannot hold the crossing, and
// CastLine passes over it evaluating only what the state of the search needs (its last valid
// sample): the same samples decide, so the same bits come out.
struct TileBounds {
  static constexpr int kTilePx = 8;
  int tiles_x = 0, tiles_y = 0;
  std::vector<float> lo, hi;
};
TileBounds MakeTileBounds(ImageView<const float> map);

// The same results as ref:: (tolerances.h, kRayCastFastHeightExact): rows of cells on the
// library's ThreadPool (num_threads <= 0: NumThreads()), samples in blocks whose arithmetic the
// compiler vectorises, pairs skipped by their cell box.
// bounds: the left map's (null: every block evaluated).
LineHit CastLine(const PairConstants& pc, ImageView<const float> left_px,
                 ImageView<const float> right_px, const CastParams& params, float x_m, float y_m,
                 const TileBounds* bounds = nullptr);
void RayCastCells(const std::vector<RayCastPair>& pairs, const std::vector<PairConstants>& consts,
                  const CastParams& params, terrain::SiteDem& dem, int num_threads = 0);

}  // namespace fast

namespace vk {

// One invocation per cell (raycast_vk.cc, branch wt-raycast-vk): the pairs' disparity maps in
// device buffers within budget_bytes, streamed in batches of pairs when they do not fit.
terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs,
                            const std::vector<PairConstants>& consts, const CastParams& params,
                            const terrain::DemGrid& grid, long long budget_bytes,
                            std::shared_ptr<gpu::Context> context, TimingReport* timing);

}  // namespace vk

}  // namespace terranav::site
