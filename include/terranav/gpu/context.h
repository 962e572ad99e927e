// The Vulkan compute context: instance, one device and its compute queue, limits, validation
// counter and pipeline cache. Opaque here (no <vulkan/vulkan.h> in public headers); the other
// classes of the Vulkan layer are internal, in src/gpu/ (Buffer, DeviceImage, Kernel, Recorder,
// QueryTimer). Device selection: TERRANAV_VK_DEVICE (substring of the device name), else the
// first discrete GPU, else integrated, else any (lavapipe). Validation layers:
// TERRANAV_VK_VALIDATION=1.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "terranav/core/backend.h"

namespace terranav::gpu {

struct DeviceInfo {
  std::string name;
  std::string type;  // "discrete-gpu", "integrated-gpu", "virtual-gpu", "cpu", "other"
  std::string driver_name;
  std::string driver_info;
  std::string api_version;  // "1.3.230"
  uint32_t vendor_id = 0;
  uint32_t device_id = 0;
  uint32_t max_workgroup_size[3] = {0, 0, 0};
  uint32_t max_workgroup_invocations = 0;
  uint32_t max_workgroup_count[3] = {0, 0, 0};
  uint64_t max_storage_buffer_range = 0;  // [bytes]
  uint32_t max_shared_memory_bytes = 0;
  uint32_t max_push_constants_bytes = 0;
  uint32_t subgroup_size = 0;
  bool subgroup_arithmetic = false;  // basic + arithmetic subgroup operations in compute shaders
  bool subgroup_shuffle = false;     // basic + shuffle subgroup operations in compute shaders
  double timestamp_period_ns = 0;    // 0: no compute timestamps
  uint32_t timestamp_valid_bits = 0;
  uint64_t device_local_bytes = 0;
  bool unified_memory = false;  // a device-local memory type is host-visible: no staging copies
};

struct ContextOptions {
  std::string device_filter;  // substring of the device name; empty: TERRANAV_VK_DEVICE, if set
  int validation = -1;        // 1 on, 0 off, -1: TERRANAV_VK_VALIDATION=1 turns it on
};

// All physical devices; throws DeviceUnavailableError when there is no Vulkan loader or driver.
std::vector<DeviceInfo> ListDevices();

class Context {
 public:
  struct Impl;

  // Throws DeviceUnavailableError (no device, or the filter matched none) or VulkanError.
  static std::shared_ptr<Context> Create(const ContextOptions& options = {});
  // Null instead of throwing; the reason is logged at info level.
  static std::shared_ptr<Context> TryCreate(const ContextOptions& options = {}) noexcept;
  // One process-wide context created on first use with default options; null when there is no
  // device (the reason logged once). Backend::kAuto uses it.
  static std::shared_ptr<Context> Default() noexcept;

  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  const DeviceInfo& info() const;
  bool validation_enabled() const;
  // Validation-layer messages of severity error since creation (or the last reset).
  uint64_t validation_error_count() const;
  std::vector<std::string> validation_messages() const;  // the last 32
  void ResetValidationErrors();
  // After VK_ERROR_DEVICE_LOST every further use throws DeviceLostError.
  bool lost() const;

 private:
  // The Vulkan layer's own classes (src/gpu/) reach the handles through ContextAccess
  // (vk_common.h); nothing outside the layer can.
  friend struct ContextAccess;
  explicit Context(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Resolves Backend::kAuto: kVulkan when a non-null *context is given, or when Context::Default()
// is a GPU (returned in *context); otherwise kCpu with one log line (no device, or only a CPU
// device such as lavapipe, where the fast CPU path is faster). kCpu and kCpuReference pass
// through; kVulkan uses *context or Context::Default(), and throws DeviceUnavailableError
// without a device.
Backend ResolveBackend(Backend requested, std::shared_ptr<Context>* context);

}  // namespace terranav::gpu
