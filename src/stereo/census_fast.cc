// Fast CPU census transform: parity-tested bit for bit against census_cpu.cc.
#include <algorithm>
#include <vector>

#include "terranav/core/thread_pool.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo {
namespace {

template <int W, int H>
void CensusRows(ImageView<const uint8_t> image, ImageView<uint64_t> codes, int y0, int y1) {
  constexpr int rw = W / 2, rh = H / 2;
  const int w = image.width(), h = image.height();
  std::vector<int> xs(static_cast<size_t>(w + 2 * rw));
  for (int i = 0; i < w + 2 * rw; ++i) xs[static_cast<size_t>(i)] = std::clamp(i - rw, 0, w - 1);
  for (int y = y0; y < y1; ++y) {
    const uint8_t* rows[H];
    for (int dy = -rh; dy <= rh; ++dy) rows[dy + rh] = image.row(std::clamp(y + dy, 0, h - 1));
    uint64_t* out = codes.row(y);
    const int x_in0 = std::min(rw, w), x_in1 = std::max(x_in0, w - rw);
    auto border = [&](int x) {
      const uint8_t c = rows[rh][x];
      uint64_t code = 0;
      for (int j = 0; j < H; ++j) {
        for (int i = 0; i < W; ++i) {
          if (j == rh && i == rw) continue;
          code = (code << 1) | (rows[j][xs[static_cast<size_t>(x + i)]] < c ? 1u : 0u);
        }
      }
      out[x] = code;
    };
    for (int x = 0; x < x_in0; ++x) border(x);
    for (int x = x_in0; x < x_in1; ++x) {  // interior: no clamping
      const uint8_t c = rows[rh][x];
      uint64_t code = 0;
      for (int j = 0; j < H; ++j) {
        const uint8_t* r = rows[j] + x - rw;
        for (int i = 0; i < W; ++i) {
          if (j == rh && i == rw) continue;
          code = (code << 1) | (r[i] < c ? 1u : 0u);
        }
      }
      out[x] = code;
    }
    for (int x = x_in1; x < w; ++x) border(x);
  }
}

}  // namespace

void CensusTransformFast(ImageView<const uint8_t> image, CensusWindow window, ImageView<uint64_t> codes,
                         int num_threads) {
  CheckSameSize(image, codes, "CensusTransformFast(image, codes)");
  TN_CHECK(image.channels() == 1 && codes.channels() == 1, InvalidArgument,
           "CensusTransformFast: image and codes must have one channel");
  if (image.empty()) return;
  const int threads = std::min(ResolveNumThreads(std::max(0, num_threads)), image.height());
  auto run = [&](int y0, int y1) {
    switch (window) {
      case CensusWindow::k5x5: CensusRows<5, 5>(image, codes, y0, y1); break;
      case CensusWindow::k7x7: CensusRows<7, 7>(image, codes, y0, y1); break;
      case CensusWindow::k9x7: CensusRows<9, 7>(image, codes, y0, y1); break;
    }
  };
  GetCensusShape(window);  // validates the enum
  const int h = image.height();
  ParallelFor(0, threads, [&](int64_t k, int) {
    run(static_cast<int>(h * k / threads), static_cast<int>(h * (k + 1) / threads));
  }, threads);
}

}  // namespace terranav::stereo
