// Vertical-line ray casting (terranav/site/raycast.h) on analytic scenes rendered exactly into
// disparity maps (analytic_scene.h): heights, occlusions, invalid disparity, the combination of
// pairs, determinism and the sigma's calibration. Every scene here is made up in the test (no
// dataset, no seed shared with development runs: the noise seeds are named where used).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <random>
#include <string>

#include "analytic_scene.h"
#include "site/internal/raycast_stages.h"
#include "terranav/core/error.h"
#include "terranav/gpu/context.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

using testing::MakeGrid;

using testing::AnalyticRock;
using testing::AnalyticScene;

constexpr double kDeg = std::numbers::pi / 180;

// A pair on a 1.5 m mast looking north and 35 degrees down: 96 px, f = 80 px (62 degrees), the
// lander head's 0.5 m baseline.
RayCastPair MastPair(const AnalyticScene& scene, double heading_deg = 0, bool with_right = true) {
  const stereo::RectifiedRig rig = testing::MakeRectifiedRig(96, 96, 80, 0.5);
  const Rigid3d site_from_rect_left =
      WorldFromCamera(heading_deg * kDeg, -35 * kDeg, 0, Eigen::Vector3d(0, -0.5, 1.5));
  return testing::RenderAnalyticPair(scene, rig, site_from_rect_left, with_right);
}

TEST(RayCast, TiltedPlaneHeightsExact) {
  AnalyticScene scene;
  scene.slope_x = 0.05;
  scene.slope_y = -0.08;
  scene.z0_m = 0.1;
  const std::vector<RayCastPair> pairs = {MastPair(scene)};
  const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.1, 31, 46);
  for (Backend backend : {Backend::kCpuReference, Backend::kCpu}) {
    const terrain::SiteDem dem = RayCastDem(pairs, grid, {}, backend);
    long long seen = 0;
    double max_err = 0;
    for (int r = 0; r < grid.height; ++r) {
      for (int c = 0; c < grid.width; ++c) {
        if (!std::isfinite(dem.height_m(c, r))) continue;
        ++seen;
        max_err =
            std::max(max_err, std::abs(dem.height_m(c, r) - scene.PlaneZ(grid.X(c), grid.Y(r))));
        EXPECT_EQ(dem.count(c, r), 1);
        EXPECT_EQ(dem.pair(c, r), 0);
        EXPECT_GT(dem.sigma_m(c, r), 0);
      }
    }
    std::printf("%s: %lld cells seen, max height error %.3g m\n", BackendName(backend).data(), seen,
                max_err);
    // The candidate footprint at height 0 covers most of the grid's 1426 cells.
    EXPECT_GT(seen, 600) << BackendName(backend);
    EXPECT_LE(max_err, testing::kRayCastPlaneHeightAbsM) << BackendName(backend);
  }
}

// How a cell relates to a pair in the analytic truth.
enum class CellTruth { kAmbiguous, kClear, kHiddenLeft, kHiddenRight, kHiddenBoth };

// Whether every pixel of the 4x4 block around (u, v) (the taps of the samples next to a
// crossing there) shows `face`.
bool BlockShows(const Image<int>& faces, double u, double v, int face) {
  const int x0 = static_cast<int>(std::floor(u)) - 1, y0 = static_cast<int>(std::floor(v)) - 1;
  for (int y = y0; y < y0 + 4; ++y) {
    for (int x = x0; x < x0 + 4; ++x) {
      if (x < 0 || y < 0 || x >= faces.width() || y >= faces.height()) return false;
      if (faces(x, y) != face) return false;
    }
  }
  return true;
}

struct PairTruth {
  Image<int> faces_left, faces_right;
};

