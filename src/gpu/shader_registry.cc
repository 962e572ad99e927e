#include "gpu/shader_registry.h"

#include "terranav/core/error.h"

namespace terranav::gpu {

std::span<const uint32_t> FindShader(std::string_view name) {
  for (const ShaderBlob& blob : AllShaders()) {
    if (blob.name == name) return blob.code;
  }
  TN_THROW(InvalidArgument,
           "shader '" << name << "' is not in the registry (listed in shaders/CMakeLists.txt?)");
}

}  // namespace terranav::gpu
