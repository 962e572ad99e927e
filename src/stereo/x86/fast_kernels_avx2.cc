// The AVX2 kernel table of the fast CPU stereo path: stereo_fast_kernels.inc compiled with
// -mavx2 -mpopcnt (this file only; src/stereo/CMakeLists.txt). Called only where the CPU has
// AVX2 and POPCNT (fast::SimdLevelAvailable, stereo_fast_simd.cc).
#include "stereo/internal/fast_kernels.h"

#pragma GCC diagnostic ignored "-Wpsabi"  // vectors stay inside always-inline helpers

#if !defined(__AVX2__) || !defined(__POPCNT__)
#error "x86/fast_kernels_avx2.cc must be compiled with -mavx2 -mpopcnt"
#endif

namespace terranav::stereo {
#define TN_KERNEL_NS kernels_avx2
#define TN_KERNEL_TARGET
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

namespace fast {
TN_DEFINE_KERNEL_TABLE(kernels_avx2, Avx2Kernels, "avx2")
}  // namespace fast
}  // namespace terranav::stereo
