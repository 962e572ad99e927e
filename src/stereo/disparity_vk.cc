// Vulkan disparity stages (shaders/stereo/wta.comp, median3x3.comp, lr_check.comp): winner-take-
// all with uniqueness and sub-pixel step, right map, 3x3 median and left-right check, bit-exact
// with the ref:: stages of disparity_cpu.cc.
#include "abi.h"
#include "stereo/internal/stages.h"

namespace terranav::stereo::vk {

namespace {

gpu::KernelSpec PixelSpec(const VulkanTuning& tuning, uint32_t bindings, uint32_t push_bytes) {
  gpu::KernelSpec spec;
  spec.local_x = tuning.local_x;
  spec.local_y = tuning.local_y;
  spec.num_bindings = bindings;
  spec.push_bytes = push_bytes;
  return spec;
}

void CheckQ4(const gpu::DeviceImage<int16_t>& image, const char* what) {
  TN_CHECK(image.stride() % 2 == 0 && image.channels() == 1, InvalidArgument,
           what << ": q4 map stride " << image.stride()
                << " must be even with one channel (use vk::MakeQ4Image)");
}

gpu::Groups PairGroups(const gpu::Kernel& kernel, int width, int height) {
  uint32_t g[3];
  kernel.GroupsFor(static_cast<uint32_t>((width + 1) / 2), static_cast<uint32_t>(height), 1, g);
  return gpu::Groups{g[0], g[1], 1};
}

}  // namespace

gpu::DeviceImage<int16_t> MakeQ4Image(std::shared_ptr<gpu::Context> ctx, int width, int height) {
  return gpu::DeviceImage<int16_t>(std::move(ctx), width, height, 1, (width + 1) / 2 * 2);
}

WinnerTakeAll::WinnerTakeAll(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout,
                             int min_disparity, int uniqueness_ratio, bool subpixel,
                             const VulkanTuning& tuning)
    : layout_(layout),
      min_disparity_(min_disparity),
      uniqueness_ratio_(uniqueness_ratio),
      subpixel_(subpixel) {
  TN_CHECK(uniqueness_ratio >= 0 && uniqueness_ratio < 100, InvalidArgument,
           "vk::WinnerTakeAll: uniqueness_ratio=" << uniqueness_ratio << ": must be in [0, 100)");
  kernel_ = gpu::Kernel::Get(ctx, "stereo/wta.comp", PixelSpec(tuning, 3, sizeof(abi::WtaPush)));
}

void WinnerTakeAll::Record(gpu::Recorder& rec, const gpu::Buffer& sum, int y_begin, int rows,
                           const gpu::DeviceImage<int16_t>& left_q4,
                           const gpu::DeviceImage<int16_t>& right_q4) const {
  CheckQ4(left_q4, "vk::WinnerTakeAll(left)");
  CheckQ4(right_q4, "vk::WinnerTakeAll(right)");
  const int w = left_q4.width();
  TN_CHECK(right_q4.width() == w && right_q4.height() == left_q4.height() &&
               right_q4.stride() == left_q4.stride(),
           InvalidArgument, "vk::WinnerTakeAll: left and right maps differ in size or stride");
  TN_CHECK(y_begin >= 0 && rows >= 1 && y_begin + rows <= left_q4.height(), InvalidArgument,
           "vk::WinnerTakeAll: rows [" << y_begin << ", " << y_begin + rows
                                       << ") outside the map of " << left_q4.height() << " rows");
  TN_CHECK(sum.size() >= SumStripBytes(layout_, w, rows), InvalidArgument,
           "vk::WinnerTakeAll: sum buffer of " << sum.size()
                                               << " bytes is smaller than the strip's "
                                               << SumStripBytes(layout_, w, rows));
  abi::WtaPush push{};
  push.width = static_cast<uint32_t>(w);
  push.rows = static_cast<uint32_t>(rows);
  push.y0 = static_cast<uint32_t>(y_begin);
  push.num_disparities = static_cast<uint32_t>(layout_.num_disparities);
  push.dp = static_cast<uint32_t>(layout_.padded());
  push.min_disparity = min_disparity_;
  push.uniqueness_ratio = static_cast<uint32_t>(uniqueness_ratio_);
  push.disp_stride = static_cast<uint32_t>(left_q4.stride());
  push.subpixel = subpixel_ ? 1u : 0u;
  rec.Dispatch(*kernel_, {sum}, {left_q4, right_q4}, PairGroups(*kernel_, w, rows), push);
}

Median3x3::Median3x3(std::shared_ptr<gpu::Context> ctx, const VulkanTuning& tuning) {
  kernel_ =
      gpu::Kernel::Get(ctx, "stereo/median3x3.comp", PixelSpec(tuning, 2, sizeof(abi::MedianPush)));
}

void Median3x3::Record(gpu::Recorder& rec, const gpu::DeviceImage<int16_t>& in,
                       const gpu::DeviceImage<int16_t>& out) const {
  CheckQ4(in, "vk::Median3x3(in)");
  CheckQ4(out, "vk::Median3x3(out)");
  TN_CHECK(in.width() == out.width() && in.height() == out.height() && &in != &out, InvalidArgument,
           "vk::Median3x3: in and out must be distinct maps of the same size");
  abi::MedianPush push{};
  push.width = static_cast<uint32_t>(in.width());
  push.height = static_cast<uint32_t>(in.height());
  push.in_stride = static_cast<uint32_t>(in.stride());
  push.out_stride = static_cast<uint32_t>(out.stride());
  rec.Dispatch(*kernel_, {in}, {out}, PairGroups(*kernel_, in.width(), in.height()), push);
}

LeftRightCheck::LeftRightCheck(std::shared_ptr<gpu::Context> ctx, int max_diff_px,
                               const VulkanTuning& tuning)
    : max_diff_px_(max_diff_px) {
  TN_CHECK(max_diff_px >= 0 && max_diff_px <= 2047, InvalidArgument,
           "vk::LeftRightCheck: max_diff_px=" << max_diff_px << ": must be in [0, 2047]");
  kernel_ =
      gpu::Kernel::Get(ctx, "stereo/lr_check.comp", PixelSpec(tuning, 3, sizeof(abi::LrCheckPush)));
}

void LeftRightCheck::Record(gpu::Recorder& rec, const gpu::DeviceImage<int16_t>& left_q4,
                            const gpu::DeviceImage<int16_t>& right_q4,
                            const gpu::DeviceImage<int16_t>& out) const {
  CheckQ4(left_q4, "vk::LeftRightCheck(left)");
  CheckQ4(right_q4, "vk::LeftRightCheck(right)");
  CheckQ4(out, "vk::LeftRightCheck(out)");
  TN_CHECK(left_q4.width() == right_q4.width() && left_q4.height() == right_q4.height() &&
               out.width() == left_q4.width() && out.height() == left_q4.height(),
           InvalidArgument, "vk::LeftRightCheck: left, right and out differ in size");
  abi::LrCheckPush push{};
  push.width = static_cast<uint32_t>(left_q4.width());
  push.height = static_cast<uint32_t>(left_q4.height());
  push.left_stride = static_cast<uint32_t>(left_q4.stride());
  push.right_stride = static_cast<uint32_t>(right_q4.stride());
  push.out_stride = static_cast<uint32_t>(out.stride());
  push.max_diff_q4 = static_cast<uint32_t>(16 * max_diff_px_);
  rec.Dispatch(*kernel_, {left_q4, right_q4}, {out},
               PairGroups(*kernel_, left_q4.width(), left_q4.height()), push);
}

}  // namespace terranav::stereo::vk
