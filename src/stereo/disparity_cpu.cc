// CPU reference of the disparity stages (4-9 of stages.h): winner-take-all with OpenCV's
// uniqueness rule and parabola sub-pixel step, the right map from the same aggregated costs,
// 3x3 median, left-right consistency check and speckle removal (connected regions).
#include <algorithm>
#include <array>
#include <vector>

#include "stereo/internal/stages_cpu.h"

namespace terranav::stereo {
namespace {

int FloorDiv(int a, int b) {  // b > 0
  const int q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

// Sub-pixel offset in 1/16 px from S at d*-1, d*, d*+1 (stage 5).
int SubpixelQ4(int s_minus, int s_best, int s_plus) {
  const int den = std::max(s_minus + s_plus - 2 * s_best, 1);
  return FloorDiv((s_minus - s_plus) * 16 + den, 2 * den);
}

void CheckSumFits(const CostSum& sum, ImageView<int16_t> disparity, int y_begin, const char* what) {
  TN_CHECK(
      sum.width == disparity.width() && y_begin >= 0 && y_begin + sum.height <= disparity.height(),
      InvalidArgument,
      what << ": aggregated volume " << sum.width << "x" << sum.height << " at row " << y_begin
           << " does not fit the disparity map " << disparity.width() << "x" << disparity.height());
}

}  // namespace

namespace ref {

void WinnerTakeAll(const CostSum& sum, int min_disparity, int uniqueness_ratio, bool subpixel,
                   ImageView<int16_t> disparity_q4, int y_begin) {
  CheckSumFits(sum, disparity_q4, y_begin, "ref::WinnerTakeAll");
  const int nd = sum.depth;
  for (int r = 0; r < sum.height; ++r) {
    for (int x = 0; x < sum.width; ++x) {
      const uint16_t* s = sum.at(x, r);
      int best = 0;
      for (int d = 1; d < nd; ++d) {
        if (s[d] < s[best]) best = d;
      }
      bool unique = true;
      for (int d = 0; d < nd; ++d) {
        if (std::abs(d - best) > 1 &&
            static_cast<int>(s[d]) * (100 - uniqueness_ratio) < static_cast<int>(s[best]) * 100) {
          unique = false;
          break;
        }
      }
      int16_t q4 = kInvalidQ4;
      if (unique) {
        int v = (min_disparity + best) * 16;
        if (subpixel && best > 0 && best < nd - 1)
          v += SubpixelQ4(s[best - 1], s[best], s[best + 1]);
        q4 = static_cast<int16_t>(v);
      }
      disparity_q4(x, y_begin + r) = q4;
    }
  }
}

void RightDisparity(const CostSum& sum, int min_disparity, bool subpixel,
                    ImageView<int16_t> disparity_q4, int y_begin) {
  CheckSumFits(sum, disparity_q4, y_begin, "ref::RightDisparity");
  const int nd = sum.depth, w = sum.width;
  for (int r = 0; r < sum.height; ++r) {
    for (int xr = 0; xr < w; ++xr) {
      // S_R(xr, d) = S(xr + min_disparity + d, d) for the d that land inside the image.
      const int d_lo = std::max(0, -(xr + min_disparity));
      const int d_hi = std::min(nd, w - (xr + min_disparity));  // exclusive
      int16_t q4 = kInvalidQ4;
      if (d_lo < d_hi) {
        auto s_at = [&](int d) { return static_cast<int>(sum.at(xr + min_disparity + d, r)[d]); };
        int best = d_lo;
        for (int d = d_lo + 1; d < d_hi; ++d) {
          if (s_at(d) < s_at(best)) best = d;
        }
        int v = (min_disparity + best) * 16;
        if (subpixel && best - 1 >= d_lo && best + 1 < d_hi) {
          v += SubpixelQ4(s_at(best - 1), s_at(best), s_at(best + 1));
        }
        q4 = static_cast<int16_t>(v);
      }
      disparity_q4(xr, y_begin + r) = q4;
    }
  }
}

void Median3x3(ImageView<const int16_t> in, ImageView<int16_t> out) {
  CheckSameSize(in, out, "ref::Median3x3(in, out)");
  const int w = in.width(), h = in.height();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (in(x, y) == kInvalidQ4) {
        out(x, y) = kInvalidQ4;
        continue;
      }
      std::array<int16_t, 9> v{};
      int k = 0;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          v[k++] = in(std::clamp(x + i, 0, w - 1), std::clamp(y + j, 0, h - 1));
        }
      }
      std::nth_element(v.begin(), v.begin() + 4, v.end());  // INT16_MIN (invalid) sorts lowest
      out(x, y) = v[4];
    }
  }
}

void LeftRightCheck(ImageView<int16_t> left_q4, ImageView<const int16_t> right_q4,
                    int max_diff_px) {
  CheckSameSize(left_q4, right_q4, "ref::LeftRightCheck(left, right)");
  const int w = left_q4.width();
  for (int y = 0; y < left_q4.height(); ++y) {
    for (int x = 0; x < w; ++x) {
      const int q4 = left_q4(x, y);
      if (q4 == kInvalidQ4) continue;
      const int xr = x - ((q4 + 8) >> 4);  // arithmetic shift: floor
      bool ok = xr >= 0 && xr < w;
      if (ok) {
        const int qr = right_q4(xr, y);
        ok = qr != kInvalidQ4 && std::abs(q4 - qr) <= 16 * max_diff_px;
      }
      if (!ok) left_q4(x, y) = kInvalidQ4;
    }
  }
}

void RemoveSpeckles(ImageView<int16_t> disparity_q4, int window_size, int range_px) {
  if (window_size <= 0) return;
  const int w = disparity_q4.width(), h = disparity_q4.height();
  const int max_step = 16 * range_px;
  std::vector<int> label(static_cast<size_t>(w) * h, -1);
  std::vector<int> region;  // pixel indices of the current region
  std::vector<int> stack;
  int next_label = 0;
  for (int y0 = 0; y0 < h; ++y0) {
    for (int x0 = 0; x0 < w; ++x0) {
      const size_t i0 = static_cast<size_t>(y0) * w + x0;
      if (label[i0] >= 0 || disparity_q4(x0, y0) == kInvalidQ4) continue;
      region.clear();
      stack.assign(1, static_cast<int>(i0));
      label[i0] = next_label;
      while (!stack.empty()) {
        const int i = stack.back();
        stack.pop_back();
        region.push_back(i);
        const int x = i % w, y = i / w;
        const int v = disparity_q4(x, y);
        const int nx[4] = {x - 1, x + 1, x, x};
        const int ny[4] = {y, y, y - 1, y + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || nx[k] >= w || ny[k] < 0 || ny[k] >= h) continue;
          const size_t j = static_cast<size_t>(ny[k]) * w + nx[k];
          const int u = disparity_q4(nx[k], ny[k]);
          if (label[j] >= 0 || u == kInvalidQ4 || std::abs(u - v) > max_step) continue;
          label[j] = next_label;
          stack.push_back(static_cast<int>(j));
        }
      }
      if (static_cast<int>(region.size()) < window_size) {
        for (int i : region) disparity_q4(i % w, i / w) = kInvalidQ4;
      }
      ++next_label;
    }
  }
}

}  // namespace ref
}  // namespace terranav::stereo
