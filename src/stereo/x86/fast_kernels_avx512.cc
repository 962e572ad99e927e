// The AVX-512 kernel table of the fast CPU stereo path: stereo_fast_kernels.inc compiled with
// -mavx512{f,bw,vl,dq,vpopcntdq} -mavx2 -mpopcnt -mprefer-vector-width=512 (this file only;
// src/stereo/CMakeLists.txt). Called only where the CPU has all of them
// (fast::SimdLevelAvailable, stereo_fast_simd.cc).
#include "stereo/internal/fast_kernels.h"

#pragma GCC diagnostic ignored "-Wpsabi"  // vectors stay inside always-inline helpers

#if !defined(__AVX512F__) || !defined(__AVX512BW__) || !defined(__AVX512VL__) || \
    !defined(__AVX512DQ__) || !defined(__AVX512VPOPCNTDQ__)
#error \
    "x86/fast_kernels_avx512.cc must be compiled with the AVX-512 flags of src/stereo/CMakeLists.txt"
#endif

namespace terranav::stereo {
#define TN_KERNEL_NS kernels_avx512
#define TN_KERNEL_TARGET
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

namespace fast {
TN_DEFINE_KERNEL_TABLE(kernels_avx512, Avx512Kernels, "avx512")
}  // namespace fast
}  // namespace terranav::stereo
