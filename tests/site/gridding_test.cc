// The point-gridding baseline (GridPointsDem, terranav/site/raycast.h) on analytic scenes
// (analytic_scene.h): against a brute-force evaluation of point2dem's rule over the same points,
// a plane's heights within the bound the rule itself implies, gaps where no point falls, the
// pair count and the range cut, determinism over thread counts.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

#include "analytic_scene.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

using testing::MakeGrid;

using testing::AnalyticScene;

constexpr double kDeg = std::numbers::pi / 180;

RayCastPair MastPair(const AnalyticScene& scene, double heading_deg, int size_px = 64,
                     double f_px = 54) {
  const stereo::RectifiedRig rig = testing::MakeRectifiedRig(size_px, size_px, f_px, 0.5);
  return testing::RenderAnalyticPair(
      scene, rig, WorldFromCamera(heading_deg * kDeg, -35 * kDeg, 0, Eigen::Vector3d(0, -0.5, 1.5)),
      false);
}

// The points as the baseline makes them, written independently (double, Q-free pinhole).
std::vector<Eigen::Vector3d> Points(const RayCastPair& pair) {
  std::vector<Eigen::Vector3d> out;
  const stereo::RectifiedRig& rig = pair.rig;
  for (int v = 0; v < rig.height; ++v) {
    for (int u = 0; u < rig.width; ++u) {
      const double d = pair.disparity_left_px(u, v);
      if (!(d > 0)) continue;
      const double z = rig.f_px * rig.baseline_m / d;
      out.push_back(pair.site_from_rect_left * Eigen::Vector3d((u - rig.cx_left_px) * z / rig.f_px,
                                                               (v - rig.cy_px) * z / rig.f_px, z));
    }
  }
  return out;
}

TEST(Gridding, MatchesBruteForcePoint2demRule) {
  AnalyticScene scene;
  scene.slope_x = 0.05;
  scene.slope_y = -0.1;
  testing::AnalyticRock rock;
  rock.x_m = 0.1;
  rock.y_m = 2.0;
  rock.radius_m = 0.3;
  scene.rocks = {rock};
  const std::vector<RayCastPair> pairs = {MastPair(scene, 0), MastPair(scene, 20)};
  // 4 cm posting: finer than the points' spacing far out (gaps), coarser near the mast.
  const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.04, 76, 111);
  const terrain::SiteDem dem = GridPointsDem(pairs, grid);
  std::vector<std::vector<Eigen::Vector3d>> pts = {Points(pairs[0]), Points(pairs[1])};
  long long seen = 0, gaps_inside = 0;
  double max_diff = 0;
  for (int row = 0; row < grid.height; ++row) {
    // The points of the row's band (the rest are more than one posting from every centre).
    std::vector<std::vector<Eigen::Vector3d>> band(2);
    for (int i = 0; i < 2; ++i) {
      for (const Eigen::Vector3d& p : pts[i]) {
        if (std::abs(p.y() - grid.Y(row)) <= grid.posting_m) band[i].push_back(p);
      }
    }
    for (int col = 0; col < grid.width; ++col) {
      double sw = 0, swz = 0, swz2 = 0, best_w = 0;
      int pairs_in = 0, best = -1;
      for (int i = 0; i < 2; ++i) {
        double wi = 0;
        for (const Eigen::Vector3d& p : band[i]) {
          const double d2 = (std::pow(p.x() - grid.X(col), 2) + std::pow(p.y() - grid.Y(row), 2)) /
                            std::pow(grid.posting_m, 2);
          if (d2 > 1) continue;
          const double w = std::exp(-std::log(4.0) * d2);
          wi += w;
          sw += w;
          swz += w * p.z();
          swz2 += w * p.z() * p.z();
        }
        if (wi > 0) ++pairs_in;
        if (wi > best_w) {
          best_w = wi;
          best = i;
        }
      }
      const float h = dem.height_m(col, row);
      ASSERT_EQ(std::isfinite(h), pairs_in > 0) << col << ", " << row;
      EXPECT_EQ(dem.count(col, row), pairs_in);
      EXPECT_EQ(dem.pair(col, row), best);
      if (pairs_in == 0) {
        // A gap inside the footprint: cells on both sides of it in the row are seen.
        if (col > 0 && col + 1 < grid.width && std::isfinite(dem.height_m(col - 1, row)) &&
            std::isfinite(dem.height_m(col + 1, row))) {
          ++gaps_inside;
        }
        EXPECT_TRUE(std::isnan(dem.sigma_m(col, row)));
        continue;
      }
      ++seen;
      const double mean = swz / sw;
      max_diff = std::max(max_diff, std::abs(h - mean));
      EXPECT_NEAR(h, mean, testing::kGriddingBruteForceAbsM) << col << ", " << row;
      EXPECT_NEAR(dem.sigma_m(col, row), std::sqrt(std::max(0.0, swz2 / sw - mean * mean)),
                  testing::kGriddingBruteForceAbsM);
    }
  }
  std::printf("%lld cells seen, %lld gaps between seen cells, max |h - brute force| %.3g m\n", seen,
              gaps_inside, max_diff);
  EXPECT_GT(seen, 2000);
  EXPECT_GT(gaps_inside, 20);
}

