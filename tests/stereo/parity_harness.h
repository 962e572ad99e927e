// The parity harness of the stereo module: one call runs every implementation on a case and
// compares it with the reference, as ncnn's layer tests run every variant from one call. Stage
// by stage where the implementations have the stage (the census: ref::, fast:: at each SIMD
// level, vk:: over a tuning sweep), then the chain (reference matcher, fast matcher at each
// level, Vulkan matcher over the sweep; census costs only, NCC has its own tolerance in
// stereo_parity_test.cc). Everything compared here is bit-exact (kCensusExact, kDisparityExact).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <span>
#include <string>

#include "gpu/recorder.h"
#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages.h"
#include "terranav/stereo/stereo_matcher.h"
#include "testing/images.h"

namespace terranav::stereo::parity {

struct ParityCase {
  std::string name;
  Image<uint8_t> left, right;  // any strides
  StereoMatcherOptions options;
};

inline std::string TuningText(const VulkanTuning& t) {
  return std::to_string(t.local_x) + "x" + std::to_string(t.local_y);
}

// ctx null: ref:: against fast:: only (this runs without a device). Use ASSERT_NO_FATAL_FAILURE.
inline void RunStereoParity(const ParityCase& c, const std::shared_ptr<gpu::Context>& ctx,
                            std::span<const VulkanTuning> tunings) {
  const int w = c.left.width(), h = c.left.height();
  const bool census = c.options.cost != MatchingCost::kNcc;

  // Stage 1, census.
  if (census) {
    const CensusWindow window = c.options.cost == MatchingCost::kCensus5x5   ? CensusWindow::k5x5
                                : c.options.cost == MatchingCost::kCensus7x7 ? CensusWindow::k7x7
                                                                             : CensusWindow::k9x7;
    Image<uint64_t> expected(w, h);
    ref::CensusTransform(c.left, window, expected);
    for (fast::SimdLevel level : fast::AvailableSimdLevels()) {
      Image<uint64_t> actual(w, h, 1, 0, w + 3);
      fast::CensusTransform(c.left, window, actual, level);
      ASSERT_TRUE(terranav::testing::ImagesEqual<uint64_t>(expected, actual))
          << c.name << ": fast:: census, simd " << fast::SimdLevelName(level);
    }
    if (ctx) {
      for (const VulkanTuning& t : tunings) {
        vk::CensusTransform kernel(ctx, window, t);
        gpu::DeviceImage<uint8_t> d_image(ctx, w, h);
        gpu::DeviceImage<uint64_t> d_codes(ctx, w, h);
        Image<uint64_t> actual(w, h);
        gpu::Recorder rec(ctx);
        rec.Upload(d_image, ImageView<const uint8_t>(c.left.view()));
        kernel.Record(rec, d_image, d_codes);
        rec.Download(d_codes, actual.view());
        rec.SubmitAndWait();
        ASSERT_TRUE(terranav::testing::ImagesEqual<uint64_t>(expected, actual))
            << c.name << ": vk:: census, tuning " << TuningText(t);
      }
    }
  }

  // The chain.
  auto reference = CreateStereoMatcherCpuReference(c.options);
  Image<int16_t> exp_l(w, h), exp_r(w, h);
  reference->Compute(c.left, c.right, exp_l, exp_r);
  for (fast::SimdLevel level : fast::AvailableSimdLevels()) {
    auto matcher = CreateStereoMatcherCpuFast(c.options, level);
    Image<int16_t> act_l(w, h, 1, 0, w + 5), act_r(w, h);
    matcher->Compute(c.left, c.right, act_l, act_r);
    const std::string what =
        c.name + ": fast:: matcher, simd " + std::string(fast::SimdLevelName(level));
    ASSERT_TRUE(terranav::testing::ImagesEqual<int16_t>(exp_l, act_l)) << what << ", left map";
    ASSERT_TRUE(terranav::testing::ImagesEqual<int16_t>(exp_r, act_r)) << what << ", right map";
  }
  if (ctx && census) {
    for (const VulkanTuning& t : tunings) {
      auto matcher = CreateStereoMatcherVk(c.options, ctx, t);
      Image<int16_t> act_l(w, h), act_r(w, h);
      matcher->Compute(c.left, c.right, act_l, act_r);
      const std::string what = c.name + ": vk:: matcher, tuning " + TuningText(t);
      ASSERT_TRUE(terranav::testing::ImagesEqual<int16_t>(exp_l, act_l)) << what << ", left map";
      ASSERT_TRUE(terranav::testing::ImagesEqual<int16_t>(exp_r, act_r)) << what << ", right map";
    }
  }
  EXPECT_GT(DisparityDensity(exp_l), 0.0) << c.name << ": the reference matched nothing";
}

}  // namespace terranav::stereo::parity
