// Run-time choice of the SIMD level of the fast CPU stereo path (stages_fast.h): the kernel
// tables built into this library (src/stereo/CMakeLists.txt), what this CPU supports, and
// TERRANAV_SIMD.
#include <cstdlib>
#include <string>

#include "stereo/internal/stages_fast.h"
#include "terranav/core/error.h"

namespace terranav::stereo::fast {

std::string_view SimdLevelName(SimdLevel level) {
  switch (level) {
    case SimdLevel::kScalar:
      return "scalar";
    case SimdLevel::kAvx2:
      return "avx2";
    case SimdLevel::kAvx512:
      return "avx512";
  }
  return "?";
}

SimdLevel ParseSimdLevel(std::string_view text, std::string_view field) {
  for (SimdLevel l : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (text == SimdLevelName(l)) return l;
  }
  TN_THROW(InvalidArgument, field << "=" << text << ": must be scalar, avx2 or avx512");
}

bool SimdLevelAvailable(SimdLevel level) {
  switch (level) {
    case SimdLevel::kScalar:
      return true;
#if defined(TERRANAV_STEREO_X86_KERNELS)
    case SimdLevel::kAvx2:
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt");
    case SimdLevel::kAvx512:
      __builtin_cpu_init();
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
             __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
             __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx2") &&
             __builtin_cpu_supports("popcnt");
#else
    case SimdLevel::kAvx2:
    case SimdLevel::kAvx512:
      return false;  // not built (not x86-64, or TERRANAV_SIMD_SCALAR_ONLY)
#endif
  }
  return false;
}

std::vector<SimdLevel> AvailableSimdLevels() {
  std::vector<SimdLevel> levels;
  for (SimdLevel l : {SimdLevel::kScalar, SimdLevel::kAvx2, SimdLevel::kAvx512}) {
    if (SimdLevelAvailable(l)) levels.push_back(l);
  }
  return levels;
}

namespace {
std::string AvailableList() {
  std::string list;
  for (SimdLevel l : AvailableSimdLevels())
    list += (list.empty() ? "" : ", ") + std::string(SimdLevelName(l));
  return list;
}
}  // namespace

const Kernels& KernelsFor(SimdLevel level) {
  TN_CHECK(SimdLevelAvailable(level), InvalidArgument,
           "SIMD level " << SimdLevelName(level) << ": not available here (built and supported: "
                         << AvailableList() << ")");
  switch (level) {
#if defined(TERRANAV_STEREO_X86_KERNELS)
    case SimdLevel::kAvx2:
      return Avx2Kernels();
    case SimdLevel::kAvx512:
      return Avx512Kernels();
#endif
    default:
      return ScalarKernels();
  }
}

SimdLevel DefaultSimdLevel() {
  if (const char* env = std::getenv("TERRANAV_SIMD"); env != nullptr && *env != '\0') {
    const SimdLevel level = ParseSimdLevel(env, "TERRANAV_SIMD");
    TN_CHECK(SimdLevelAvailable(level), InvalidArgument,
             "TERRANAV_SIMD=" << env << ": not available here (built and supported: "
                              << AvailableList() << ")");
    return level;
  }
  return AvailableSimdLevels().back();
}

}  // namespace terranav::stereo::fast
