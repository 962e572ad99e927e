// Which implementation runs an algorithm.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace terranav {

// kAuto: Vulkan if a device exists, else the fast CPU path (logged once).
// kCpu: the fast CPU path. kCpuReference: the plain reference loops (the specification).
enum class Backend { kAuto, kCpu, kCpuReference, kVulkan };

std::string_view BackendName(Backend b);
// Parses "auto", "cpu", "cpu-reference", "vulkan"; throws InvalidArgument naming `field`.
Backend ParseBackend(std::string_view text, std::string_view field = "backend");

}  // namespace terranav

namespace terranav {

// HOW a Vulkan kernel runs (workgroup shape); never changes results. Parity tests sweep it.
struct VulkanTuning {
  uint32_t local_x = 16;
  uint32_t local_y = 8;
};

}  // namespace terranav
