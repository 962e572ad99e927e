// QueryTimer: GPU timestamps around recorded work. Scopes are RAII; results mask
// timestampValidBits and scale by timestampPeriod. A device without compute timestamps records
// nothing (timing stays empty).
#pragma once

#include <string>
#include <vector>

#include "gpu/vk_common.h"
#include "terranav/core/timing.h"

namespace terranav::gpu {

class QueryTimer {
 public:
  QueryTimer(Context::Impl& ctx, VkCommandBuffer cmd, uint32_t capacity = 256);
  ~QueryTimer();
  QueryTimer(const QueryTimer&) = delete;
  QueryTimer& operator=(const QueryTimer&) = delete;

  class Scope {
   public:
    Scope(QueryTimer* timer, int index) : timer_(timer), index_(index) {}
    ~Scope();
    Scope(Scope&& o) noexcept : timer_(o.timer_), index_(o.index_) { o.timer_ = nullptr; }
    Scope(const Scope&) = delete;
    Scope& operator=(const Scope&) = delete;
    Scope& operator=(Scope&&) = delete;

   private:
    QueryTimer* timer_;
    int index_;
  };

  void Reset(VkCommandBuffer cmd);  // records the pool reset; call at the start of recording
  Scope Begin(const std::string& stage);
  // After the command buffer completed: adds each scope's time to report.
  void Collect(TimingReport& report);
  bool enabled() const { return pool_ != VK_NULL_HANDLE; }

 private:
  friend class Scope;
  void End(int index);
  Context::Impl& ctx_;
  VkCommandBuffer cmd_;
  VkQueryPool pool_ = VK_NULL_HANDLE;
  uint32_t capacity_;
  std::vector<std::string> stages_;
};

}  // namespace terranav::gpu
