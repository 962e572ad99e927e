// fast:: vertical-line ray casting against the ref:: stage (src/site/internal/raycast_stages.h):
// the same float operations, so the same bits (tolerances.h, kRayCastFastHeightExact): every
// band and every line's outcome, on analytic scenes, on rough random maps with invalid holes, on
// pairs without a right map and on awkward grids (1x1, 7x5, one cell beside the footprint).
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <numbers>
#include <random>

#include "analytic_scene.h"
#include "site/internal/raycast_stages.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

using testing::MakeGrid;

using testing::AnalyticRock;
using testing::AnalyticScene;

constexpr double kDeg = std::numbers::pi / 180;

RayCastPair Pair(const AnalyticScene& scene, double heading_deg, int w, int h, bool right) {
  const stereo::RectifiedRig rig = testing::MakeRectifiedRig(w, h, 0.8 * w, 0.5);
  return testing::RenderAnalyticPair(
      scene, rig, WorldFromCamera(heading_deg * kDeg, -35 * kDeg, 0, Eigen::Vector3d(0, -0.5, 1.5)),
      right);
}

// Bands compared as bits (NaN included); failures print the count and the first cell.
void ExpectSameBand(const Image<float>& ref, const Image<float>& fast, const char* band) {
  long long diff = 0;
  int fx = -1, fy = -1;
  for (int y = 0; y < ref.height(); ++y) {
    for (int x = 0; x < ref.width(); ++x) {
      if (std::memcmp(&ref(x, y), &fast(x, y), sizeof(float)) != 0) {
        if (diff++ == 0) {
          fx = x;
          fy = y;
        }
      }
    }
  }
  EXPECT_EQ(diff, testing::kRayCastFastHeightExact)
      << band << ": " << diff << " cells differ, first (" << fx << ", " << fy << "): ref "
      << ref(std::max(fx, 0), std::max(fy, 0)) << " fast "
      << fast(std::max(fx, 0), std::max(fy, 0));
}

// Runs both implementations on a case: the chain (all bands, with and without the second-choice
// pairs) and the line stage for every candidate cell of every pair (outcome, height and sigma
// bits).
std::map<LineOutcome, long long> ExpectParity(const std::vector<RayCastPair>& pairs,
                                              const terrain::DemGrid& grid,
                                              const RayCastOptions& options = {}) {
  std::map<LineOutcome, long long> outcomes;
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, options);
  const CastParams params = MakeCastParams(options);
  for (int second_choice : {0, 1}) {
    CastParams chain = params;
    chain.second_choice = second_choice;
    terrain::SiteDem r = UnseenDem(grid), f = UnseenDem(grid);
    ref::RayCastCells(pairs, consts, chain, r);
    fast::RayCastCells(pairs, consts, chain, f, 2);
    ExpectSameBand(r.height_m, f.height_m, "height");
    ExpectSameBand(r.sigma_m, f.sigma_m, "sigma");
    ExpectSameBand(r.count, f.count, "count");
    ExpectSameBand(r.pair, f.pair, "pair");
  }
  long long lines = 0, mismatches = 0;
  std::vector<fast::TileBounds> bounds;
  for (const RayCastPair& p : pairs) bounds.push_back(fast::MakeTileBounds(p.disparity_left_px));
  for (size_t i = 0; i < pairs.size(); ++i) {
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        const float x = static_cast<float>(grid.X(col)), y = static_cast<float>(grid.Y(row));
        if (!ref::IsCandidate(consts[i], params, x, y)) continue;
        ++lines;
        const LineHit a = ref::CastLine(consts[i], pairs[i].disparity_left_px,
                                        pairs[i].disparity_right_px, params, x, y);
        ++outcomes[a.outcome];
        const LineHit b = fast::CastLine(consts[i], pairs[i].disparity_left_px,
                                         pairs[i].disparity_right_px, params, x, y);
        // With the tile bounds: blocks passed over must not change a bit.
        const LineHit c = fast::CastLine(consts[i], pairs[i].disparity_left_px,
                                         pairs[i].disparity_right_px, params, x, y, &bounds[i]);
        if (a.outcome != b.outcome || std::memcmp(&a.height_m, &b.height_m, 4) != 0 ||
            std::memcmp(&a.sigma_m, &b.sigma_m, 4) != 0 || a.outcome != c.outcome ||
            std::memcmp(&a.height_m, &c.height_m, 4) != 0 ||
            std::memcmp(&a.sigma_m, &c.sigma_m, 4) != 0) {
          if (mismatches++ == 0) {
            ADD_FAILURE() << "pair " << i << " cell (" << col << ", " << row << "): outcome "
                          << static_cast<int>(a.outcome) << " vs " << static_cast<int>(b.outcome)
                          << " / " << static_cast<int>(c.outcome) << ", height " << a.height_m
                          << " vs " << b.height_m << " / " << c.height_m;
          }
        }
      }
    }
  }
  EXPECT_EQ(mismatches, 0) << "of " << lines << " lines";
  return outcomes;
}

