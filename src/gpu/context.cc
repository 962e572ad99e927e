// Vulkan instance, device selection, validation-error counting, and the Context's lifetime.
#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include "gpu/buffer.h"
#include "gpu/kernel.h"
#include "gpu/vk_common.h"
#include "terranav/core/log.h"

namespace terranav::gpu {

const char* VkResultName(VkResult r) {
  switch (r) {
#define TN_CASE(x) \
  case x:          \
    return #x;
    TN_CASE(VK_SUCCESS)
    TN_CASE(VK_NOT_READY)
    TN_CASE(VK_TIMEOUT)
    TN_CASE(VK_INCOMPLETE)
    TN_CASE(VK_ERROR_OUT_OF_HOST_MEMORY)
    TN_CASE(VK_ERROR_OUT_OF_DEVICE_MEMORY)
    TN_CASE(VK_ERROR_INITIALIZATION_FAILED)
    TN_CASE(VK_ERROR_DEVICE_LOST)
    TN_CASE(VK_ERROR_MEMORY_MAP_FAILED)
    TN_CASE(VK_ERROR_LAYER_NOT_PRESENT)
    TN_CASE(VK_ERROR_EXTENSION_NOT_PRESENT)
    TN_CASE(VK_ERROR_FEATURE_NOT_PRESENT)
    TN_CASE(VK_ERROR_INCOMPATIBLE_DRIVER)
    TN_CASE(VK_ERROR_TOO_MANY_OBJECTS)
    TN_CASE(VK_ERROR_FORMAT_NOT_SUPPORTED)
    TN_CASE(VK_ERROR_FRAGMENTED_POOL)
    TN_CASE(VK_ERROR_OUT_OF_POOL_MEMORY)
#undef TN_CASE
    default:
      return "VK_ERROR_(unknown)";
  }
}

void ThrowVkError(VkResult r, const char* expr, const char* file, int line, Context::Impl* ctx) {
  std::ostringstream msg;
  msg << expr << " failed with " << VkResultName(r) << " (" << static_cast<int>(r) << ") at "
      << file << ":" << line;
  if (r == VK_ERROR_DEVICE_LOST) {
    if (ctx != nullptr) ctx->lost = true;
    throw DeviceLostError(msg.str() + "; the Vulkan context refuses further work",
                          static_cast<int>(r));
  }
  throw VulkanError(msg.str(), static_cast<int>(r));
}

void Context::Impl::CheckUsable() const {
  if (lost)
    throw DeviceLostError("Vulkan device was lost earlier; the context refuses further work",
                          static_cast<int>(VK_ERROR_DEVICE_LOST));
}

Context::Impl::~Impl() {
  if (device != VK_NULL_HANDLE) vkDeviceWaitIdle(device);
  {
    std::lock_guard<std::mutex> lock(kernel_mutex);
    kernels.clear();
  }
  arena.reset();
  if (pipeline_cache != VK_NULL_HANDLE) vkDestroyPipelineCache(device, pipeline_cache, nullptr);
  if (device != VK_NULL_HANDLE) vkDestroyDevice(device, nullptr);
  if (messenger != VK_NULL_HANDLE) {
    auto destroy = reinterpret_cast<PFN_vkDestroyDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(instance, "vkDestroyDebugUtilsMessengerEXT"));
    if (destroy != nullptr) destroy(instance, messenger, nullptr);
  }
  if (instance != VK_NULL_HANDLE) vkDestroyInstance(instance, nullptr);
}

