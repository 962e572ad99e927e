// The SPIR-V of every compute shader, embedded at build time (cmake/Shaders.cmake). Names are the
// paths under shaders/, e.g. "stereo/census.comp".
#pragma once

#include <cstdint>
#include <span>
#include <string_view>

namespace terranav::gpu {

struct ShaderBlob {
  std::string_view name;
  std::span<const uint32_t> code;
};

std::span<const ShaderBlob> AllShaders();
// Throws InvalidArgument naming the shader when it is not in the registry.
std::span<const uint32_t> FindShader(std::string_view name);

}  // namespace terranav::gpu
