// The ABI shared by C++ and GLSL: push-constant structs made of 4-byte scalars with explicit
// padding, so that std430/push-constant layout and the C++ layout agree. Included by the
// shaders (#include "abi.h") and by the *_vk.cc files. One file per module keeps edits apart.
#ifndef TERRANAV_ABI_H_
#define TERRANAV_ABI_H_

#ifdef __cplusplus
#include <cstdint>
#define TN_ABI_BEGIN        \
  namespace terranav::abi { \
  using uint = std::uint32_t;
#define TN_ABI_END }
#define TN_ABI_SIZE(T, n) static_assert(sizeof(T) == (n), #T ": C++ and GLSL layouts must match");
#else
#define TN_ABI_BEGIN
#define TN_ABI_END
#define TN_ABI_SIZE(T, n)
#endif

#include "gpu_abi.h"
#include "horizon_abi.h"
#include "site_abi.h"
#include "stereo_abi.h"
#include "terrain_abi.h"

#endif  // TERRANAV_ABI_H_
