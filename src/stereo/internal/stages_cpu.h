// ref:: stages of the stereo pipeline: the reference loops (the specification). See stages.h for
// the contract both implementations follow.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo {

// A W x H x D volume stored with d fastest: element (x, y, d) at ((y * width + x) * depth + d).
// Cost volumes (uint8) and aggregated costs S (uint16) use it. Row r of a strip volume is image
// row y_begin + r (the stage functions take y_begin).
template <typename T>
struct Volume {
  int width = 0;
  int height = 0;
  int depth = 0;
  std::vector<T> data;

  Volume() = default;
  Volume(int w, int h, int d)
      : width(w), height(h), depth(d), data(static_cast<size_t>(w) * h * d) {}
  void Resize(int w, int h, int d) {
    width = w;
    height = h;
    depth = d;
    data.assign(static_cast<size_t>(w) * h * d, T{});
  }
  T* at(int x, int y) { return data.data() + (static_cast<size_t>(y) * width + x) * depth; }
  const T* at(int x, int y) const {
    return data.data() + (static_cast<size_t>(y) * width + x) * depth;
  }
};
using CostVolume = Volume<uint8_t>;
using CostSum = Volume<uint16_t>;

// Contract constants (stages.h).
inline constexpr int16_t kInvalidQ4 = INT16_MIN;
inline constexpr uint8_t kNccMaxCost = 127;

struct SgmParams {
  int paths = 8;  // 1, 4 or 8
  int p1 = 10;
  int p2 = 120;
  bool p2_edge_adaptive = false;
};

// P2 for the step from q to p (stage 3 of the contract).
inline int EffectiveP2(const SgmParams& params, int grey_p, int grey_q) {
  if (!params.p2_edge_adaptive) return params.p2;
  const int diff = grey_p > grey_q ? grey_p - grey_q : grey_q - grey_p;
  const int reduced = params.p2 * 16 / (16 + diff);
  return reduced > params.p1 + 1 ? reduced : params.p1 + 1;
}

// The path directions r = (dx, dy) in contract order: the first `paths` of them are used.
struct PathDirection {
  int dx, dy;
};
inline constexpr PathDirection kPathDirections[8] = {{1, 0}, {-1, 0}, {0, 1},  {0, -1},
                                                     {1, 1}, {-1, 1}, {1, -1}, {-1, -1}};

// NCC cost from the exact integer window sums (stage 2): cov = n*sum(LR) - sum(L)*sum(R), var =
// n*sum(X^2) - sum(X)^2. Shared by the reference and the fast path so both quantise identically.
uint8_t NccQuantise(int64_t cov, int64_t var_left, int64_t var_right);

namespace ref {
inline void CensusTransform(ImageView<const uint8_t> image, CensusWindow window,
                            ImageView<uint64_t> codes) {
  CensusTransformReference(image, window, codes);
}

// Stage 2, census: cost rows [y_begin, y_begin + cost.height) of the full image; cost must be
// sized (codes width, rows, num_disparities) before the call. max_cost = the window's bit count.
void CensusCost(ImageView<const uint64_t> codes_left, ImageView<const uint64_t> codes_right,
                int min_disparity, int max_cost, CostVolume& cost, int y_begin = 0);

// Stage 2, NCC over a window x window square (odd, 3..11).
void NccCost(ImageView<const uint8_t> left, ImageView<const uint8_t> right, int window,
             int min_disparity, CostVolume& cost, int y_begin = 0);

// Stage 3: S = sum over the paths of L_r; grey is the left image (edge-adaptive P2). S is resized.
void AggregateSgm(const CostVolume& cost, ImageView<const uint8_t> grey, const SgmParams& params,
                  CostSum& sum);

// Stages 4-5: left disparity in x16 fixed point (kInvalidQ4 where the uniqueness test fails).
// `sum` rows are image rows y_begin...; disparity has the full image size.
void WinnerTakeAll(const CostSum& sum, int min_disparity, int uniqueness_ratio, bool subpixel,
                   ImageView<int16_t> disparity_q4, int y_begin = 0);

// Stage 6: right disparity map from the same S.
void RightDisparity(const CostSum& sum, int min_disparity, bool subpixel,
                    ImageView<int16_t> disparity_q4, int y_begin = 0);

// Stage 7: 3x3 median (in and out must not alias).
void Median3x3(ImageView<const int16_t> in, ImageView<int16_t> out);

// Stage 8: left-right check; left is updated in place.
void LeftRightCheck(ImageView<int16_t> left_q4, ImageView<const int16_t> right_q4, int max_diff_px);

// Stage 9: speckle removal in place; range_px in pixels (compared in x16 units).
void RemoveSpeckles(ImageView<int16_t> disparity_q4, int window_size, int range_px);
}  // namespace ref

}  // namespace terranav::stereo
