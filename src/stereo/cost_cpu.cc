// CPU reference of the matching costs (stage 2 of stages.h): census Hamming distance (Zabih &
// Woodfill 1994) and zero-mean normalised cross-correlation, quantised to uint8.
#include <algorithm>
#include <cmath>

#include "stereo/internal/stages_cpu.h"

namespace terranav::stereo {

uint8_t NccQuantise(int64_t cov, int64_t var_left, int64_t var_right) {
  const double denom = static_cast<double>(var_left) * static_cast<double>(var_right);
  const double rho = denom > 0.0 ? static_cast<double>(cov) / std::sqrt(denom) : 0.0;
  const double c = std::round(63.5 * (1.0 - rho));
  return static_cast<uint8_t>(std::clamp(c, 0.0, static_cast<double>(kNccMaxCost)));
}

namespace ref {

void CensusCost(ImageView<const uint64_t> codes_left, ImageView<const uint64_t> codes_right,
                int min_disparity, int max_cost, CostVolume& cost, int y_begin) {
  CheckSameSize(codes_left, codes_right, "ref::CensusCost(codes_left, codes_right)");
  const int w = codes_left.width();
  TN_CHECK(cost.width == w && y_begin >= 0 && y_begin + cost.height <= codes_left.height(),
           InvalidArgument,
           "ref::CensusCost: cost volume " << cost.width << "x" << cost.height << " at row "
                                           << y_begin << " does not fit codes " << w << "x"
                                           << codes_left.height());
  for (int r = 0; r < cost.height; ++r) {
    const int y = y_begin + r;
    for (int x = 0; x < w; ++x) {
      uint8_t* c = cost.at(x, r);
      for (int d = 0; d < cost.depth; ++d) {
        const int xr = x - (min_disparity + d);
        if (xr < 0 || xr >= w) {
          c[d] = static_cast<uint8_t>(max_cost);
        } else {
          c[d] = static_cast<uint8_t>(__builtin_popcountll(codes_left(x, y) ^ codes_right(xr, y)));
        }
      }
    }
  }
}

void NccCost(ImageView<const uint8_t> left, ImageView<const uint8_t> right, int window,
             int min_disparity, CostVolume& cost, int y_begin) {
  CheckSameSize(left, right, "ref::NccCost(left, right)");
  TN_CHECK(window >= 3 && window <= 11 && window % 2 == 1, InvalidArgument,
           "ref::NccCost: window=" << window << ": must be odd in [3, 11]");
  const int w = left.width(), h = left.height();
  TN_CHECK(cost.width == w && y_begin >= 0 && y_begin + cost.height <= h, InvalidArgument,
           "ref::NccCost: cost volume " << cost.width << "x" << cost.height << " at row " << y_begin
                                        << " does not fit image " << w << "x" << h);
  const int rad = window / 2;
  const int64_t n = static_cast<int64_t>(window) * window;
  for (int r = 0; r < cost.height; ++r) {
    const int y = y_begin + r;
    for (int x = 0; x < w; ++x) {
      uint8_t* c = cost.at(x, r);
      for (int d = 0; d < cost.depth; ++d) {
        const int xr = x - (min_disparity + d);
        if (xr < 0 || xr >= w) {
          c[d] = kNccMaxCost;
          continue;
        }
        int64_t sl = 0, sr = 0, sll = 0, srr = 0, slr = 0;
        for (int j = -rad; j <= rad; ++j) {
          const int yy = std::clamp(y + j, 0, h - 1);
          for (int i = -rad; i <= rad; ++i) {
            const int a = left(std::clamp(x + i, 0, w - 1), yy);
            const int b = right(std::clamp(xr + i, 0, w - 1), yy);
            sl += a;
            sr += b;
            sll += a * a;
            srr += b * b;
            slr += a * b;
          }
        }
        c[d] = NccQuantise(n * slr - sl * sr, n * sll - sl * sl, n * srr - sr * sr);
      }
    }
  }
}

}  // namespace ref
}  // namespace terranav::stereo