// kClear: the surface point is seen by both cameras and the pixels around its projections in
// both views all show its face (no edge within reach of the lookups); kHidden*: every cell within
// `margin` cells is hidden from that camera (and, for one side only, seen by the other).
CellTruth ClassifyCell(const AnalyticScene& scene, const RayCastPair& pair, const PairTruth& truth,
                       const terrain::DemGrid& grid, int col, int row, int margin) {
  const Eigen::Vector3d cl = testing::LeftCentre(pair), cr = testing::RightCentre(pair);
  bool all_hidden_l = true, all_hidden_r = true, all_seen_l = true, all_seen_r = true;
  for (int dr = -margin; dr <= margin; ++dr) {
    for (int dc = -margin; dc <= margin; ++dc) {
      const double x = grid.X(col + dc), y = grid.Y(row + dr);
      const bool vl = scene.Visible(cl, x, y), vr = scene.Visible(cr, x, y);
      all_hidden_l &= !vl;
      all_hidden_r &= !vr;
      all_seen_l &= vl;
      all_seen_r &= vr;
    }
  }
  if (all_hidden_l && all_hidden_r) return CellTruth::kHiddenBoth;
  if (all_hidden_l && all_seen_r) return CellTruth::kHiddenLeft;
  if (all_hidden_r && all_seen_l) return CellTruth::kHiddenRight;
  if (!all_seen_l || !all_seen_r) return CellTruth::kAmbiguous;
  const double x = grid.X(col), y = grid.Y(row);
  const Eigen::Vector3d p(x, y, scene.Height(x, y));
  const Eigen::Vector3d c = pair.site_from_rect_left.Inverse() * p;
  const double u = pair.rig.f_px * c.x() / c.z() + pair.rig.cx_left_px;
  const double v = pair.rig.f_px * c.y() / c.z() + pair.rig.cy_px;
  const double ur = pair.rig.f_px * (c.x() - pair.rig.baseline_m) / c.z() + pair.rig.cx_right_px;
  const int face = scene.FaceAt(x, y);
  if (!BlockShows(truth.faces_left, u, v, face) || !BlockShows(truth.faces_right, ur, v, face)) {
    return CellTruth::kAmbiguous;
  }
  return CellTruth::kClear;
}

// The scene's exact disparity at a continuous left pixel (the analytic map before rounding).
double ExactDisparity(const AnalyticScene& scene, const RayCastPair& pair, double u, double v) {
  const Eigen::Matrix3d rot = pair.site_from_rect_left.RotationMatrix();
  const Eigen::Vector3d ray((u - pair.rig.cx_left_px) / pair.rig.f_px,
                            (v - pair.rig.cy_px) / pair.rig.f_px, 1.0);
  const Eigen::Vector3d dir = (rot * ray).normalized();
  const double t = scene.Intersect(pair.site_from_rect_left.translation(), dir);
  if (!std::isfinite(t)) return 0;
  return pair.rig.f_px * pair.rig.baseline_m / (t * dir.dot(rot.col(2))) + pair.rig.cx_left_px -
         pair.rig.cx_right_px;
}

// The residual r(z) = d_line(z) - D(L1(z)) of the contract on the exact scene (double).
double ExactResidual(const AnalyticScene& scene, const RayCastPair& pair, double x, double y,
                     double z) {
  const Eigen::Vector3d c = pair.site_from_rect_left.Inverse() * Eigen::Vector3d(x, y, z);
  const double u = pair.rig.f_px * c.x() / c.z() + pair.rig.cx_left_px;
  const double v = pair.rig.f_px * c.y() / c.z() + pair.rig.cy_px;
  const double dl =
      pair.rig.f_px * pair.rig.baseline_m / c.z() + pair.rig.cx_left_px - pair.rig.cx_right_px;
  return dl - ExactDisparity(scene, pair, u, v);
}