// A tilted plane: the weighted mean of exact plane points is the plane at their weighted
// centroid, which lies within one posting of the cell centre: |error| <= |grad z| * posting (and
// for a level plane, float rounding only).
TEST(Gridding, PlaneHeightsWithinTheRulesBound) {
  for (const double slope : {0.0, 0.15}) {
    AnalyticScene scene;
    scene.slope_y = slope;
    scene.z0_m = 0.05;
    const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.1, 31, 46);
    const terrain::SiteDem dem = GridPointsDem({MastPair(scene, 0)}, grid);
    const double bound = slope * grid.posting_m + testing::kRayCastPlaneHeightAbsM;
    long long seen = 0;
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        if (!std::isfinite(dem.height_m(col, row))) continue;
        ++seen;
        EXPECT_LE(std::abs(dem.height_m(col, row) - scene.PlaneZ(grid.X(col), grid.Y(row))), bound)
            << slope << ": " << col << ", " << row;
      }
    }
    EXPECT_GT(seen, 600);
  }
}

TEST(Gridding, RangeCutAndThreadsAndBadInput) {
  AnalyticScene scene;
  const terrain::DemGrid grid = MakeGrid(-1.5, 5.0, 0.05, 61, 91);
  const std::vector<RayCastPair> pairs = {MastPair(scene, 0), MastPair(scene, 15)};
  const int saved = NumThreads();
  SetNumThreads(1);
  const terrain::SiteDem one = GridPointsDem(pairs, grid);
  SetNumThreads(3);
  const terrain::SiteDem three = GridPointsDem(pairs, grid);
  SetNumThreads(saved);
  for (const auto& [a, b] :
       {std::pair(&one.height_m, &three.height_m), std::pair(&one.sigma_m, &three.sigma_m),
        std::pair(&one.count, &three.count), std::pair(&one.pair, &three.pair)}) {
    for (int y = 0; y < a->height(); ++y) {
      EXPECT_EQ(std::memcmp(a->row(y), b->row(y), sizeof(float) * a->width()), 0) << y;
    }
  }
  // Points beyond 3 m of their camera are dropped: the far cells empty out, the near ones stay.
  GriddingOptions cut;
  cut.max_range_m = 3;
  const terrain::SiteDem near = GridPointsDem(pairs, grid, cut);
  const Eigen::Vector3d cam = testing::LeftCentre(pairs[0]);
  long long far_seen = 0, near_kept = 0, near_all = 0;
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      const double r = (Eigen::Vector3d(grid.X(col), grid.Y(row), 0) - cam).norm();
      if (r > 3 + grid.posting_m) far_seen += std::isfinite(near.height_m(col, row)) ? 1 : 0;
      if (r < 3 - grid.posting_m - 0.5 && std::isfinite(one.height_m(col, row))) {
        ++near_all;
        near_kept += std::isfinite(near.height_m(col, row)) ? 1 : 0;
      }
    }
  }
  EXPECT_EQ(far_seen, 0);
  EXPECT_GT(near_all, 100);
  EXPECT_EQ(near_kept, near_all);
  GriddingOptions bad;
  bad.max_range_m = -1;
  EXPECT_THROW(GridPointsDem(pairs, grid, bad), InvalidArgument);
  terrain::DemGrid g = grid;
  g.posting_m = -1;
  EXPECT_THROW(GridPointsDem(pairs, g), InvalidArgument);
}

}  // namespace
}  // namespace terranav::site
