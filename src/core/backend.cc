#include "terranav/core/backend.h"

#include "terranav/core/error.h"

namespace terranav {

std::string_view BackendName(Backend b) {
  switch (b) {
    case Backend::kAuto:
      return "auto";
    case Backend::kCpu:
      return "cpu";
    case Backend::kCpuReference:
      return "cpu-reference";
    case Backend::kVulkan:
      return "vulkan";
  }
  return "?";
}

Backend ParseBackend(std::string_view text, std::string_view field) {
  if (text == "auto") return Backend::kAuto;
  if (text == "cpu") return Backend::kCpu;
  if (text == "cpu-reference") return Backend::kCpuReference;
  if (text == "vulkan") return Backend::kVulkan;
  TN_THROW(InvalidArgument,
           field << "='" << text << "': must be one of auto, cpu, cpu-reference, vulkan");
}

}  // namespace terranav