// The height error bound of a clear cell on a curved surface: the bilinear lookup's error on a
// C2 field is at most (|D_uu| + |D_vv|) / 8 (one pixel spacing), the linear refinement between
// samples step_px apart adds at most step^2/8 times the curvature along the line (bounded by
// |D_uu| + 2 |D_uv| + |D_vv|), both with the largest second differences of the map over the
// 4x4 taps around the crossing; the height error is that disparity error over the exact
// residual's slope |dr/dz| at the true height, plus the float rounding of a plane.
double CurvedHeightBound(const AnalyticScene& scene, const RayCastPair& pair, double x, double y,
                         double step_px) {
  const double z = scene.Height(x, y);
  const Eigen::Vector3d c = pair.site_from_rect_left.Inverse() * Eigen::Vector3d(x, y, z);
  const double u = pair.rig.f_px * c.x() / c.z() + pair.rig.cx_left_px;
  const double v = pair.rig.f_px * c.y() / c.z() + pair.rig.cy_px;
  const Image<float>& d = pair.disparity_left_px;
  double kuu = 0, kvv = 0, kuv = 0;
  const int x0 = static_cast<int>(std::floor(u)) - 1, y0 = static_cast<int>(std::floor(v)) - 1;
  for (int yy = y0; yy < y0 + 4; ++yy) {
    for (int xx = x0; xx < x0 + 4; ++xx) {
      if (xx < 1 || yy < 1 || xx + 1 >= d.width() || yy + 1 >= d.height()) continue;
      kuu = std::max(kuu, std::abs(double(d(xx + 1, yy)) - 2 * d(xx, yy) + d(xx - 1, yy)));
      kvv = std::max(kvv, std::abs(double(d(xx, yy + 1)) - 2 * d(xx, yy) + d(xx, yy - 1)));
      kuv = std::max(
          kuv, std::abs(double(d(xx + 1, yy + 1)) - d(xx + 1, yy) - d(xx, yy + 1) + d(xx, yy)));
    }
  }
  const double disparity_err = (kuu + kvv) / 8 + step_px * step_px / 8 * (kuu + 2 * kuv + kvv);
  const double h = 1e-4;
  const double slope =
      std::abs(ExactResidual(scene, pair, x, y, z + h) - ExactResidual(scene, pair, x, y, z - h)) /
      (2 * h);
  return disparity_err / slope + testing::kRayCastPlaneHeightAbsM;
}

struct SceneCounts {
  long long clear = 0, clear_seen = 0, hidden_left = 0, hidden_right = 0, hidden_both = 0;
  double max_err_m = 0, max_err_over_bound = 0;
};

// Casts every cell of the grid in the one pair and checks it against the truth: clear cells seen
// within the bound (curved: the CurvedHeightBound; else the plane's), hidden cells UNSEEN for the
// stated reason.
SceneCounts CheckScene(const AnalyticScene& scene, const RayCastPair& pair,
                       const terrain::DemGrid& grid, bool curved) {
  const RayCastOptions options;
  const std::vector<PairConstants> consts = PreparePairs({pair}, grid, options);
  const CastParams params = MakeCastParams(options);
  const PairTruth truth{testing::RenderFaces(scene, pair, true),
                        testing::RenderFaces(scene, pair, false)};
  const terrain::SiteDem dem = RayCastDem({pair}, grid, options, Backend::kCpuReference);
  SceneCounts n;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      const float x = static_cast<float>(grid.X(col)), y = static_cast<float>(grid.Y(row));
      if (!ref::IsCandidate(consts[0], params, x, y)) continue;
      const CellTruth t = ClassifyCell(scene, pair, truth, grid, col, row, 2);
      const LineHit hit =
          ref::CastLine(consts[0], pair.disparity_left_px, pair.disparity_right_px, params, x, y);
      const float h = dem.height_m(col, row);
      switch (t) {
        case CellTruth::kClear: {
          ++n.clear;
          if (!std::isfinite(h)) {
            ADD_FAILURE() << "clear cell (" << col << ", " << row << ") UNSEEN, outcome "
                          << static_cast<int>(hit.outcome);
            break;
          }
          ++n.clear_seen;
          const double err = std::abs(h - scene.Height(grid.X(col), grid.Y(row)));
          const bool on_curve = curved && scene.FaceAt(grid.X(col), grid.Y(row)) != 0;
          const double bound =
              on_curve ? CurvedHeightBound(scene, pair, grid.X(col), grid.Y(row), options.step_px)
                       : testing::kRayCastPlaneHeightAbsM;
          n.max_err_m = std::max(n.max_err_m, err);
          n.max_err_over_bound = std::max(n.max_err_over_bound, err / bound);
          EXPECT_LE(err, bound) << "cell (" << col << ", " << row << ")";
          break;
        }
        case CellTruth::kHiddenLeft:
        case CellTruth::kHiddenBoth:
          t == CellTruth::kHiddenLeft ? ++n.hidden_left : ++n.hidden_both;
          EXPECT_FALSE(std::isfinite(h)) << "cell (" << col << ", " << row << ")";
          EXPECT_EQ(hit.outcome, LineOutcome::kOccludedLeft)
              << "cell (" << col << ", " << row << ")";
          break;
        case CellTruth::kHiddenRight:
          ++n.hidden_right;
          EXPECT_FALSE(std::isfinite(h)) << "cell (" << col << ", " << row << ")";
          EXPECT_EQ(hit.outcome, LineOutcome::kOccludedRight)
              << "cell (" << col << ", " << row << ")";
          break;
        case CellTruth::kAmbiguous:
          break;
      }
    }
  }
  std::printf(
      "clear %lld (seen %lld), hidden left %lld, right %lld, both %lld; max error %.3g m "
      "(%.2f of its bound)\n",
      n.clear, n.clear_seen, n.hidden_left, n.hidden_right, n.hidden_both, n.max_err_m,
      n.max_err_over_bound);
  return n;
}