// Every candidate cell lies in its pair's cell box (the box only skips cells that would fail).
void ExpectBoxesHoldCandidates(const std::vector<RayCastPair>& pairs,
                               const terrain::DemGrid& grid) {
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, {});
  const CastParams params = MakeCastParams({});
  for (size_t i = 0; i < pairs.size(); ++i) {
    long long inside = 0;
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        if (!ref::IsCandidate(consts[i], params, static_cast<float>(grid.X(col)),
                              static_cast<float>(grid.Y(row)))) {
          continue;
        }
        ++inside;
        EXPECT_TRUE(col >= consts[i].col0 && col < consts[i].col1 && row >= consts[i].row0 &&
                    row < consts[i].row1)
            << "pair " << i << " cell (" << col << ", " << row << ")";
      }
    }
    EXPECT_GT(inside, 0);
  }
}

TEST(RayCastFastParity, AnalyticScenes) {
  AnalyticScene scene;
  scene.slope_x = 0.04;
  scene.slope_y = -0.03;
  AnalyticRock box;
  box.kind = AnalyticRock::Kind::kBox;
  box.x_m = 0.1;
  box.y_m = 1.5;
  box.radius_m = 0.12;
  box.height_m = 0.5;
  AnalyticRock dome;
  dome.x_m = -0.6;
  dome.y_m = 2.4;
  dome.radius_m = 0.3;
  scene.rocks = {box, dome};
  const std::vector<RayCastPair> pairs = {Pair(scene, 0, 64, 48, true),
                                          Pair(scene, 22, 61, 47, false)};
  const terrain::DemGrid grid = MakeGrid(-1.6, 4.0, 0.05, 57, 63);
  ExpectParity(pairs, grid);
  ExpectBoxesHoldCandidates(pairs, grid);
  RayCastOptions coarse;
  coarse.step_px = 1.7;
  coarse.max_jump_px = 0.7;
  ExpectParity(pairs, grid, coarse);
}

// Rough random disparity (a plane's field plus uniform noise of +-3 px) with invalid holes: every
// branch of the crossing search (holes above and at crossings, jumps, right-map rejections).
TEST(RayCastFastParity, RoughRandomMapsWithHoles) {
  AnalyticScene scene;
  RayCastPair pair = Pair(scene, 10, 53, 41, true);
  std::mt19937 rng(4242);  // test seed
  std::uniform_real_distribution<float> noise(-3, 3);
  std::uniform_int_distribution<int> hole(0, 9);
  for (Image<float>* m : {&pair.disparity_left_px, &pair.disparity_right_px}) {
    for (int v = 0; v < m->height(); ++v) {
      for (int u = 0; u < m->width(); ++u) {
        (*m)(u, v) = hole(rng) == 0 ? NAN : (*m)(u, v) + noise(rng);
      }
    }
  }
  const std::map<LineOutcome, long long> outcomes =
      ExpectParity({pair}, MakeGrid(-1.5, 4.5, 0.07, 43, 61));
  for (LineOutcome o : {LineOutcome::kSeen, LineOutcome::kInvalidDisparity,
                        LineOutcome::kOccludedLeft, LineOutcome::kOccludedRight}) {
    EXPECT_GT(outcomes.count(o) ? outcomes.at(o) : 0, 0) << "outcome " << static_cast<int>(o);
  }
}

TEST(RayCastFastParity, AwkwardGrids) {
  AnalyticScene scene;
  scene.slope_y = 0.05;
  const std::vector<RayCastPair> pairs = {Pair(scene, 0, 33, 17, true)};
  ExpectParity(pairs, MakeGrid(0.1, 2.0, 0.05, 1, 1));
  ExpectParity(pairs, MakeGrid(-0.3, 2.2, 0.11, 7, 5));
  ExpectParity(pairs, MakeGrid(30, 30, 0.1, 3, 2));  // far outside the footprint: all UNSEEN
}

}  // namespace
}  // namespace terranav::site
