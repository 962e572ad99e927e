// Parity: the Vulkan dense stages of horizon detection (shaders/horizon/detect_*.comp) against
// the CPU reference, bit-exact, over awkward sizes, padded strides and a sweep of workgroup
// shapes; then the whole detector on both backends.
#include <gtest/gtest.h>

#include <cmath>

#include "gpu/recorder.h"
#include "horizon/internal/detect_stages.h"
#include "horizon/internal/detect_stages_vk.h"
#include "terranav/horizon/detect.h"
#include "testing/images.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::horizon {
namespace {

class HorizonDetectParity : public testing::VulkanTest {};

std::ptrdiff_t Stride4(int w, int extra) { return (w + 3) / 4 * 4 + extra; }

TEST_F(HorizonDetectParity, StagesBitExactOverSizesAndTuning) {
  struct Case { int w, h, extra_stride; };
  const Case cases[] = {{1, 1, 0}, {7, 5, 4}, {17, 9, 0}, {33, 64, 8}, {631, 479, 12}};
  const VulkanTuning tunings[] = {{16, 8}, {8, 8}, {32, 4}, {64, 1}, {1, 1}};
  std::vector<float> table(kLlrTableSize);
  for (int i = 0; i < kLlrTableSize; ++i) table[i] = std::sin(0.011f * i) * 7.0f;
  for (const Case& c : cases) {
    const Image<uint8_t> grey = testing::TexturedImage(c.w, c.h, 77 + c.w);
    Image<uint8_t> counts(c.w, c.h);
    cpu::EdgeCount(grey.view(), 48, counts.view());
    SkyTrend trend;
    trend.bx_q16 = -7000;
    for (int y = 0; y < c.h; ++y) trend.row_base.push_back(60 + y / 3);
    Image<float> llr(c.w, c.h), prefix(c.w, c.h + 1);
    cpu::PixelLlr(grey.view(), counts.view(), table, trend, llr.view());
    cpu::ColumnPrefix(llr.view(), prefix.view());
    for (const VulkanTuning& t : tunings) {
      if (c.w > 100 && t.local_x * t.local_y == 1) continue;  // 1x1 groups on big images: slow
      vk::DetectStages stages(ctx_, t);
      const std::ptrdiff_t s8 = Stride4(c.w, c.extra_stride);
      gpu::DeviceImage<uint8_t> d_grey(ctx_, c.w, c.h, 1, s8), d_counts(ctx_, c.w, c.h, 1, s8);
      gpu::DeviceImage<uint32_t> d_a(ctx_, c.w, c.h), d_b(ctx_, c.w, c.h, 1, c.w + c.extra_stride);
      gpu::DeviceImage<float> d_llr(ctx_, c.w, c.h, 1, c.w + c.extra_stride);
      gpu::DeviceImage<float> d_prefix(ctx_, c.w, c.h + 1);
      gpu::Buffer d_table(ctx_, table.size() * sizeof(float));
      gpu::Buffer d_base(ctx_, trend.row_base.size() * sizeof(int32_t));
      Image<uint8_t> got_counts(c.w, c.h);
      Image<float> got_llr(c.w, c.h), got_prefix(c.w, c.h + 1);
      gpu::Recorder rec(ctx_);
      rec.Upload(d_grey, grey.view());
      rec.UploadBytes(d_table, table.data(), table.size() * sizeof(float));
      rec.UploadBytes(d_base, trend.row_base.data(), trend.row_base.size() * sizeof(int32_t));
      stages.RecordEdgeCount(rec, d_grey, 48, d_a, d_b, d_counts);
      stages.RecordPixelLlr(rec, d_grey, d_counts, d_table, d_base, trend.bx_q16, d_llr);
      stages.RecordColumnPrefix(rec, d_llr, d_prefix);
      rec.Download(d_counts, got_counts.view());
      rec.Download(d_llr, got_llr.view());
      rec.Download(d_prefix, got_prefix.view());
      rec.SubmitAndWait();
      const std::string where = std::to_string(c.w) + "x" + std::to_string(c.h) + " tuning " +
                                std::to_string(t.local_x) + "x" + std::to_string(t.local_y);
      ASSERT_TRUE(testing::ImagesNear<uint8_t>(counts.view(), got_counts.view(),
                                               testing::kHorizonFeaturesExact))
          << "edge counts, " << where;
      ASSERT_TRUE(testing::ImagesNear<float>(llr.view(), got_llr.view(), testing::kHorizonLlrExact))
          << "llr, " << where;
      ASSERT_TRUE(testing::ImagesNear<float>(prefix.view(), got_prefix.view(),
                                             testing::kHorizonPrefixExact))
          << "prefix, " << where;
    }
  }
}

TEST_F(HorizonDetectParity, RejectsMismatchedDeviceImages) {
  vk::DetectStages stages(ctx_);
  gpu::DeviceImage<uint8_t> d_grey(ctx_, 8, 8), d_counts(ctx_, 8, 7);
  gpu::DeviceImage<uint32_t> d_a(ctx_, 8, 8), d_b(ctx_, 8, 8);
  gpu::Recorder rec(ctx_);
  EXPECT_THROW(stages.RecordEdgeCount(rec, d_grey, 48, d_a, d_b, d_counts), InvalidArgument);
  gpu::DeviceImage<float> d_llr(ctx_, 8, 8), d_prefix(ctx_, 8, 8);
  EXPECT_THROW(stages.RecordColumnPrefix(rec, d_llr, d_prefix), InvalidArgument);
}

TEST_F(HorizonDetectParity, DetectorGivesTheSameCurveOnBothBackends) {
  // Bright smooth sky over textured ground with a sloping, wavy boundary; odd size.
  const int w = 301, h = 203;
  Image<uint8_t> img = testing::TexturedImage(w, h, 5);
  for (int x = 0; x < w; ++x) {
    const int row = static_cast<int>(60 + 0.1 * x + 9 * std::sin(x / 13.0));
    for (int y = 0; y < row; ++y) img(x, y) = static_cast<uint8_t>(200 - y / 4 + (x * 7 + y * 3) % 3);
  }
  auto cpu_det = HorizonDetector::Create({}, Backend::kCpu);
  const HorizonDetectionResult expected = cpu_det->Detect(img.view());
  ASSERT_TRUE(expected.success) << HorizonTerminationName(expected.termination);
  for (const VulkanTuning& t : {VulkanTuning{16, 8}, VulkanTuning{8, 4}}) {
    auto vk_det = HorizonDetector::Create({}, Backend::kVulkan, ctx_, t);
    EXPECT_EQ(vk_det->backend(), Backend::kVulkan);
    const HorizonDetectionResult actual = vk_det->Detect(img.view());
    EXPECT_EQ(actual.termination, expected.termination);
    EXPECT_EQ(actual.rows_int, expected.rows_int);
    EXPECT_EQ(actual.curve.row_px, expected.curve.row_px);
    EXPECT_EQ(actual.curve.confidence, expected.curve.confidence);
  }
}

}  // namespace
}  // namespace terranav::horizon
