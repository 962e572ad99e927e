// Parity: Vulkan census (shaders/stereo/census.comp) vs the CPU reference, bit-exact, over
// awkward sizes, padded strides, every window and a sweep of workgroup shapes.
#include <gtest/gtest.h>

#include "gpu/recorder.h"
#include "stereo/internal/stages.h"
#include "testing/images.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::stereo {
namespace {

class CensusParity : public testing::VulkanTest {};

TEST_F(CensusParity, BitExactOverSizesWindowsAndTuning) {
  struct Case {
    int w, h;
    std::ptrdiff_t host_stride, device_stride;
  };
  const Case cases[] = {{1, 1, -1, -1}, {7, 5, -1, 12}, {17, 9, -1, -1}, {631, 479, 640, 644}};
  const VulkanTuning tunings[] = {{16, 8}, {8, 8}, {32, 4}, {64, 1}, {1, 1}};
  for (const Case& c : cases) {
    const Image<uint8_t> image =
        testing::RandomImage<uint8_t>(c.w, c.h, 1234 + c.w, 0, 255, c.host_stride);
    for (CensusWindow window : {CensusWindow::k5x5, CensusWindow::k7x7, CensusWindow::k9x7}) {
      Image<uint64_t> expected(c.w, c.h);
      ref::CensusTransform(image, window, expected);
      for (const VulkanTuning& t : tunings) {
        if (c.w > 100 && t.local_x == 1) continue;  // 1x1 groups on the big image only cost time
        vk::CensusTransform kernel(ctx_, window, t);
        gpu::DeviceImage<uint8_t> d_image(ctx_, c.w, c.h, 1, c.device_stride);
        gpu::DeviceImage<uint64_t> d_codes(ctx_, c.w, c.h, 1, c.device_stride);
        Image<uint64_t> actual(c.w, c.h);
        gpu::Recorder rec(ctx_);
        rec.Upload(d_image, image.view());
        kernel.Record(rec, d_image, d_codes);
        rec.Download(d_codes, actual.view());
        rec.SubmitAndWait();
        ASSERT_TRUE(testing::ImagesEqual<uint64_t>(expected, actual))
            << c.w << "x" << c.h << " window " << CensusWindowName(window) << " tuning "
            << t.local_x << "x" << t.local_y;
      }
    }
  }
}

TEST_F(CensusParity, RejectsMismatchedDeviceImages) {
  vk::CensusTransform kernel(ctx_, CensusWindow::k5x5);
  gpu::DeviceImage<uint8_t> d_image(ctx_, 8, 8);
  gpu::DeviceImage<uint64_t> d_codes(ctx_, 8, 7);
  gpu::Recorder rec(ctx_);
  EXPECT_THROW(kernel.Record(rec, d_image, d_codes), InvalidArgument);
}

}  // namespace
}  // namespace terranav::stereo
