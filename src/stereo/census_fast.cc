// Fast CPU census transform: the census_row kernel of the fast stereo path (stages_fast.h) over an
// edge-replicated copy of the image, rows split across threads. The fast matcher
// (stereo_fast_cpu.cc) calls the same PadForCensus and CensusRows. Parity-tested bit for bit
// against census_cpu.cc at every SIMD level (tests/stereo/census_test.cc).
#include <algorithm>
#include <cstring>
#include <vector>

#include "stereo/internal/stages_fast.h"
#include "terranav/core/thread_pool.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo {

namespace fast {

void PadForCensus(ImageView<const uint8_t> image, CensusWindow window, Image<uint8_t>& padded) {
  const CensusShape shape = GetCensusShape(window);
  const int rw = shape.width / 2, rh = shape.height / 2;
  const int w = image.width(), h = image.height();
  const int pw = w + 2 * rw, ph = h + 2 * rh;
  if (padded.width() != pw || padded.height() != ph) padded = Image<uint8_t>(pw, ph);
  for (int y = 0; y < ph; ++y) {
    const uint8_t* src = image.row(std::clamp(y - rh, 0, h - 1));
    uint8_t* dst = padded.row(y);
    std::memset(dst, src[0], rw);
    std::memcpy(dst + rw, src, w);
    std::memset(dst + rw + w, src[w - 1], rw);
  }
}

void CensusRows(const Kernels& kernels, ImageView<const uint8_t> padded, CensusWindow window,
                ImageView<uint64_t> codes, int y0, int y1) {
  const CensusShape shape = GetCensusShape(window);
  for (int y = y0; y < y1; ++y) {
    kernels.census_row(padded.row(y), padded.stride(), codes.width(), shape.width, shape.height,
                       codes.row(y));
  }
}

void CensusTransform(ImageView<const uint8_t> image, CensusWindow window, ImageView<uint64_t> codes,
                     SimdLevel level, int num_threads) {
  CheckSameSize(image, codes, "CensusTransformFast(image, codes)");
  TN_CHECK(image.channels() == 1 && codes.channels() == 1, InvalidArgument,
           "CensusTransformFast: image and codes must have one channel");
  GetCensusShape(window);  // validates the enum
  const Kernels& kernels = KernelsFor(level);
  if (image.empty()) return;
  Image<uint8_t> padded;
  PadForCensus(image, window, padded);
  const int threads = std::min(ResolveNumThreads(std::max(0, num_threads)), image.height());
  const int h = image.height();
  ParallelFor(
      0, threads,
      [&](int64_t k, int) {
        CensusRows(kernels, padded.view(), window, codes, static_cast<int>(h * k / threads),
                   static_cast<int>(h * (k + 1) / threads));
      },
      threads);
}

}  // namespace fast

void CensusTransformFast(ImageView<const uint8_t> image, CensusWindow window,
                         ImageView<uint64_t> codes, int num_threads) {
  fast::CensusTransform(image, window, codes, fast::DefaultSimdLevel(), num_threads);
}

}  // namespace terranav::stereo
