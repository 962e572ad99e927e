// fast:: stages of the stereo pipeline: the fast CPU path (Backend::kCpu). Its row kernels
// (fast_kernels.h) exist at several SIMD levels, chosen at run time: TERRANAV_SIMD=scalar|avx2|
// avx512 in the environment, else the widest level built and supported by this CPU. Every level
// is bit-exact with the ref:: stages (tests/stereo/stereo_fast_parity_test.cc runs each one).
#pragma once

#include <string_view>
#include <vector>

#include "stereo/internal/fast_kernels.h"
#include "terranav/core/image.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo::fast {

enum class SimdLevel { kScalar, kAvx2, kAvx512 };

std::string_view SimdLevelName(SimdLevel level);  // "scalar", "avx2", "avx512"
// Parses a SimdLevelName; throws InvalidArgument naming `field`.
SimdLevel ParseSimdLevel(std::string_view text, std::string_view field = "TERRANAV_SIMD");
// Built into this library (x86-64 without TERRANAV_SIMD_SCALAR_ONLY for avx2 and avx512) and
// supported by this CPU. kScalar always is.
bool SimdLevelAvailable(SimdLevel level);
std::vector<SimdLevel> AvailableSimdLevels();  // narrowest first
// TERRANAV_SIMD when set (InvalidArgument when unknown or not available here), else the widest
// available level.
SimdLevel DefaultSimdLevel();
// The kernel table of a level; throws InvalidArgument when it is not available.
const Kernels& KernelsFor(SimdLevel level);

// Census transform with the census_row kernel of a level, the one the fast matcher calls:
// PadForCensus replicates the edges of image into padded ((W + 2 rw) x (H + 2 rh) for a window
// of half sizes rw x rh), then CensusRows writes the code rows [y0, y1).
void PadForCensus(ImageView<const uint8_t> image, CensusWindow window, Image<uint8_t>& padded);
void CensusRows(const Kernels& kernels, ImageView<const uint8_t> padded, CensusWindow window,
                ImageView<uint64_t> codes, int y0, int y1);
// Both on num_threads threads (<= 0: hardware concurrency); CensusTransformFast (census.h) is
// this at DefaultSimdLevel().
void CensusTransform(ImageView<const uint8_t> image, CensusWindow window, ImageView<uint64_t> codes,
                     SimdLevel level, int num_threads = 0);

}  // namespace terranav::stereo::fast