// A tall box 2 m in front of the mast: behind it a sliver hidden from the left camera only (east,
// the right camera looks past the rock's east side), one hidden from the right only (west) and
// the shadow both share. Box faces are planes, so clear cells are exact to float rounding.
TEST(RayCast, BoxRockOcclusionsFromEitherCamera) {
  AnalyticScene scene;
  scene.slope_x = 0.03;
  scene.slope_y = 0.02;
  AnalyticRock box;
  box.kind = AnalyticRock::Kind::kBox;
  box.x_m = 0.1;
  box.y_m = 1.5;
  box.radius_m = 0.12;
  box.height_m = 0.6;
  scene.rocks = {box};
  const RayCastPair pair = MastPair(scene);
  const terrain::DemGrid grid = MakeGrid(-0.8, 3.6, 0.025, 65, 100);
  const SceneCounts n = CheckScene(scene, pair, grid, false);
  EXPECT_GT(n.clear, 3000);
  EXPECT_GE(n.hidden_left, 20);
  EXPECT_GE(n.hidden_right, 20);
  EXPECT_GE(n.hidden_both, 100);
}

// A hemisphere: its curved surface is held to the interpolation bound, its shadows UNSEEN (the
// two cameras' shadows of a low round rock nearly coincide: the one-sided slivers are narrower
// than the classification's margin here, the box test covers them).
TEST(RayCast, HemisphereRockHeightsAndShadows) {
  AnalyticScene scene;
  scene.slope_y = -0.04;
  AnalyticRock rock;
  rock.x_m = 0.05;
  rock.y_m = 1.6;
  rock.radius_m = 0.4;
  scene.rocks = {rock};
  const RayCastPair pair = MastPair(scene);
  const terrain::DemGrid grid = MakeGrid(-0.8, 3.6, 0.025, 65, 100);
  const SceneCounts n = CheckScene(scene, pair, grid, true);
  EXPECT_GT(n.clear, 3000);
  EXPECT_GE(n.hidden_both, 100);
}

bool SameBits(const Image<float>& a, const Image<float>& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int y = 0; y < a.height(); ++y) {
    if (std::memcmp(a.row(y), b.row(y), sizeof(float) * a.width()) != 0) return false;
  }
  return true;
}

long long CountSeen(const terrain::SiteDem& dem) {
  long long n = 0;
  for (int y = 0; y < dem.height_m.height(); ++y) {
    for (int x = 0; x < dem.height_m.width(); ++x) n += std::isfinite(dem.height_m(x, y)) ? 1 : 0;
  }
  return n;
}

bool SameDem(const terrain::SiteDem& a, const terrain::SiteDem& b) {
  return SameBits(a.height_m, b.height_m) && SameBits(a.sigma_m, b.sigma_m) &&
         SameBits(a.count, b.count) && SameBits(a.pair, b.pair);
}

