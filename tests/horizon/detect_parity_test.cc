// Parity: the fast CPU and the Vulkan dense stages of horizon detection (detect_cpu.cc,
// features_cpu.cc, shaders/horizon/detect_*.comp) against the CPU reference, bit-exact, over
// awkward sizes, padded strides and a sweep of workgroup shapes, from one harness; then the whole
// detector on every backend.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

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

struct DenseCase {
  int w, h, extra_stride;
};
constexpr DenseCase kDenseCases[] = {{1, 1, 0}, {7, 5, 4}, {17, 9, 0}, {33, 64, 8}, {631, 479, 12}};
constexpr VulkanTuning kTunings[] = {{16, 8}, {8, 8}, {32, 4}, {64, 1}, {1, 1}};

// The parity harness of the detector's dense stages: on one case it runs the ref:: stages (the
// specification), the fast:: stages (Backend::kCpu: fast edge count, fused llr + prefix) and,
// when ctx is set, the vk:: stages over every tuning, and compares each stage with the
// reference (kHorizonFeaturesExact, kHorizonLlrExact, kHorizonPrefixExact: bit-exact).
void DenseStagesParity(const DenseCase& c, const std::shared_ptr<gpu::Context>& ctx) {
  std::vector<float> table(kLlrTableSize);
  for (int i = 0; i < kLlrTableSize; ++i) table[i] = std::sin(0.011f * i) * 7.0f;
  const Image<uint8_t> textured = testing::TexturedImage(c.w, c.h, 77 + c.w);
  Image<uint8_t> grey(c.w, c.h, 1, 0, c.w + c.extra_stride);  // a padded host stride
  for (int y = 0; y < c.h; ++y) {
    for (int x = 0; x < c.w; ++x) grey(x, y) = textured(x, y);
  }
  SkyTrend trend;
  trend.bx_q16 = -7000;
  for (int y = 0; y < c.h; ++y) trend.row_base.push_back(60 + y / 3);
  const std::string size = std::to_string(c.w) + "x" + std::to_string(c.h);

  // ref::
  Image<uint8_t> counts(c.w, c.h);
  ref::EdgeCount(grey.view(), 48, counts.view());
  Image<float> llr(c.w, c.h), prefix(c.w, c.h + 1);
  ref::PixelLlr(grey.view(), counts.view(), table, trend, llr.view());
  ref::ColumnPrefix(llr.view(), prefix.view());

  // fast:: (the production path of Backend::kCpu, the fused prefix included)
  {
    Image<uint8_t> fast_counts(c.w, c.h, 1, 0, c.w + 3);
    fast::EdgeCount(grey.view(), 48, fast_counts.view());
    ASSERT_TRUE(testing::ImagesNear<uint8_t>(counts.view(), fast_counts.view(),
                                             testing::kHorizonFeaturesExact))
        << "fast:: edge counts, " << size;
    Image<float> fast_prefix(c.w, c.h + 1, 1, 0.0f, c.w + 5);
    fast::LlrPrefix(grey.view(), counts.view(), table, trend, fast_prefix.view());
    ASSERT_TRUE(
        testing::ImagesNear<float>(prefix.view(), fast_prefix.view(), testing::kHorizonPrefixExact))
        << "fast:: llr + prefix, " << size;
    SkyTrend flat;  // no row bases: the 128 default of DetrendedIntensity
    flat.bx_q16 = 3000;
    Image<float> flat_llr(c.w, c.h), flat_prefix(c.w, c.h + 1), fast_flat(c.w, c.h + 1);
    ref::PixelLlr(grey.view(), counts.view(), table, flat, flat_llr.view());
    ref::ColumnPrefix(flat_llr.view(), flat_prefix.view());
    fast::LlrPrefix(grey.view(), counts.view(), table, flat, fast_flat.view());
    ASSERT_TRUE(testing::ImagesNear<float>(flat_prefix.view(), fast_flat.view(),
                                           testing::kHorizonPrefixExact))
        << "fast:: llr + prefix without row bases, " << size;
  }
  if (!ctx) return;

  // vk::, over the tuning sweep
  for (const VulkanTuning& t : kTunings) {
    if (c.w > 100 && t.local_x * t.local_y == 1) continue;  // 1x1 groups on big images: slow
    vk::DetectStages stages(ctx, t);
    const std::ptrdiff_t s8 = Stride4(c.w, c.extra_stride);
    gpu::DeviceImage<uint8_t> d_grey(ctx, c.w, c.h, 1, s8), d_counts(ctx, c.w, c.h, 1, s8);
    gpu::DeviceImage<uint32_t> d_a(ctx, c.w, c.h), d_b(ctx, c.w, c.h, 1, c.w + c.extra_stride);
    gpu::DeviceImage<float> d_llr(ctx, c.w, c.h, 1, c.w + c.extra_stride);
    gpu::DeviceImage<float> d_prefix(ctx, c.w, c.h + 1);
    gpu::Buffer d_table(ctx, table.size() * sizeof(float));
    gpu::Buffer d_base(ctx, trend.row_base.size() * sizeof(int32_t));
    Image<uint8_t> got_counts(c.w, c.h);
    Image<float> got_llr(c.w, c.h), got_prefix(c.w, c.h + 1);
    gpu::Recorder rec(ctx);
    rec.Upload(d_grey, ImageView<const uint8_t>(grey.view()));
    rec.UploadBytes(d_table, table.data(), table.size() * sizeof(float));
    rec.UploadBytes(d_base, trend.row_base.data(), trend.row_base.size() * sizeof(int32_t));
    stages.RecordEdgeCount(rec, d_grey, 48, d_a, d_b, d_counts);
    stages.RecordPixelLlr(rec, d_grey, d_counts, d_table, d_base, trend.bx_q16, d_llr);
    stages.RecordColumnPrefix(rec, d_llr, d_prefix);
    rec.Download(d_counts, got_counts.view());
    rec.Download(d_llr, got_llr.view());
    rec.Download(d_prefix, got_prefix.view());
    rec.SubmitAndWait();
    const std::string where =
        size + " tuning " + std::to_string(t.local_x) + "x" + std::to_string(t.local_y);
    ASSERT_TRUE(testing::ImagesNear<uint8_t>(counts.view(), got_counts.view(),
                                             testing::kHorizonFeaturesExact))
        << "vk:: edge counts, " << where;
    ASSERT_TRUE(testing::ImagesNear<float>(llr.view(), got_llr.view(), testing::kHorizonLlrExact))
        << "vk:: llr, " << where;
    ASSERT_TRUE(
        testing::ImagesNear<float>(prefix.view(), got_prefix.view(), testing::kHorizonPrefixExact))
        << "vk:: prefix, " << where;
  }
}

