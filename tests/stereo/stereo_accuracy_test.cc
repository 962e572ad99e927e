// Accuracy of the stereo matcher on synthetic pairs with exact ground truth (stereo_scenes.h):
// slanted planes (sub-pixel disparities) and fronto-parallel steps, whose occluded strip must be
// invalidated by the left-right check rather than filled.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "stereo_scenes.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {
namespace {

struct Stats {
  long long n = 0, valid = 0, within_half = 0, within_one = 0;
  double sum_abs = 0;
  double density() const { return n ? static_cast<double>(valid) / n : 0; }
  double half() const { return valid ? static_cast<double>(within_half) / valid : 0; }
  double one() const { return valid ? static_cast<double>(within_one) / valid : 0; }
  double mean_abs() const { return valid ? sum_abs / valid : 0; }
};

// Over the pixels with margin `m` from the borders and x >= x_min, where `use` is true.
template <typename Use>
Stats Measure(const Image<int16_t>& d, const Image<float>& gt, int m, int x_min, Use use) {
  Stats s;
  for (int y = m; y < d.height() - m; ++y)
    for (int x = std::max(m, x_min); x < d.width() - m; ++x) {
      if (!use(x, y)) continue;
      ++s.n;
      if (d(x, y) == kInvalidDisparityQ4) continue;
      ++s.valid;
      const double e = std::abs(d(x, y) / 16.0 - gt(x, y));
      s.sum_abs += e;
      s.within_half += e <= 0.5;
      s.within_one += e <= 1.0;
    }
  return s;
}

Image<int16_t> Match(const scenes::SyntheticPair& p, const StereoMatcherOptions& o) {
  auto m = StereoMatcher::Create(o, Backend::kCpu);
  Image<int16_t> d(p.left.width(), p.left.height());
  m->Compute(p.left, p.right, d);
  return d;
}

TEST(StereoAccuracy, SlantedPlaneSubpixel) {
  // d from 8 to about 26 px across the image.
  const auto p = scenes::SlantedPlane(200, 120, 8.0, 0.07, 0.03);
  for (MatchingCost cost :
       {MatchingCost::kCensus9x7, MatchingCost::kCensus5x5, MatchingCost::kNcc}) {
    for (int paths : {1, 4, 8}) {
      StereoMatcherOptions o;
      o.num_disparities = 32;
      o.cost = cost;
      o.paths = paths;
      const Stats s = Measure(Match(p, o), p.disparity, 6, 32, [](int, int) { return true; });
      std::printf(
          "plane %-10s %d paths: density %.3f, |e|<=0.5 %.3f, |e|<=1 %.3f, mean |e| %.3f px\n",
          std::string(MatchingCostName(cost)).c_str(), paths, s.density(), s.half(), s.one(),
          s.mean_abs());
      const std::string what =
          std::string(MatchingCostName(cost)) + " paths " + std::to_string(paths);
      EXPECT_GT(s.density(), paths == 1 ? 0.85 : 0.95) << what;
      EXPECT_GT(s.one(), 0.99) << what;  // bad-1 below 1 %
      EXPECT_GT(s.half(), 0.90) << what;
      EXPECT_LT(s.mean_abs(), 0.25) << what;  // the parabola step is worth its name
    }
  }
}

TEST(StereoAccuracy, StepIsExactAndItsOcclusionInvalidated) {
  // Background at 6 px, a rectangle in front at 18 px: the 12 px strip left of the rectangle is
  // seen only by the left camera.
  const auto p = scenes::Step(200, 110, 6, 18, 70, 140, 25, 85);
  for (int paths : {4, 8}) {
    StereoMatcherOptions o;
    o.num_disparities = 32;
    o.paths = paths;
    const Image<int16_t> d = Match(p, o);
    // Visible pixels away from the depth edges (census window + median): exact integer disparity.
    auto near_edge = [&](int x, int y) {
      for (int j = -5; j <= 5; ++j)
        for (int i = -6; i <= 6; ++i) {
          const int xx = std::clamp(x + i, 0, 199), yy = std::clamp(y + j, 0, 109);
          if (p.disparity(xx, yy) != p.disparity(x, y) || p.occluded(xx, yy)) return true;
        }
      return false;
    };
    long long n = 0, exact = 0;
    for (int y = 5; y < 105; ++y)
      for (int x = 32; x < 195; ++x) {
        if (p.occluded(x, y) || near_edge(x, y)) continue;
        ++n;
        exact += d(x, y) != kInvalidDisparityQ4 && std::lround(d(x, y) / 16.0) == p.disparity(x, y);
      }
    // Occluded strip: invalid, or (at its border) at most 1 px from a true disparity nearby.
    long long occ = 0, occ_invalid = 0, occ_nonsense = 0;
    for (int y = 30; y < 80; ++y)
      for (int x = 0; x < 200; ++x) {
        if (!p.occluded(x, y)) continue;
        ++occ;
        if (d(x, y) == kInvalidDisparityQ4) {
          ++occ_invalid;
        } else {
          const double v = d(x, y) / 16.0;
          occ_nonsense += std::abs(v - 6) > 1 && std::abs(v - 18) > 1;
        }
      }
    std::printf(
        "step %d paths: exact %.4f of %lld visible, occluded invalid %.3f of %lld, nonsense %lld\n",
        paths, static_cast<double>(exact) / n, n, static_cast<double>(occ_invalid) / occ, occ,
        occ_nonsense);
    EXPECT_GT(static_cast<double>(exact) / n, 0.995) << paths;
    EXPECT_GT(static_cast<double>(occ_invalid) / occ, 0.85) << paths;
    EXPECT_EQ(occ_nonsense, 0) << paths;
  }
}

TEST(StereoAccuracy, NegativeAndOffsetRanges) {
  // The same plane shifted by -20 px: found with min_disparity = -32.
  const auto p = scenes::SlantedPlane(160, 60, -20.0, 0.02, 0.0);
  StereoMatcherOptions o;
  o.min_disparity = -32;
  o.num_disparities = 32;
  const Stats s = Measure(Match(p, o), p.disparity, 6, 0, [](int x, int) { return x < 120; });
  EXPECT_GT(s.density(), 0.9);
  EXPECT_GT(s.one(), 0.99);
}

// Disparities beyond 256 (the lander's innermost ring at 1024 px spans about 280 px): a plane
// from 270 to about 292 px, matched over [0, 320) and [16, 320) (spans of 320 and 304) and over
// [256, 304) (a narrow span offset past 256), with the bounds of SlantedPlaneSubpixel. Columns
// x >= 300 see the plane in both images (x - d >= 15).
TEST(StereoAccuracy, DisparitiesBeyond256) {
  const auto p = scenes::SlantedPlane(420, 40, 270.0, 0.05, 0.02);
  struct Range {
    int min_d, num_d;
  };
  for (const Range& r : {Range{0, 320}, Range{16, 304}, Range{256, 48}}) {
    StereoMatcherOptions o;
    o.min_disparity = r.min_d;
    o.num_disparities = r.num_d;
    const Stats s = Measure(Match(p, o), p.disparity, 6, 300, [](int, int) { return true; });
    std::printf("beyond 256, d [%d, %d): density %.3f, |e|<=0.5 %.3f, |e|<=1 %.3f, mean |e| %.3f\n",
                r.min_d, r.min_d + r.num_d, s.density(), s.half(), s.one(), s.mean_abs());
    const std::string what =
        "d [" + std::to_string(r.min_d) + ", " + std::to_string(r.min_d + r.num_d) + ")";
    EXPECT_GT(s.density(), 0.95) << what;
    EXPECT_GT(s.one(), 0.99) << what;  // bad-1 below 1 %
    EXPECT_GT(s.half(), 0.90) << what;
    EXPECT_LT(s.mean_abs(), 0.25) << what;
  }
}

}  // namespace
}  // namespace terranav::stereo
