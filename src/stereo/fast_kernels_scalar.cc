// The scalar kernel table of the fast CPU stereo path: stereo_fast_kernels.inc compiled for the
// baseline instruction set of the target (SSE2 on x86-64, NEON on aarch64), always built.
#include "stereo/internal/fast_kernels.h"

// The kernels use GCC vector types in always-inline helpers only: no vector crosses an ABI
// boundary, so the note about vector arguments is moot.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace terranav::stereo {
#define TN_KERNEL_NS kernels_scalar
#define TN_KERNEL_TARGET
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

namespace fast {
TN_DEFINE_KERNEL_TABLE(kernels_scalar, ScalarKernels, "scalar")
}  // namespace fast
}  // namespace terranav::stereo
