// Vulkan matching costs (shaders/stereo/cost_census.comp, cost_ncc.comp, ncc_stats.comp) and the
// device disparity layout shared by the cost, SGM and WTA stages. Census is bit-exact with
// ref::CensusCost; NCC agrees with ref::NccCost within kNccCostMaxDiff (tolerances.h).
#include <algorithm>

#include "abi.h"
#include "stereo/internal/stages.h"

namespace terranav::stereo::vk {

DisparityLayout MakeDisparityLayout(const gpu::Context& ctx, int num_disparities, int threads) {
  TN_CHECK(num_disparities >= 1 && num_disparities <= kMaxNumDisparities, InvalidArgument,
           "vk::MakeDisparityLayout: num_disparities=" << num_disparities << ": must be in [1, "
                                                       << kMaxNumDisparities << "]");
  TN_CHECK(threads >= 0, InvalidArgument,
           "vk::MakeDisparityLayout: threads=" << threads << ": must be >= 0 (0: subgroup size)");
  int t = threads > 0 ? threads : static_cast<int>(std::max(ctx.info().subgroup_size, 1u));
  // At least ceil(D / kMaxDisparitiesPerThread) invocations, so that the per-invocation arrays of
  // sgm_body.glsl stay register-sized at any D. The default, one subgroup per line (no workgroup
  // barrier per step), holds D = 512 at lavapipe's subgroup of 8 with 64 per invocation.
  const int min_threads =
      (num_disparities + kMaxDisparitiesPerThread - 1) / kMaxDisparitiesPerThread;
  t = std::clamp(std::max(t, min_threads), 1, (num_disparities + 3) / 4);
  const int per_thread = ((num_disparities + t - 1) / t + 3) / 4 * 4;
  DisparityLayout layout;
  layout.num_disparities = num_disparities;
  layout.threads = t;
  layout.per_thread = per_thread;
  return layout;
}

size_t CostStripBytes(const DisparityLayout& layout, int width, int rows) {
  return static_cast<size_t>(width) * rows * layout.padded();
}

size_t SumStripBytes(const DisparityLayout& layout, int width, int rows) {
  return 2 * CostStripBytes(layout, width, rows);
}

namespace {

gpu::KernelSpec PixelSpec(const VulkanTuning& tuning, uint32_t bindings, uint32_t push_bytes) {
  gpu::KernelSpec spec;
  spec.local_x = tuning.local_x;
  spec.local_y = tuning.local_y;
  spec.num_bindings = bindings;
  spec.push_bytes = push_bytes;
  return spec;
}

void CheckStrip(const char* what, const gpu::Buffer& cost, const DisparityLayout& layout, int width,
                int height, int y_begin, int rows) {
  TN_CHECK(y_begin >= 0 && rows >= 1 && y_begin + rows <= height, InvalidArgument,
           what << ": rows [" << y_begin << ", " << y_begin + rows << ") outside the image of "
                << height << " rows");
  TN_CHECK(cost.size() >= CostStripBytes(layout, width, rows), InvalidArgument,
           what << ": cost buffer of " << cost.size() << " bytes is smaller than the strip's "
                << CostStripBytes(layout, width, rows));
}

}  // namespace

CensusCost::CensusCost(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout,
                       int min_disparity, CensusWindow window, const VulkanTuning& tuning)
    : layout_(layout), min_disparity_(min_disparity), max_cost_(GetCensusShape(window).bits()) {
  kernel_ = gpu::Kernel::Get(ctx, "stereo/cost_census.comp",
                             PixelSpec(tuning, 3, sizeof(abi::CostCensusPush)));
}

void CensusCost::Record(gpu::Recorder& rec, const gpu::DeviceImage<uint64_t>& codes_left,
                        const gpu::DeviceImage<uint64_t>& codes_right, const gpu::Buffer& cost,
                        int y_begin, int rows) const {
  TN_CHECK(codes_left.width() == codes_right.width() &&
               codes_left.height() == codes_right.height() &&
               codes_left.stride() == codes_right.stride(),
           InvalidArgument,
           "vk::CensusCost: left codes " << codes_left.width() << "x" << codes_left.height()
                                         << " (stride " << codes_left.stride() << ") and right "
                                         << codes_right.width() << "x" << codes_right.height()
                                         << " (stride " << codes_right.stride() << ") differ");
  const int w = codes_left.width();
  CheckStrip("vk::CensusCost", cost, layout_, w, codes_left.height(), y_begin, rows);
  abi::CostCensusPush push{};
  push.width = static_cast<uint32_t>(w);
  push.rows = static_cast<uint32_t>(rows);
  push.y0 = static_cast<uint32_t>(y_begin);
  push.codes_stride = static_cast<uint32_t>(codes_left.stride());
  push.num_disparities = static_cast<uint32_t>(layout_.num_disparities);
  push.dp = static_cast<uint32_t>(layout_.padded());
  push.min_disparity = min_disparity_;
  push.max_cost = static_cast<uint32_t>(max_cost_);
  uint32_t g[3];
  kernel_->GroupsFor(push.width * (push.dp / 4), push.rows, 1, g);
  rec.Dispatch(*kernel_, {codes_left, codes_right}, {cost}, gpu::Groups{g[0], g[1], 1}, push);
}

NccCost::NccCost(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout,
                 int min_disparity, int window, const VulkanTuning& tuning)
    : layout_(layout), min_disparity_(min_disparity), radius_(window / 2) {
  TN_CHECK(window >= 3 && window <= 11 && window % 2 == 1, InvalidArgument,
           "vk::NccCost: window=" << window << ": must be odd in [3, 11]");
  stats_kernel_ = gpu::Kernel::Get(ctx, "stereo/ncc_stats.comp",
                                   PixelSpec(tuning, 2, sizeof(abi::NccStatsPush)));
  cost_kernel_ =
      gpu::Kernel::Get(ctx, "stereo/cost_ncc.comp", PixelSpec(tuning, 5, sizeof(abi::CostNccPush)));
}

size_t NccCost::StatsBytes(int width, int height) {
  return static_cast<size_t>(width) * height * 2 * sizeof(uint32_t);
}

void NccCost::RecordStats(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& image,
                          const gpu::Buffer& stats) const {
  TN_CHECK(stats.size() >= StatsBytes(image.width(), image.height()), InvalidArgument,
           "vk::NccCost::RecordStats: stats buffer of "
               << stats.size() << " bytes is smaller than "
               << StatsBytes(image.width(), image.height()));
  abi::NccStatsPush push{};
  push.width = static_cast<uint32_t>(image.width());
  push.height = static_cast<uint32_t>(image.height());
  push.stride_bytes = static_cast<uint32_t>(image.stride());
  push.radius = static_cast<uint32_t>(radius_);
  uint32_t g[3];
  stats_kernel_->GroupsFor(push.width, push.height, 1, g);
  rec.Dispatch(*stats_kernel_, {image}, {stats}, gpu::Groups{g[0], g[1], 1}, push);
}

void NccCost::Record(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& left,
                     const gpu::DeviceImage<uint8_t>& right, const gpu::Buffer& stats_left,
                     const gpu::Buffer& stats_right, const gpu::Buffer& cost, int y_begin,
                     int rows) const {
  TN_CHECK(left.width() == right.width() && left.height() == right.height(), InvalidArgument,
           "vk::NccCost: left " << left.width() << "x" << left.height() << " and right "
                                << right.width() << "x" << right.height() << " differ");
  const int w = left.width(), h = left.height();
  CheckStrip("vk::NccCost", cost, layout_, w, h, y_begin, rows);
  TN_CHECK(stats_left.size() >= StatsBytes(w, h) && stats_right.size() >= StatsBytes(w, h),
           InvalidArgument,
           "vk::NccCost: stats buffers smaller than " << StatsBytes(w, h) << " bytes");
  abi::CostNccPush push{};
  push.width = static_cast<uint32_t>(w);
  push.height = static_cast<uint32_t>(h);
  push.rows = static_cast<uint32_t>(rows);
  push.y0 = static_cast<uint32_t>(y_begin);
  push.left_stride_bytes = static_cast<uint32_t>(left.stride());
  push.right_stride_bytes = static_cast<uint32_t>(right.stride());
  push.num_disparities = static_cast<uint32_t>(layout_.num_disparities);
  push.dp = static_cast<uint32_t>(layout_.padded());
  push.min_disparity = min_disparity_;
  push.radius = static_cast<uint32_t>(radius_);
  uint32_t g[3];
  cost_kernel_->GroupsFor(push.width * (push.dp / 4), push.rows, 1, g);
  rec.Dispatch(*cost_kernel_, {left, right, stats_left, stats_right}, {cost},
               gpu::Groups{g[0], g[1], 1}, push);
}

}  // namespace terranav::stereo::vk
