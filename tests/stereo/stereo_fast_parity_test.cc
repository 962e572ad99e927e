// Parity of the fast CPU stereo path (stereo_fast_cpu.cc) with the reference matcher: bit-exact
// left and right maps for every cost, path count and filter setting, at awkward sizes (several
// row blocks with a partial last one, padded strides, negative minimum disparity), at every SIMD
// level this build and CPU have (stages_fast.h; scalar always); and TERRANAV_SIMD.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <vector>

#include "parity_harness.h"
#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages_fast.h"
#include "stereo_scenes.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"
#include "terranav/stereo/stereo_matcher.h"
#include "testing/images.h"
#include "testing/tolerances.h"

namespace terranav::stereo {
namespace {

struct Case {
  int w, h, min_d, num_d;
};

// Returns the reference's left and right maps.
std::pair<Image<int16_t>, Image<int16_t>> ExpectParity(const StereoMatcherOptions& o,
                                                       const Image<uint8_t>& left,
                                                       const Image<uint8_t>& right,
                                                       const std::string& what) {
  auto ref = StereoMatcher::Create(o, Backend::kCpuReference);
  const int w = left.width(), h = left.height();
  Image<int16_t> dl_ref(w, h), dr_ref(w, h);
  ref->Compute(left, right, dl_ref, dr_ref);
  for (fast::SimdLevel level : fast::AvailableSimdLevels()) {
    auto fast_matcher = CreateStereoMatcherCpuFast(o, level);
    Image<int16_t> dl_fast(w, h, 1, 0, w + 3), dr_fast(w, h);
    fast_matcher->Compute(left, right, dl_fast, dr_fast);
    const std::string at = what + ", simd " + std::string(fast::SimdLevelName(level));
    EXPECT_TRUE(terranav::testing::ImagesEqual<int16_t>(dl_ref, dl_fast)) << at << " (left map)";
    EXPECT_TRUE(terranav::testing::ImagesEqual<int16_t>(dr_ref, dr_fast)) << at << " (right map)";
    EXPECT_GT(DisparityDensity(dl_fast), 0.0) << at;
  }
  return {std::move(dl_ref), std::move(dr_ref)};
}

// Pixels of a q4 map whose valid disparity is above `px`.
int CountAbove(const Image<int16_t>& q4, int px) {
  int n = 0;
  for (int y = 0; y < q4.height(); ++y)
    for (int x = 0; x < q4.width(); ++x) n += q4(x, y) != kInvalidDisparityQ4 && q4(x, y) > 16 * px;
  return n;
}

TEST(StereoFastParity, CensusAllPathCountsAndFilters) {
  const Case cases[] = {{37, 23, 0, 16}, {131, 67, 5, 32}, {64, 33, -7, 16}, {80, 17, 0, 48}};
  for (const Case& c : cases) {
    const auto scene = scenes::SlantedPlane(c.w, c.h, 4.0 + c.min_d, 0.05, 0.02);
    Image<uint8_t> left(c.w, c.h, 1, 0, c.w + 5);  // padded stride
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) left(x, y) = scene.left(x, y);
    for (MatchingCost cost :
         {MatchingCost::kCensus9x7, MatchingCost::kCensus7x7, MatchingCost::kCensus5x5}) {
      for (int paths : {1, 4, 8}) {
        for (int variant = 0; variant < 2; ++variant) {
          StereoMatcherOptions o;
          o.min_disparity = c.min_d;
          o.num_disparities = c.num_d;
          o.cost = cost;
          o.paths = paths;
          o.p2_edge_adaptive = variant == 0;
          o.subpixel = variant == 0;
          o.lr_check = variant == 0;
          o.median = variant == 1;
          o.uniqueness_ratio = variant == 0 ? 10 : 0;
          o.speckle_window_size = variant == 0 ? 20 : 0;
          ExpectParity(o, left, scene.right,
                       std::string(MatchingCostName(cost)) + " paths " + std::to_string(paths) +
                           " variant " + std::to_string(variant) + " size " + std::to_string(c.w) +
                           "x" + std::to_string(c.h));
        }
      }
    }
  }
}

TEST(StereoFastParity, RandomImagesWithSteps) {
  const auto scene = scenes::Step(97, 51, 3, 11, 30, 60, 10, 40);
  const Image<uint8_t> noise_l = terranav::testing::RandomImage<uint8_t>(97, 51, 7);
  const Image<uint8_t> noise_r = terranav::testing::RandomImage<uint8_t>(97, 51, 8);
  for (int paths : {4, 8}) {
    StereoMatcherOptions o;
    o.num_disparities = 32;
    o.paths = paths;
    ExpectParity(o, scene.left, scene.right, "step paths " + std::to_string(paths));
    o.lr_check = false;  // independent noise: keep some output to compare
    o.uniqueness_ratio = 0;
    o.speckle_window_size = 0;
    ExpectParity(o, noise_l, noise_r, "noise paths " + std::to_string(paths));
  }
}

TEST(StereoFastParity, NccIsBitExact) {
  // The fast path computes NCC with the reference function (per strip), so it is bit-exact too.
  const auto scene = scenes::SlantedPlane(45, 21, 6.0, 0.03, 0.0);
  StereoMatcherOptions o;
  o.num_disparities = 16;
  o.cost = MatchingCost::kNcc;
  o.ncc_window = 5;
  o.p1 = 4;
  o.p2 = 60;
  for (int paths : {1, 8}) {
    o.paths = paths;
    ExpectParity(o, scene.left, scene.right, "ncc paths " + std::to_string(paths));
  }
}

// Spans above 256 (the lander's innermost ring at 1024 px needs about 280 px): a plane at 270 to
// 288 px, matched over [0, 320) and [16, 304), with every filter and without the filters. The
// winners above d = 255 must exist in both reference maps, or the test would not reach the WTA
// keys' disparity field (stereo_fast_kernels.inc) beyond 8 bits.
TEST(StereoFastParity, SpanAbove256) {
  const auto scene = scenes::SlantedPlane(352, 24, 270.0, 0.05, 0.02);
  struct Span {
    int min_d, num_d, paths;
    bool filters;
  };
  for (const Span& c : {Span{0, 320, 8, true}, Span{16, 288, 4, false}}) {
    StereoMatcherOptions o;
    o.min_disparity = c.min_d;
    o.num_disparities = c.num_d;
    o.paths = c.paths;
    if (!c.filters) {
      o.median = false;
      o.lr_check = false;
      o.speckle_window_size = 0;
      o.uniqueness_ratio = 0;
      o.subpixel = false;
    }
    const std::string what = "d [" + std::to_string(c.min_d) + ", +" + std::to_string(c.num_d) +
                             ") paths " + std::to_string(c.paths);
    const auto [left_map, right_map] = ExpectParity(o, scene.left, scene.right, what);
    EXPECT_GT(CountAbove(left_map, 260), 500) << what;
    EXPECT_GT(CountAbove(right_map, 260), 500) << what;
  }
}

// The fast path's threads (core's ThreadPool, SetNumThreads) never change a result: one matcher
// object, switched between 1, 2 and 3 threads, gives bit-identical maps (and the reference's).
TEST(StereoFastParity, SameMapsAtAnyThreadCount) {
  const auto scene = scenes::SlantedPlane(131, 67, 9.0, 0.05, 0.02);
  StereoMatcherOptions o;
  o.num_disparities = 32;
  o.paths = 8;
  o.subpixel = true;
  o.lr_check = true;
  auto fast = StereoMatcher::Create(o, Backend::kCpu);
  auto run = [&](int threads) {
    SetNumThreads(threads);
    std::pair<Image<int16_t>, Image<int16_t>> maps{Image<int16_t>(131, 67),
                                                   Image<int16_t>(131, 67)};
    fast->Compute(scene.left, scene.right, maps.first, maps.second);
    return maps;
  };
  const auto one = run(1);
  for (int threads : {2, 3, 1}) {
    const auto many = run(threads);
    EXPECT_TRUE(terranav::testing::ImagesEqual<int16_t>(one.first, many.first))
        << threads << " threads (left)";
    EXPECT_TRUE(terranav::testing::ImagesEqual<int16_t>(one.second, many.second))
        << threads << " threads (right)";
  }
  SetNumThreads(0);
  ExpectParity(o, scene.left, scene.right, "default thread count");
}

// The harness of parity_harness.h without a device: ref:: vs fast:: at every SIMD level, the
// census stage and the chain (stereo_parity_test.cc runs it with Vulkan too).
TEST(StereoFastParity, HarnessCasesWithoutDevice) {
  const auto scene = scenes::SlantedPlane(71, 37, 6.0, 0.04, 0.01);
  for (MatchingCost cost :
       {MatchingCost::kCensus9x7, MatchingCost::kCensus5x5, MatchingCost::kNcc}) {
    parity::ParityCase c{std::string(MatchingCostName(cost)), scene.left, scene.right, {}};
    c.options.num_disparities = 32;
    c.options.cost = cost;
    c.options.lr_check = true;
    ASSERT_NO_FATAL_FAILURE(parity::RunStereoParity(c, nullptr, {}));
  }
}

// The levels: scalar always; on x86-64 builds without TERRANAV_SIMD_SCALAR_ONLY, AVX2 and
// AVX-512 where the CPU has them. An unavailable level is refused with the available ones named.
TEST(StereoFastSimd, LevelsAndTheEnvironmentSwitch) {
  const std::vector<fast::SimdLevel> levels = fast::AvailableSimdLevels();
  ASSERT_FALSE(levels.empty());
  EXPECT_EQ(levels.front(), fast::SimdLevel::kScalar);
  std::string names;
  for (fast::SimdLevel l : levels) names += " " + std::string(fast::SimdLevelName(l));
  std::printf("SIMD levels built and supported here:%s\n", names.c_str());
  for (fast::SimdLevel l :
       {fast::SimdLevel::kScalar, fast::SimdLevel::kAvx2, fast::SimdLevel::kAvx512}) {
    EXPECT_EQ(fast::ParseSimdLevel(fast::SimdLevelName(l)), l);
    if (!fast::SimdLevelAvailable(l)) {
      EXPECT_THROW(fast::KernelsFor(l), InvalidArgument) << fast::SimdLevelName(l);
    } else {
      EXPECT_EQ(std::string(fast::KernelsFor(l).name), fast::SimdLevelName(l));
    }
  }
  EXPECT_THROW(fast::ParseSimdLevel("sse9"), InvalidArgument);
#if defined(TERRANAV_EXPECT_SCALAR_ONLY)
  EXPECT_EQ(levels.size(), 1u) << "a TERRANAV_SIMD_SCALAR_ONLY build has only the scalar kernels";
#endif

  const char* saved = std::getenv("TERRANAV_SIMD");
  const std::string saved_value = saved != nullptr ? saved : "";
  StereoMatcherOptions o;
  o.num_disparities = 16;
  for (fast::SimdLevel l : levels) {
    ::setenv("TERRANAV_SIMD", std::string(fast::SimdLevelName(l)).c_str(), 1);
    EXPECT_EQ(fast::DefaultSimdLevel(), l);
    auto m = StereoMatcher::Create(o, Backend::kCpu);
    EXPECT_EQ(m->device_name(), "cpu (" + std::string(fast::SimdLevelName(l)) + ")");
  }
  ::setenv("TERRANAV_SIMD", "sse9", 1);
  EXPECT_THROW(StereoMatcher::Create(o, Backend::kCpu), InvalidArgument);
  ::unsetenv("TERRANAV_SIMD");
  EXPECT_EQ(fast::DefaultSimdLevel(), levels.back());
  if (saved != nullptr) ::setenv("TERRANAV_SIMD", saved_value.c_str(), 1);
}

}  // namespace
}  // namespace terranav::stereo
