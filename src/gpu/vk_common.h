// Internal to the Vulkan layer and *_vk.cc files: the Vulkan headers, TN_VK_CHECK and the
// Context's state. Every Vulkan call goes through TN_VK_CHECK, which throws VulkanError (or
// DeviceLostError, marking the context lost).
#pragma once

#include <vulkan/vulkan.h>

#include <atomic>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "terranav/core/error.h"
#include "terranav/gpu/context.h"

namespace terranav::gpu {

class Kernel;
class MemoryArena;

const char* VkResultName(VkResult r);
[[noreturn]] void ThrowVkError(VkResult r, const char* expr, const char* file, int line,
                               Context::Impl* ctx);

struct Context::Impl {
  VkInstance instance = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger = VK_NULL_HANDLE;
  VkPhysicalDevice physical = VK_NULL_HANDLE;
  VkDevice device = VK_NULL_HANDLE;
  VkQueue queue = VK_NULL_HANDLE;
  uint32_t queue_family = 0;
  VkPipelineCache pipeline_cache = VK_NULL_HANDLE;
  VkPhysicalDeviceMemoryProperties memory_properties{};
  VkPhysicalDeviceLimits limits{};
  DeviceInfo info;
  bool validation = false;

  std::mutex queue_mutex;  // vkQueueSubmit is externally synchronised
  std::atomic<bool> lost{false};
  std::atomic<uint64_t> validation_errors{0};
  mutable std::mutex messages_mutex;
  std::deque<std::string> messages;

  std::mutex kernel_mutex;
  std::map<std::string, std::weak_ptr<Kernel>> kernels;  // by shader name + spec; weak: no cycle
  std::unique_ptr<MemoryArena> arena;

  void CheckUsable() const;  // throws DeviceLostError after a device loss
  ~Impl();
};

// How the Vulkan layer's classes reach a Context's handles (Context::impl_ is private). Only
// src/gpu/ and the gpu tests use it; the stages of other modules go through Buffer, Kernel and
// Recorder, and read device facts from DeviceInfo.
struct ContextAccess {
  static Context::Impl& Of(Context& ctx) { return *ctx.impl_; }
  static const Context::Impl& Of(const Context& ctx) { return *ctx.impl_; }
};

}  // namespace terranav::gpu

#define TN_VK_CHECK_CTX(ctx, expr)                                                  \
  do {                                                                              \
    const VkResult tn_vk_result_ = (expr);                                          \
    if (tn_vk_result_ != VK_SUCCESS) {                                              \
      ::terranav::gpu::ThrowVkError(tn_vk_result_, #expr, __FILE__, __LINE__, ctx); \
    }                                                                               \
  } while (0)
#define TN_VK_CHECK(expr) TN_VK_CHECK_CTX(nullptr, expr)
