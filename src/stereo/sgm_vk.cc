// Vulkan semi-global matching (shaders/stereo/sgm.comp; Hirschmueller 2008), processed in row
// strips with the path state carried across strip boundaries, bit-exact with ref::AggregateSgm
// on the whole image (see stages_vk.h for the order of the two sweeps).
#include <algorithm>

#include "abi.h"
#include "stereo/internal/stages.h"

namespace terranav::stereo::vk {

SgmAggregate::SgmAggregate(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout,
                           const SgmParams& params, int max_cost, const VulkanTuning& tuning,
                           bool subgroup_ops)
    : ctx_(std::move(ctx)), layout_(layout), params_(params) {
  TN_CHECK(ctx_ != nullptr, InvalidArgument, "vk::SgmAggregate: null Vulkan context");
  TN_CHECK(params.paths == 1 || params.paths == 4 || params.paths == 8, InvalidArgument,
           "vk::SgmAggregate: paths=" << params.paths << ": must be 1, 4 or 8");
  TN_CHECK(params.p1 >= 0 && params.p2 >= params.p1, InvalidArgument,
           "vk::SgmAggregate: p1=" << params.p1 << ", p2=" << params.p2 << ": need 0 <= p1 <= p2");
  TN_CHECK(layout.num_disparities >= 1 && layout.per_thread % 4 == 0 && layout.threads >= 1,
           InvalidArgument,
           "vk::SgmAggregate: bad disparity layout (D="
               << layout.num_disparities << ", threads=" << layout.threads
               << ", per_thread=" << layout.per_thread << ")");
  // L_r <= max_cost + P2, and S sums `paths` of them in uint16.
  const long long s_max = static_cast<long long>(params.paths) * (max_cost + params.p2);
  TN_CHECK(s_max <= 65535, InvalidArgument,
           "vk::SgmAggregate: paths * (max_cost + p2) = " << params.paths << " * (" << max_cost
                                                          << " + " << params.p2 << ") = " << s_max
                                                          << " overflows the uint16 sum (65535)");
  const gpu::DeviceInfo& info = ctx_->info();
  const uint32_t t = static_cast<uint32_t>(layout.threads);
  // Lines per workgroup: one for the default shapes (a workgroup of one subgroup needs only a
  // subgroup barrier per step); bigger tunings (local_x * local_y > 16 * threads) put several
  // lines in a group, synchronised by full barriers. Never changes the result.
  const uint32_t want = std::max<uint32_t>(1, tuning.local_x * tuning.local_y / (16 * t));
  lines_per_group_ =
      std::min({want, info.max_workgroup_invocations / t, info.max_workgroup_size[1], 64u});
  lines_per_group_ = std::max<uint32_t>(lines_per_group_, 1);
  gpu::KernelSpec spec;
  spec.local_x = t;
  spec.local_y = lines_per_group_;
  spec.constants = {static_cast<uint32_t>(layout.per_thread)};
  spec.num_bindings = 5;
  spec.push_bytes = sizeof(abi::SgmPush);
  spec.shared_bytes = 3 * 2 * t * lines_per_group_ * sizeof(uint32_t);
  subgroup_ops_ = subgroup_ops && info.subgroup_arithmetic &&
                  info.subgroup_shuffle;  // sgm_subgroup.comp uses both
  kernel_ =
      gpu::Kernel::Get(ctx_, subgroup_ops_ ? "stereo/sgm_subgroup.comp" : "stereo/sgm.comp", spec);
  for (int i = 0; i < params.paths; ++i) {
    const PathDirection dir = kPathDirections[i];
    (dir.dy == 0 ? flat_paths_ : dir.dy > 0 ? down_paths_ : up_paths_).push_back(dir);
  }
  dummy_in_ = gpu::Buffer(ctx_, 16);
  dummy_out_ = gpu::Buffer(ctx_, 16);
  dummy_sum_ = gpu::Buffer(ctx_, 16);
}

int SgmAggregate::MaxStripRows(int width, size_t budget_bytes) const {
  const size_t limit = std::min<size_t>(budget_bytes, ctx_->info().max_storage_buffer_range);
  const size_t row = SumStripBytes(layout_, width, 1);
  TN_CHECK(row <= limit, InvalidArgument,
           "vk::SgmAggregate: one row of " << width << "x" << layout_.padded() << " uint16 sums is "
                                           << row << " bytes, above the " << limit
                                           << " bytes a strip may use");
  return static_cast<int>(std::min<size_t>(limit / row, 1u << 20));
}

void SgmAggregate::Prepare(int width, int height, int strip_rows) {
  TN_CHECK(width >= 1 && height >= 1, InvalidArgument,
           "vk::SgmAggregate: image " << width << "x" << height << " must be non-empty");
  const int rows = std::clamp(strip_rows, 1, height);
  const size_t sum_bytes = SumStripBytes(layout_, width, rows);
  const gpu::DeviceInfo& info = ctx_->info();
  TN_CHECK(sum_bytes <= info.max_storage_buffer_range, InvalidArgument,
           "vk::SgmAggregate: a strip of "
               << rows << " rows of " << width << "x" << layout_.padded() << " uint16 sums is "
               << sum_bytes << " bytes, above maxStorageBufferRange="
               << info.max_storage_buffer_range << "; use fewer rows per strip");
  if (width == width_ && height == height_ && rows == strip_rows_) return;
  width_ = width;
  height_ = height;
  strip_rows_ = rows;
  num_strips_ = (height + rows - 1) / rows;
  for (auto& ping : down_carry_) ping.clear();
  up_state_.clear();
  state_bytes_ = 0;
  const size_t row_state = static_cast<size_t>(width) * layout_.padded() * sizeof(uint16_t);
  if (num_strips_ > 1) {
    for (auto& ping : down_carry_) {
      for (size_t i = 0; i < down_paths_.size(); ++i) ping.emplace_back(ctx_, row_state);
    }
    up_state_.resize(num_strips_ - 1);
    for (auto& strip : up_state_) {
      for (size_t i = 0; i < up_paths_.size(); ++i) strip.emplace_back(ctx_, row_state);
    }
    state_bytes_ = row_state * (2 * down_paths_.size() + (num_strips_ - 1) * up_paths_.size());
  }
}

int SgmAggregate::StripRows(int strip) const {
  TN_CHECK(strip >= 0 && strip < num_strips_, InvalidArgument,
           "vk::SgmAggregate: strip=" << strip << ": outside [0, " << num_strips_ << ")");
  return std::min(strip_rows_, height_ - strip * strip_rows_);
}

void SgmAggregate::RecordPath(gpu::Recorder& rec, PathDirection dir, int strip,
                              const gpu::Buffer& cost, const gpu::DeviceImage<uint8_t>& grey,
                              const gpu::Buffer* carry_in, const gpu::Buffer* carry_out,
                              const gpu::Buffer& sum, uint32_t sum_mode) const {
  const int rows = StripRows(strip);
  abi::SgmPush push{};
  push.width = static_cast<uint32_t>(width_);
  push.height = static_cast<uint32_t>(height_);
  push.y0 = static_cast<uint32_t>(StripBegin(strip));
  push.rows = static_cast<uint32_t>(rows);
  push.num_disparities = static_cast<uint32_t>(layout_.num_disparities);
  push.dp = static_cast<uint32_t>(layout_.padded());
  push.dx = dir.dx;
  push.dy = dir.dy;
  push.p1 = static_cast<uint32_t>(params_.p1);
  push.p2 = static_cast<uint32_t>(params_.p2);
  push.edge_adaptive = params_.p2_edge_adaptive ? 1u : 0u;
  push.image_stride_bytes = static_cast<uint32_t>(grey.stride());
  push.has_carry_in = carry_in != nullptr ? 1u : 0u;
  push.write_carry_out = carry_out != nullptr ? 1u : 0u;
  push.sum_mode = sum_mode;
  const int lines = dir.dy == 0 ? rows : (dir.dx == 0 ? width_ : width_ + rows - 1);
  uint32_t g[3];
  kernel_->GroupsFor(static_cast<uint32_t>(layout_.threads), static_cast<uint32_t>(lines), 1, g);
  // GroupsFor covers (threads, lines) with (threads, lines_per_group): one group column.
  rec.Dispatch(*kernel_, {cost, grey, carry_in != nullptr ? *carry_in : dummy_in_},
               {sum_mode != 0 ? sum : dummy_sum_, carry_out != nullptr ? *carry_out : dummy_out_},
               gpu::Groups{g[1], 1, 1}, push);
}

void SgmAggregate::RecordUpward(gpu::Recorder& rec, int strip, const gpu::Buffer& cost,
                                const gpu::DeviceImage<uint8_t>& grey) const {
  TN_CHECK(has_upward_sweep() && strip >= 1 && strip < num_strips_, InvalidArgument,
           "vk::SgmAggregate::RecordUpward: strip=" << strip << " (of " << num_strips_
                                                    << "): only strips 1.. of a multi-strip "
                                                       "image with upward paths");
  for (size_t i = 0; i < up_paths_.size(); ++i) {
    const gpu::Buffer* in = strip + 1 < num_strips_ ? &up_state_[strip][i] : nullptr;
    RecordPath(rec, up_paths_[i], strip, cost, grey, in, &up_state_[strip - 1][i], dummy_sum_, 0);
  }
}

void SgmAggregate::RecordStrip(gpu::Recorder& rec, int strip, const gpu::Buffer& cost,
                               const gpu::DeviceImage<uint8_t>& grey,
                               const gpu::Buffer& sum) const {
  TN_CHECK(num_strips_ > 0, InvalidArgument, "vk::SgmAggregate: Prepare() was not called");
  TN_CHECK(grey.width() == width_ && grey.height() == height_, InvalidArgument,
           "vk::SgmAggregate: grey " << grey.width() << "x" << grey.height() << " differs from "
                                     << width_ << "x" << height_);
  const int rows = StripRows(strip);
  TN_CHECK(cost.size() >= CostStripBytes(layout_, width_, rows) &&
               sum.size() >= SumStripBytes(layout_, width_, rows),
           InvalidArgument,
           "vk::SgmAggregate: cost (" << cost.size() << " bytes) or sum (" << sum.size()
                                      << " bytes) buffer smaller than strip " << strip << " needs");
  uint32_t mode = 1;  // the first path writes S, the others add to it
  for (const PathDirection& dir : flat_paths_) {
    RecordPath(rec, dir, strip, cost, grey, nullptr, nullptr, sum, mode);
    mode = 2;
  }
  const int ping = strip % 2;
  for (size_t i = 0; i < down_paths_.size(); ++i) {
    const gpu::Buffer* in = strip > 0 ? &down_carry_[1 - ping][i] : nullptr;
    const gpu::Buffer* out = strip + 1 < num_strips_ ? &down_carry_[ping][i] : nullptr;
    RecordPath(rec, down_paths_[i], strip, cost, grey, in, out, sum, mode);
  }
  for (size_t i = 0; i < up_paths_.size(); ++i) {
    const gpu::Buffer* in = strip + 1 < num_strips_ ? &up_state_[strip][i] : nullptr;
    RecordPath(rec, up_paths_[i], strip, cost, grey, in, nullptr, sum, mode);
  }
}

}  // namespace terranav::stereo::vk