namespace {

constexpr const char* kValidationLayer = "VK_LAYER_KHRONOS_validation";

bool EnvFlag(const char* name) {
  const char* v = std::getenv(name);
  return v != nullptr && std::strcmp(v, "1") == 0;
}

bool HasLayer(const char* name) {
  uint32_t n = 0;
  if (vkEnumerateInstanceLayerProperties(&n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  return std::any_of(layers.begin(), layers.end(), [&](const VkLayerProperties& l) {
    return std::strcmp(l.layerName, name) == 0;
  });
}

bool HasInstanceExtension(const char* name) {
  uint32_t n = 0;
  if (vkEnumerateInstanceExtensionProperties(nullptr, &n, nullptr) != VK_SUCCESS) return false;
  std::vector<VkExtensionProperties> ext(n);
  vkEnumerateInstanceExtensionProperties(nullptr, &n, ext.data());
  return std::any_of(ext.begin(), ext.end(), [&](const VkExtensionProperties& e) {
    return std::strcmp(e.extensionName, name) == 0;
  });
}

VKAPI_ATTR VkBool32 VKAPI_CALL OnValidationMessage(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT /*types*/,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user) {
  auto* impl = static_cast<Context::Impl*>(user);
  const std::string text =
      data != nullptr && data->pMessage != nullptr ? data->pMessage : "(no message)";
  if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT) {
    impl->validation_errors++;
    {
      std::lock_guard<std::mutex> lock(impl->messages_mutex);
      impl->messages.push_back(text);
      while (impl->messages.size() > 32) impl->messages.pop_front();
    }
    TN_LOG(kError, "Vulkan validation: " << text);
  } else if (severity & VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    TN_LOG(kWarning, "Vulkan validation: " << text);
  }
  return VK_FALSE;
}

std::string TypeName(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return "discrete-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return "integrated-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return "virtual-gpu";
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return "cpu";
    default:
      return "other";
  }
}

int TypeRank(VkPhysicalDeviceType t) {
  switch (t) {
    case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU:
      return 0;
    case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU:
      return 1;
    case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU:
      return 2;
    case VK_PHYSICAL_DEVICE_TYPE_CPU:
      return 3;
    default:
      return 4;
  }
}

int ComputeQueueFamily(VkPhysicalDevice pd) {
  uint32_t n = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
  std::vector<VkQueueFamilyProperties> families(n);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, families.data());
  int best = -1;
  for (uint32_t i = 0; i < n; ++i) {
    if (!(families[i].queueFlags & VK_QUEUE_COMPUTE_BIT)) continue;
    // Prefer a compute queue with timestamps; a dedicated compute family next.
    if (best < 0 ||
        (families[i].timestampValidBits > 0 && families[best].timestampValidBits == 0)) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

DeviceInfo Describe(VkPhysicalDevice pd) {
  VkPhysicalDeviceDriverProperties driver{};
  driver.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES;
  VkPhysicalDeviceSubgroupProperties subgroup{};
  subgroup.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_SUBGROUP_PROPERTIES;
  subgroup.pNext = &driver;
  VkPhysicalDeviceProperties2 props{};
  props.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2;
  props.pNext = &subgroup;
  vkGetPhysicalDeviceProperties2(pd, &props);
  const VkPhysicalDeviceProperties& p = props.properties;
  DeviceInfo info;
  info.name = p.deviceName;
  info.type = TypeName(p.deviceType);
  info.driver_name = driver.driverName;
  info.driver_info = driver.driverInfo;
  info.api_version = std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." +
                     std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + "." +
                     std::to_string(VK_API_VERSION_PATCH(p.apiVersion));
  info.vendor_id = p.vendorID;
  info.device_id = p.deviceID;
  for (int i = 0; i < 3; ++i) {
    info.max_workgroup_size[i] = p.limits.maxComputeWorkGroupSize[i];
    info.max_workgroup_count[i] = p.limits.maxComputeWorkGroupCount[i];
  }
  info.max_workgroup_invocations = p.limits.maxComputeWorkGroupInvocations;
  info.max_storage_buffer_range = p.limits.maxStorageBufferRange;
  info.max_shared_memory_bytes = p.limits.maxComputeSharedMemorySize;
  info.max_push_constants_bytes = p.limits.maxPushConstantsSize;
  info.subgroup_size = subgroup.subgroupSize;
  const bool compute_subgroups = (subgroup.supportedStages & VK_SHADER_STAGE_COMPUTE_BIT) != 0;
  const VkSubgroupFeatureFlags ops = compute_subgroups ? subgroup.supportedOperations : 0;
  info.subgroup_arithmetic =
      (ops & VK_SUBGROUP_FEATURE_BASIC_BIT) && (ops & VK_SUBGROUP_FEATURE_ARITHMETIC_BIT);
  info.subgroup_shuffle =
      (ops & VK_SUBGROUP_FEATURE_BASIC_BIT) && (ops & VK_SUBGROUP_FEATURE_SHUFFLE_BIT);
  const int family = ComputeQueueFamily(pd);
  if (family >= 0) {
    uint32_t n = 0;
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, nullptr);
    std::vector<VkQueueFamilyProperties> families(n);
    vkGetPhysicalDeviceQueueFamilyProperties(pd, &n, families.data());
    info.timestamp_valid_bits = families[family].timestampValidBits;
  }
  info.timestamp_period_ns = (info.timestamp_valid_bits > 0 && p.limits.timestampComputeAndGraphics)
                                 ? p.limits.timestampPeriod
                                 : 0.0;
  VkPhysicalDeviceMemoryProperties mem;
  vkGetPhysicalDeviceMemoryProperties(pd, &mem);
  for (uint32_t h = 0; h < mem.memoryHeapCount; ++h) {
    if (mem.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
      info.device_local_bytes += mem.memoryHeaps[h].size;
  }
  for (uint32_t t = 0; t < mem.memoryTypeCount; ++t) {
    const VkMemoryPropertyFlags f = mem.memoryTypes[t].propertyFlags;
    if ((f & VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT) && (f & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) &&
        (f & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)) {
      info.unified_memory = true;
    }
  }
  return info;
}

VkInstance CreateInstance(bool validation, bool* debug_utils) {
  VkApplicationInfo app{};
  app.sType = VK_STRUCTURE_TYPE_APPLICATION_INFO;
  app.pApplicationName = "terranav";
  app.pEngineName = "terranav";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, extensions;
  *debug_utils = false;
  if (validation) {
    layers.push_back(kValidationLayer);
    if (HasInstanceExtension(VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) {
      extensions.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
      *debug_utils = true;
    }
  }
  VkInstanceCreateInfo ci{};
  ci.sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO;
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = static_cast<uint32_t>(layers.size());
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = static_cast<uint32_t>(extensions.size());
  ci.ppEnabledExtensionNames = extensions.data();
  VkInstance instance = VK_NULL_HANDLE;
  const VkResult r = vkCreateInstance(&ci, nullptr, &instance);
  if (r != VK_SUCCESS) {
    throw DeviceUnavailableError(std::string("no Vulkan driver: vkCreateInstance failed with ") +
                                 VkResultName(r) + " (install mesa-vulkan-drivers for lavapipe)");
  }
  return instance;
}

std::vector<VkPhysicalDevice> PhysicalDevices(VkInstance instance) {
  uint32_t n = 0;
  TN_VK_CHECK(vkEnumeratePhysicalDevices(instance, &n, nullptr));
  std::vector<VkPhysicalDevice> devices(n);
  if (n > 0) TN_VK_CHECK(vkEnumeratePhysicalDevices(instance, &n, devices.data()));
  return devices;
}

}  // namespace

std::vector<DeviceInfo> ListDevices() {
  bool debug_utils = false;
  VkInstance instance = CreateInstance(false, &debug_utils);
  std::vector<DeviceInfo> out;
  try {
    for (VkPhysicalDevice pd : PhysicalDevices(instance)) out.push_back(Describe(pd));
  } catch (...) {
    vkDestroyInstance(instance, nullptr);
    throw;
  }
  vkDestroyInstance(instance, nullptr);
  return out;
}

Context::Context(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Context::~Context() = default;

std::shared_ptr<Context> Context::Create(const ContextOptions& options) {
  auto impl = std::make_unique<Impl>();
  bool validation =
      options.validation < 0 ? EnvFlag("TERRANAV_VK_VALIDATION") : options.validation == 1;
  if (validation && !HasLayer(kValidationLayer)) {
    TN_LOG(kWarning, "validation requested but "
                         << kValidationLayer
                         << " is not installed (Debian: vulkan-validationlayers); running without");
    validation = false;
  }
  bool debug_utils = false;
  impl->instance = CreateInstance(validation, &debug_utils);
  impl->validation = validation;
  if (debug_utils) {
    VkDebugUtilsMessengerCreateInfoEXT mci{};
    mci.sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT;
    mci.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT |
                          VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT;
    mci.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                      VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
    mci.pfnUserCallback = &OnValidationMessage;
    mci.pUserData = impl.get();
    auto create = reinterpret_cast<PFN_vkCreateDebugUtilsMessengerEXT>(
        vkGetInstanceProcAddr(impl->instance, "vkCreateDebugUtilsMessengerEXT"));
    if (create != nullptr) TN_VK_CHECK(create(impl->instance, &mci, nullptr, &impl->messenger));
  }

  std::string filter = options.device_filter;
  if (filter.empty()) {
    if (const char* env = std::getenv("TERRANAV_VK_DEVICE")) filter = env;
  }
  std::vector<VkPhysicalDevice> devices = PhysicalDevices(impl->instance);
  VkPhysicalDevice chosen = VK_NULL_HANDLE;
  int chosen_rank = 1 << 30;
  std::string names;
  for (VkPhysicalDevice pd : devices) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pd, &p);
    names += std::string(names.empty() ? "" : ", ") + p.deviceName;
    if (ComputeQueueFamily(pd) < 0) continue;
    if (VK_API_VERSION_MINOR(p.apiVersion) < 2 && VK_API_VERSION_MAJOR(p.apiVersion) == 1) continue;
    if (!filter.empty() && std::string(p.deviceName).find(filter) == std::string::npos) continue;
    const int rank = TypeRank(p.deviceType);
    if (rank < chosen_rank) {
      chosen = pd;
      chosen_rank = rank;
    }
  }
  if (chosen == VK_NULL_HANDLE) {
    if (devices.empty()) {
      throw DeviceUnavailableError("no Vulkan device (install mesa-vulkan-drivers for lavapipe)");
    }
    throw DeviceUnavailableError("no Vulkan 1.2 compute device matches TERRANAV_VK_DEVICE='" +
                                 filter + "' (devices: " + names + ")");
  }
  impl->physical = chosen;
  impl->info = Describe(chosen);
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(chosen, &props);
  impl->limits = props.limits;
  vkGetPhysicalDeviceMemoryProperties(chosen, &impl->memory_properties);
  impl->queue_family = static_cast<uint32_t>(ComputeQueueFamily(chosen));

  const float priority = 1.0f;
  VkDeviceQueueCreateInfo qci{};
  qci.sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO;
  qci.queueFamilyIndex = impl->queue_family;
  qci.queueCount = 1;
  qci.pQueuePriorities = &priority;
  VkDeviceCreateInfo dci{};
  dci.sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO;
  dci.queueCreateInfoCount = 1;
  dci.pQueueCreateInfos = &qci;
  TN_VK_CHECK(vkCreateDevice(chosen, &dci, nullptr, &impl->device));
  vkGetDeviceQueue(impl->device, impl->queue_family, 0, &impl->queue);
  VkPipelineCacheCreateInfo pci{};
  pci.sType = VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO;
  TN_VK_CHECK(vkCreatePipelineCache(impl->device, &pci, nullptr, &impl->pipeline_cache));
  impl->arena = std::make_unique<MemoryArena>(*impl);
  TN_LOG(kDebug, "Vulkan device: " << impl->info.name << " (" << impl->info.type << ", "
                                   << impl->info.driver_name << ")"
                                   << (validation ? ", validation on" : ""));
  return std::shared_ptr<Context>(new Context(std::move(impl)));
}

std::shared_ptr<Context> Context::TryCreate(const ContextOptions& options) noexcept {
  try {
    return Create(options);
  } catch (const std::exception& e) {
    TN_LOG(kInfo, "no Vulkan context: " << e.what());
    return nullptr;
  }
}

std::shared_ptr<Context> Context::Default() noexcept {
  static std::once_flag once;
  static std::shared_ptr<Context> ctx;
  std::call_once(once, [] { ctx = TryCreate(); });
  return ctx;
}

const DeviceInfo& Context::info() const { return impl_->info; }
bool Context::validation_enabled() const { return impl_->validation; }
uint64_t Context::validation_error_count() const { return impl_->validation_errors; }
std::vector<std::string> Context::validation_messages() const {
  std::lock_guard<std::mutex> lock(impl_->messages_mutex);
  return {impl_->messages.begin(), impl_->messages.end()};
}
void Context::ResetValidationErrors() {
  impl_->validation_errors = 0;
  std::lock_guard<std::mutex> lock(impl_->messages_mutex);
  impl_->messages.clear();
}
bool Context::lost() const { return impl_->lost; }

Backend ResolveBackend(Backend requested, std::shared_ptr<Context>* context) {
  if (requested == Backend::kCpu || requested == Backend::kCpuReference) return requested;
  if (context != nullptr && *context) return Backend::kVulkan;
  std::shared_ptr<Context> ctx = Context::Default();
  if (!ctx) {
    if (requested == Backend::kVulkan) {
      throw DeviceUnavailableError("backend vulkan requested but no Vulkan device is available");
    }
    static std::once_flag logged;
    std::call_once(logged, [] { TN_LOG(kInfo, "no Vulkan device: using the CPU backend"); });
    return Backend::kCpu;
  }
  // Departure from the usual rule ("kAuto: Vulkan if a device exists"): a CPU-type device
  // (lavapipe) runs the same kernels several times slower than the fast CPU path on the same cores,
  // so kAuto takes the CPU path there. Backend::kVulkan still runs on it (parity tests,
  // validation).
  if (requested == Backend::kAuto && ctx->info().type == "cpu") {
    static std::once_flag logged_cpu;
    std::call_once(logged_cpu, [&] {
      TN_LOG(kInfo,
             "only a CPU Vulkan device (" << ctx->info().name << "): using the faster CPU backend");
    });
    return Backend::kCpu;
  }
  if (context != nullptr) *context = ctx;
  return Backend::kVulkan;
}

}  // namespace terranav::gpu
