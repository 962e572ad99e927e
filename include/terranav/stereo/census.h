// Census transform (Zabih & Woodfill 1994): each pixel becomes a bit string that records which
// neighbours in a window are darker than it. Matching costs are Hamming distances between codes.
//
// Bit order (the same in the CPU reference, the fast CPU path and the Vulkan shader): the
// neighbours are visited in row-major order over the window (dy from -h/2 to h/2, then dx from
// -w/2 to w/2), skipping the centre; each visit shifts the code left by one and ORs in
// (neighbour < centre). So the top-left neighbour is the most significant of the
// w*h-1 used bits, and the right-hand neighbour of the bottom row is bit 0. Pixels outside the
// image take the value of the nearest edge pixel (clamp to edge).
#pragma once

#include <cstdint>
#include <string_view>

#include "terranav/core/image.h"

namespace terranav::stereo {

enum class CensusWindow { k5x5, k7x7, k9x7 };  // width x height

struct CensusShape {
  int width;
  int height;
  int bits() const { return width * height - 1; }
};

CensusShape GetCensusShape(CensusWindow window);
std::string_view CensusWindowName(CensusWindow window);  // "5x5", "7x7", "9x7"

// Census codes of a grey image (64-bit per pixel; the used bits are the low w*h-1).
// Throws InvalidArgument when the sizes of image and codes differ.
void CensusTransformReference(ImageView<const uint8_t> image, CensusWindow window,
                              ImageView<uint64_t> codes);

}  // namespace terranav::stereo

namespace terranav::stereo {

// The fast CPU census: same codes as the reference (parity-tested bit for bit); the census kernel
// of the fast stereo matcher (Backend::kCpu) at its SIMD level (environment TERRANAV_SIMD=scalar,
// avx2 or avx512; default the widest this build and CPU support), rows split across threads
// (num_threads <= 0: NumThreads(), core/thread_pool.h).
void CensusTransformFast(ImageView<const uint8_t> image, CensusWindow window,
                         ImageView<uint64_t> codes, int num_threads = 0);

}  // namespace terranav::stereo