// Invalid disparity where a crossing falls: UNSEEN there (and for that reason); invalid sky
// above the terrain is passed over, and cells whose lines never meet the invalid block keep
// their heights to the bit.
TEST(RayCast, InvalidDisparityUnseen) {
  AnalyticScene scene;
  scene.slope_x = 0.02;
  RayCastPair pair = MastPair(scene);
  const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.1, 31, 46);
  const terrain::SiteDem clean = RayCastDem({pair}, grid, {}, Backend::kCpuReference);
  // A block of invalid pixels in the middle of the ground, and the sky (d = 0) made invalid.
  for (int v = 40; v < 56; ++v) {
    for (int u = 30; u < 50; ++u) pair.disparity_left_px(u, v) = NAN;
  }
  for (int v = 0; v < pair.rig.height; ++v) {
    for (int u = 0; u < pair.rig.width; ++u) {
      if (pair.disparity_left_px(u, v) == 0) pair.disparity_left_px(u, v) = NAN;
    }
  }
  const terrain::SiteDem dem = RayCastDem({pair}, grid, {}, Backend::kCpuReference);
  const std::vector<PairConstants> consts = PreparePairs({pair}, grid, {});
  const CastParams params = MakeCastParams({});
  long long hidden = 0, kept = 0;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      if (!std::isfinite(clean.height_m(col, row))) continue;
      // Where the true crossing projects.
      const Eigen::Vector3d c = pair.site_from_rect_left.Inverse() *
                                Eigen::Vector3d(grid.X(col), grid.Y(row), clean.height_m(col, row));
      const double u = pair.rig.f_px * c.x() / c.z() + pair.rig.cx_left_px;
      const double v = pair.rig.f_px * c.y() / c.z() + pair.rig.cy_px;
      if (u > 30.5 && u < 48.5 && v > 40.5 && v < 54.5) {
        ++hidden;
        EXPECT_FALSE(std::isfinite(dem.height_m(col, row))) << col << ", " << row;
        const LineHit hit =
            ref::CastLine(consts[0], pair.disparity_left_px, pair.disparity_right_px, params,
                          static_cast<float>(grid.X(col)), static_cast<float>(grid.Y(row)));
        EXPECT_NE(hit.outcome, LineOutcome::kSeen);
      } else if (u < 28 || u > 51 || v < 38 || v > 57) {
        ++kept;
        EXPECT_EQ(dem.height_m(col, row), clean.height_m(col, row)) << col << ", " << row;
      }
    }
  }
  EXPECT_GE(hidden, 10);
  EXPECT_GE(kept, 500);
}

// Two overlapping pairs: a cell's height is the inverse-variance mean of the heights of the pairs
// that saw it (the first-choice candidates, or where none did, the others with
// second_choice_pairs: the contract's step 9), with sigma = (sum 1/s_i^2)^-1/2 and the better pair
// named, here recomputed in double from each pair's line stage. One pair's disparities carry a bias
// of 0.5 px, so the two pairs' heights differ and the weighting shows.
TEST(RayCast, TwoPairsCombinedByPrecision) {
  AnalyticScene scene;
  scene.slope_y = 0.03;
  RayCastPair a = MastPair(scene, 0);
  RayCastPair b = MastPair(scene, 25);
  b.segment = 1;
  for (Image<float>* m : {&b.disparity_left_px, &b.disparity_right_px}) {
    for (int v = 0; v < m->height(); ++v) {
      for (int u = 0; u < m->width(); ++u) (*m)(u, v) += 0.5f;
    }
  }
  const std::vector<RayCastPair> pairs = {a, b};
  const terrain::DemGrid grid = MakeGrid(-2.0, 5.0, 0.1, 41, 46);
  RayCastOptions options;
  options.second_choice_pairs = true;
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, options);
  const CastParams params = MakeCastParams(options);
  // The reference stage (steps 2-9), before step 10's neighbour check of second-choice cells.
  terrain::SiteDem dem = UnseenDem(grid);
  ref::RayCastCells(pairs, consts, params, dem);
  long long both = 0, fallback = 0;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      const float x = static_cast<float>(grid.X(col)), y = static_cast<float>(grid.Y(row));
      LineHit hits[2];
      bool first[2];
      for (int i = 0; i < 2; ++i) {
        first[i] = ref::IsCandidate(consts[i], params, x, y);
        hits[i] = ref::CastLine(consts[i], pairs[i].disparity_left_px, pairs[i].disparity_right_px,
                                params, x, y);
      }
      std::vector<int> used;
      for (int i = 0; i < 2; ++i) {
        if (first[i] && hits[i].outcome == LineOutcome::kSeen) used.push_back(i);
      }
      if (used.empty()) {
        for (int i = 0; i < 2; ++i) {
          if (!first[i] && hits[i].outcome == LineOutcome::kSeen) used.push_back(i);
        }
        fallback += used.empty() ? 0 : 1;
      }
      const float h = dem.height_m(col, row);
      EXPECT_EQ(dem.count(col, row), static_cast<float>(used.size())) << col << ", " << row;
      if (used.empty()) {
        EXPECT_FALSE(std::isfinite(h));
        EXPECT_EQ(dem.pair(col, row), -1);
        continue;
      }
      double sw = 0, swh = 0, best = INFINITY;
      int best_pair = -1;
      for (int i : used) {
        const double w = 1 / std::pow(double(hits[i].sigma_m), 2);
        sw += w;
        swh += w * hits[i].height_m;
        if (hits[i].sigma_m < best) {
          best = hits[i].sigma_m;
          best_pair = i;
        }
      }
      // float32 sums of two terms: a few ulps of heights below 1 m, of sigmas.
      EXPECT_NEAR(h, swh / sw, 1e-6) << col << ", " << row;
      EXPECT_NEAR(dem.sigma_m(col, row), 1 / std::sqrt(sw), 1e-6 / std::sqrt(sw));
      EXPECT_EQ(dem.pair(col, row), best_pair);
      if (used.size() == 2) {
        ++both;
        EXPECT_GT(std::abs(hits[0].height_m - hits[1].height_m), 1e-3);  // the weights matter
      }
    }
  }
  EXPECT_GE(both, 100);
  EXPECT_GE(fallback, 10);
}