// Without a device: ref:: against fast:: only (this runs wherever the tests run).
TEST(HorizonDetectFastParity, FastStagesBitExactOverSizes) {
  for (const DenseCase& c : kDenseCases) {
    DenseStagesParity(c, nullptr);
    if (HasFatalFailure()) return;
  }
}

TEST_F(HorizonDetectParity, StagesBitExactOverSizesAndTuning) {
  for (const DenseCase& c : kDenseCases) {
    DenseStagesParity(c, ctx_);
    if (HasFatalFailure()) return;
  }
}

// A bright smooth sky over textured ground with a sloping, wavy boundary; odd size.
Image<uint8_t> SkyOverGround() {
  const int w = 301, h = 203;
  Image<uint8_t> img = testing::TexturedImage(w, h, 5);
  for (int x = 0; x < w; ++x) {
    const int row = static_cast<int>(60 + 0.1 * x + 9 * std::sin(x / 13.0));
    for (int y = 0; y < row; ++y)
      img(x, y) = static_cast<uint8_t>(200 - y / 4 + (x * 7 + y * 3) % 3);
  }
  return img;
}

// The whole detector: Backend::kCpu (fast:: stages) gives the curve of Backend::kCpuReference.
TEST(HorizonDetectFastParity, DetectorFastEqualsReference) {
  const Image<uint8_t> img = SkyOverGround();
  auto ref_det = HorizonDetector::Create({}, Backend::kCpuReference);
  EXPECT_EQ(ref_det->backend(), Backend::kCpuReference);
  const HorizonDetectionResult expected = ref_det->Detect(img.view());
  ASSERT_TRUE(expected.success) << HorizonTerminationName(expected.termination);
  auto fast_det = HorizonDetector::Create({}, Backend::kCpu);
  EXPECT_EQ(fast_det->backend(), Backend::kCpu);
  const HorizonDetectionResult actual = fast_det->Detect(img.view());
  EXPECT_EQ(actual.termination, expected.termination);
  EXPECT_EQ(actual.rows_int, expected.rows_int);
  EXPECT_EQ(actual.curve.row_px, expected.curve.row_px);
  EXPECT_EQ(actual.curve.confidence, expected.curve.confidence);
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
  const Image<uint8_t> img = SkyOverGround();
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
