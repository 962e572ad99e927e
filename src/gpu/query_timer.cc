// GPU timestamps around recorded work.
#include "gpu/query_timer.h"

namespace terranav::gpu {

QueryTimer::QueryTimer(Context::Impl& ctx, VkCommandBuffer cmd, uint32_t capacity)
    : ctx_(ctx), cmd_(cmd), capacity_(capacity) {
  if (ctx.info.timestamp_period_ns <= 0) return;  // no compute timestamps on this device
  VkQueryPoolCreateInfo qci{};
  qci.sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO;
  qci.queryType = VK_QUERY_TYPE_TIMESTAMP;
  qci.queryCount = capacity * 2;
  TN_VK_CHECK_CTX(&ctx_, vkCreateQueryPool(ctx_.device, &qci, nullptr, &pool_));
}

QueryTimer::~QueryTimer() {
  if (pool_ != VK_NULL_HANDLE) vkDestroyQueryPool(ctx_.device, pool_, nullptr);
}

void QueryTimer::Reset(VkCommandBuffer cmd) {
  cmd_ = cmd;
  stages_.clear();
  if (pool_ != VK_NULL_HANDLE) vkCmdResetQueryPool(cmd_, pool_, 0, capacity_ * 2);
}

QueryTimer::Scope QueryTimer::Begin(const std::string& stage) {
  if (pool_ == VK_NULL_HANDLE || stages_.size() >= capacity_) return Scope(nullptr, -1);
  const int index = static_cast<int>(stages_.size());
  stages_.push_back(stage);
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, pool_,
                      static_cast<uint32_t>(index) * 2);
  return Scope(this, index);
}

void QueryTimer::End(int index) {
  vkCmdWriteTimestamp(cmd_, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_,
                      static_cast<uint32_t>(index) * 2 + 1);
}

QueryTimer::Scope::~Scope() {
  if (timer_ != nullptr) timer_->End(index_);
}

void QueryTimer::Collect(TimingReport& report) {
  if (pool_ == VK_NULL_HANDLE || stages_.empty()) return;
  const uint32_t n = static_cast<uint32_t>(stages_.size()) * 2;
  std::vector<uint64_t> ticks(n, 0);
  TN_VK_CHECK_CTX(&ctx_, vkGetQueryPoolResults(ctx_.device, pool_, 0, n, n * sizeof(uint64_t),
                                               ticks.data(), sizeof(uint64_t),
                                               VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
  const uint32_t bits = ctx_.info.timestamp_valid_bits;
  const uint64_t mask = bits >= 64 ? ~uint64_t(0) : ((uint64_t(1) << bits) - 1);
  for (size_t i = 0; i < stages_.size(); ++i) {
    const uint64_t begin = ticks[2 * i] & mask, end = ticks[2 * i + 1] & mask;
    const uint64_t delta = (end - begin) & mask;  // wraps correctly within the valid bits
    report.Add(stages_[i], static_cast<double>(delta) * ctx_.info.timestamp_period_ns * 1e-6);
  }
  stages_.clear();
}

}  // namespace terranav::gpu