// The same input gives the same bits: twice, and on 1, 2 or 3 threads, for both CPU backends.
// Step 10's neighbour check of second-choice cells: on a smooth slope every second-choice
// height next to a first-choice cell agrees with it and is kept; moved up 1 m (an outlier),
// every one is dropped; first-choice cells are never touched; without second choices the check
// does nothing.
TEST(RayCast, SecondChoiceHeightsCheckedAgainstTheirNeighbours) {
  AnalyticScene scene;
  scene.slope_y = 0.03;
  RayCastPair a = MastPair(scene, 0);
  RayCastPair b = MastPair(scene, 25);
  b.segment = 1;
  const std::vector<RayCastPair> pairs = {a, b};
  const terrain::DemGrid grid = MakeGrid(-2.0, 5.0, 0.1, 41, 46);
  RayCastOptions options;
  options.second_choice_pairs = true;
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, options);
  const CastParams params = MakeCastParams(options);
  terrain::SiteDem cast = UnseenDem(grid);
  ref::RayCastCells(pairs, consts, params, cast);
  std::vector<char> second(static_cast<size_t>(grid.cells()), 0);
  const auto at = [&](int c, int r) { return static_cast<size_t>(r) * grid.width + c; };
  long long num_second = 0;
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      const int i = static_cast<int>(cast.pair(c, r));
      if (i < 0) continue;
      const float x = static_cast<float>(grid.X(c)), y = static_cast<float>(grid.Y(r));
      second[at(c, r)] = !ref::IsCandidate(consts[static_cast<size_t>(i)], params, x, y);
      num_second += second[at(c, r)];
    }
  }
  ASSERT_GE(num_second, 10);
  // A first-choice cell with a height within two cells.
  const auto has_first_neighbour = [&](int c, int r) {
    for (int dr = -2; dr <= 2; ++dr) {
      for (int dc = -2; dc <= 2; ++dc) {
        const int cn = c + dc, rn = r + dr;
        if (cn < 0 || rn < 0 || cn >= grid.width || rn >= grid.height) continue;
        if (!second[at(cn, rn)] && std::isfinite(cast.height_m(cn, rn))) return true;
      }
    }
    return false;
  };
  for (double offset_m : {0.0, 1.0}) {
    terrain::SiteDem dem = cast;
    for (int r = 0; r < grid.height; ++r) {
      for (int c = 0; c < grid.width; ++c) {
        if (second[at(c, r)]) dem.height_m(c, r) += static_cast<float>(offset_m);
      }
    }
    const terrain::SiteDem before = dem;
    GateSecondChoice(consts, params, dem);
    long long kept = 0, checked = 0;
    for (int r = 0; r < grid.height; ++r) {
      for (int c = 0; c < grid.width; ++c) {
        if (!second[at(c, r)]) {
          const float h = dem.height_m(c, r), h0 = before.height_m(c, r);
          EXPECT_EQ(std::memcmp(&h, &h0, sizeof(float)), 0) << c << ", " << r;
          EXPECT_EQ(dem.count(c, r), before.count(c, r));
          continue;
        }
        const bool is_kept = std::isfinite(dem.height_m(c, r));
        kept += is_kept;
        if (!is_kept) {
          EXPECT_EQ(dem.count(c, r), 0);
          EXPECT_EQ(dem.pair(c, r), -1);
        }
        if (offset_m == 0 && has_first_neighbour(c, r)) {
          ++checked;
          EXPECT_TRUE(is_kept) << "agreeing second-choice height dropped at " << c << ", " << r;
        }
      }
    }
    if (offset_m == 0) {
      EXPECT_GE(checked, 10);
      EXPECT_GE(kept, checked);
    } else {
      EXPECT_EQ(kept, 0) << "second-choice heights 1 m off kept";
    }
  }
  // Without second choices the check leaves the DEM as it is.
  CastParams first_only = params;
  first_only.second_choice = 0;
  terrain::SiteDem dem = cast;
  GateSecondChoice(consts, first_only, dem);
  EXPECT_EQ(dem.seen_cells(), cast.seen_cells());
}

