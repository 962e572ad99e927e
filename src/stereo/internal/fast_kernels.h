// The row kernels of the fast CPU stereo path as a table of function pointers, one table per
// instruction set. Each table is compiled in its own source from stereo_fast_kernels.inc:
// fast_kernels_scalar.cc (always built, the baseline instruction set of the target) and, on
// x86-64 only, x86/fast_kernels_avx2.cc and x86/fast_kernels_avx512.cc with their -m flags
// (src/stereo/CMakeLists.txt). This header is included by those sources, so it holds only raw
// types: no inline function of a shared header is ever compiled for a wider instruction set.
#pragma once

#include <cstddef>
#include <cstdint>

namespace terranav::stereo::fast {

// Signatures: stereo_fast_kernels.inc documents each kernel.
struct Kernels {
  void (*census_row)(const uint8_t* top, ptrdiff_t pstride, int w, int ww, int wh, uint64_t* out);
  void (*census_cost_row)(const uint64_t* cl, const uint64_t* cr_rev, int w, int x0, int x1, int nd,
                          int ndp, int min_d, int max_cost, uint8_t* out);
  void (*horizontal_row)(const uint8_t* cost, const uint8_t* grey, int w, int nd, int ndp, int p1,
                         const uint16_t* p2_table, bool both, uint16_t* h, uint16_t* scratch);
  void (*path_row)(const uint16_t* prev_l, const uint16_t* prev_m, int dx, const uint8_t* cost,
                   const uint8_t* grey, const uint8_t* grey_prev, int x0, int x1, int w, int nd,
                   int ndp, int p1, const uint16_t* p2_table, uint16_t* out_l, uint16_t* out_m);
  void (*sum_wta_row)(const uint16_t* const* parts, int num_parts, int w, int nd, int ndp,
                      int min_d, int uniqueness, bool subpixel, uint16_t* s_row, int16_t* out);
  void (*right_row)(const uint16_t* s_row, int w, int nd, int ndp, int min_d, bool subpixel,
                    uint32_t* keys, int16_t* out);
  void (*median_row)(const int16_t* r0, const int16_t* r1, const int16_t* r2, int w, int16_t* out);
  const char* name;  // "scalar", "avx2", "avx512"
};

const Kernels& ScalarKernels();  // fast_kernels_scalar.cc
#if defined(TERRANAV_STEREO_X86_KERNELS)
const Kernels& Avx2Kernels();    // x86/fast_kernels_avx2.cc
const Kernels& Avx512Kernels();  // x86/fast_kernels_avx512.cc
#endif

}  // namespace terranav::stereo::fast

// Defines `const Kernels& <getter>()` returning the table of namespace `ns` (in a kernel source,
// after stereo_fast_kernels.inc).
#define TN_DEFINE_KERNEL_TABLE(ns, getter, label)                         \
  const ::terranav::stereo::fast::Kernels& getter() {                     \
    static const ::terranav::stereo::fast::Kernels k{                     \
        ns::CensusRow, ns::CensusCostRow, ns::HorizontalRow, ns::PathRow, \
        ns::SumWtaRow, ns::RightRow,      ns::MedianRow,     label};      \
    return k;                                                             \
  }