TEST(RayCast, DeterministicAcrossRunsAndThreads) {
  AnalyticScene scene;
  scene.slope_x = -0.02;
  AnalyticRock rock;
  rock.x_m = 0.2;
  rock.y_m = 2.0;
  rock.radius_m = 0.3;
  scene.rocks = {rock};
  const std::vector<RayCastPair> pairs = {MastPair(scene, 0), MastPair(scene, 20)};
  const terrain::DemGrid grid = MakeGrid(-1.5, 4.5, 0.05, 61, 81);
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, {});
  const CastParams params = MakeCastParams({});
  terrain::SiteDem ref1 = UnseenDem(grid), ref2 = UnseenDem(grid);
  ref::RayCastCells(pairs, consts, params, ref1);
  ref::RayCastCells(pairs, consts, params, ref2);
  EXPECT_TRUE(SameDem(ref1, ref2));
  terrain::SiteDem first = UnseenDem(grid);
  fast::RayCastCells(pairs, consts, params, first, 1);
  EXPECT_GT(CountSeen(first), 1000);
  for (int threads : {1, 2, 3}) {
    terrain::SiteDem again = UnseenDem(grid);
    fast::RayCastCells(pairs, consts, params, again, threads);
    EXPECT_TRUE(SameDem(first, again)) << threads << " threads";
  }
}

// Gaussian noise of standard deviation sigma_px per pixel, spatially correlated as a matcher's
// errors are (its census window spans several pixels): white noise blurred by a Gaussian of
// 3 px and rescaled by the kernel's norm so that each pixel's marginal deviation is exactly
// sigma_px.
void AddCorrelatedNoise(Image<float>& map, double sigma_px, uint32_t seed) {
  constexpr int kRadius = 9;
  constexpr double kBlurPx = 3.0;
  std::vector<double> kernel(2 * kRadius + 1);
  double norm2 = 0;
  for (int i = -kRadius; i <= kRadius; ++i) {
    kernel[i + kRadius] = std::exp(-0.5 * i * i / (kBlurPx * kBlurPx));
    norm2 += kernel[i + kRadius] * kernel[i + kRadius];
  }
  const int w = map.width() + 2 * kRadius, h = map.height() + 2 * kRadius;
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0, 1);
  std::vector<double> white(static_cast<size_t>(w) * h), rows(white.size(), 0);
  for (double& x : white) x = normal(rng);
  for (int y = 0; y < h; ++y) {
    for (int x = kRadius; x < w - kRadius; ++x) {
      double acc = 0;
      for (int i = -kRadius; i <= kRadius; ++i) acc += kernel[i + kRadius] * white[y * w + x + i];
      rows[y * w + x] = acc;
    }
  }
  // The 2D kernel is the outer product: its squared norm is norm2^2.
  const double scale = sigma_px / norm2;
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      double acc = 0;
      for (int i = -kRadius; i <= kRadius; ++i) {
        acc += kernel[i + kRadius] * rows[(y + kRadius + i) * w + x + kRadius];
      }
      if (std::isfinite(map(x, y))) map(x, y) += static_cast<float>(acc * scale);
    }
  }
}

// The sigma band is calibrated: on a level plane whose disparities carry correlated noise of the
// stated disparity_sigma_px, 63-73 % of the height errors lie within one sigma (68.3 % for a
// Gaussian). Test seeds 9101-9108; development runs used seeds 1-8 (not these).
TEST(RayCast, SigmaCalibratedOnNoisyDisparities) {
  AnalyticScene scene;  // the level plane z = 0
  const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.05, 61, 91);
  RayCastOptions options;
  options.disparity_sigma_px = 0.3;
  long long within = 0, total = 0;
  double sum_sq_ratio = 0;
  for (uint32_t seed = 9101; seed <= 9108; ++seed) {
    RayCastPair pair = MastPair(scene);
    AddCorrelatedNoise(pair.disparity_left_px, options.disparity_sigma_px, seed);
    AddCorrelatedNoise(pair.disparity_right_px, options.disparity_sigma_px, seed + 5000);
    const terrain::SiteDem dem = RayCastDem({pair}, grid, options, Backend::kCpuReference);
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        const float h = dem.height_m(col, row);
        if (!std::isfinite(h)) continue;
        const double ratio = std::abs(h) / dem.sigma_m(col, row);
        ++total;
        within += ratio <= 1 ? 1 : 0;
        sum_sq_ratio += ratio * ratio;
      }
    }
  }
  const double share = static_cast<double>(within) / total;
  std::printf("%lld heights, %.1f %% within one sigma, rms error / sigma %.3f\n", total,
              100 * share, std::sqrt(sum_sq_ratio / total));
  EXPECT_GT(total, 8 * 1500);
  EXPECT_GE(share, 0.63);
  EXPECT_LE(share, 0.73);
}

TEST(RayCast, BadInputNamesFieldAndValue) {
  AnalyticScene scene;
  const RayCastPair pair = MastPair(scene);
  const terrain::DemGrid grid = MakeGrid(-1, 3, 0.1, 10, 10);
  auto message = [&](const std::vector<RayCastPair>& pairs, const terrain::DemGrid& g,
                     const RayCastOptions& o, Backend backend) -> std::string {
    try {
      RayCastDem(pairs, g, o, backend);
    } catch (const InvalidArgument& e) {
      return e.what();
    } catch (const DeviceUnavailableError& e) {
      return std::string("device: ") + e.what();
    }
    return "no error";
  };
  RayCastOptions o;
  o.step_px = 0;
  EXPECT_NE(message({pair}, grid, o, Backend::kCpu).find("RayCastOptions.step_px=0"),
            std::string::npos);
  o = {};
  o.height_max_m = -5;
  EXPECT_NE(message({pair}, grid, o, Backend::kCpu).find("RayCastOptions.height_max_m=-5"),
            std::string::npos);
  o = {};
  o.disparity_sigma_px = NAN;
  EXPECT_NE(message({pair}, grid, o, Backend::kCpu).find("disparity_sigma_px=nan"),
            std::string::npos);
  terrain::DemGrid g = grid;
  g.posting_m = 0;
  EXPECT_NE(message({pair}, g, {}, Backend::kCpu).find("grid.posting_m=0"), std::string::npos);
  g = grid;
  g.width = 0;
  EXPECT_NE(message({pair}, g, {}, Backend::kCpu).find("size 0x10"), std::string::npos);
  RayCastPair bad = pair;
  bad.rig.baseline_m = 0;
  bad.segment = 7;
  const std::string m = message({pair, bad}, grid, {}, Backend::kCpu);
  EXPECT_NE(m.find("pairs[1] (ring 0, segment 7).rig.baseline_m=0"), std::string::npos) << m;
  bad = pair;
  bad.disparity_right_px = Image<float>(5, 5);
  EXPECT_NE(message({bad}, grid, {}, Backend::kCpuReference).find("disparity_right_px: 5x5x1"),
            std::string::npos);
  // kVulkan runs the Vulkan stage where a device exists (held to the reference by
  // raycast_parity_test.cc) and throws DeviceUnavailableError where none does.
  if (gpu::Context::Default()) {
    EXPECT_EQ(message({pair}, grid, {}, Backend::kVulkan), "no error");
  } else {
    EXPECT_NE(message({pair}, grid, {}, Backend::kVulkan).find("device: "), std::string::npos);
  }
  // No pair: every cell UNSEEN, not an error.
  const terrain::SiteDem empty = RayCastDem({}, grid, {}, Backend::kCpu);
  EXPECT_EQ(CountSeen(empty), 0);
  EXPECT_EQ(empty.pair(3, 3), -1);
}
}  // namespace
}  // namespace terranav::site
