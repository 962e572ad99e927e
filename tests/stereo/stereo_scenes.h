// Synthetic rectified stereo pairs with exact ground truth for the stereo tests: a continuous
// random texture (bilinear value noise plus a sinusoid) seen through planes and fronto-parallel
// steps. Disparity convention x_right = x_left - d.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>

#include "terranav/core/image.h"

namespace terranav::stereo::scenes {

// Smooth random texture in [0, 255], defined for any real (u, v); `layer` gives independent ones.
inline double Texture(double u, double v, uint32_t layer) {
  auto lattice = [layer](int64_t i, int64_t j) {
    uint64_t h = static_cast<uint64_t>(i) * 0x9E3779B97F4A7C15ull ^
                 static_cast<uint64_t>(j) * 0xC2B2AE3D27D4EB4Full ^ (uint64_t{layer} << 32);
    h ^= h >> 29;
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 32;
    return static_cast<double>(h % 2001) / 1000.0 - 1.0;
  };
  const double s = 1.7;  // lattice spacing [px]
  const double fu = u / s, fv = v / s;
  const int64_t iu = static_cast<int64_t>(std::floor(fu)),
                iv = static_cast<int64_t>(std::floor(fv));
  const double a = fu - iu, b = fv - iv;
  const double n = (1 - a) * (1 - b) * lattice(iu, iv) + a * (1 - b) * lattice(iu + 1, iv) +
                   (1 - a) * b * lattice(iu, iv + 1) + a * b * lattice(iu + 1, iv + 1);
  return std::clamp(128.0 + 90.0 * n + 25.0 * std::sin(0.21 * u + 0.13 * v + layer), 0.0, 255.0);
}

inline uint8_t Pixel(double v) { return static_cast<uint8_t>(std::lround(v)); }

struct SyntheticPair {
  Image<uint8_t> left, right;
  Image<float> disparity;   // ground truth of the left image [px]
  Image<uint8_t> occluded;  // 1 where the left pixel is hidden in the right image
};

// A slanted plane d = a + b * x_left + c * y.
inline SyntheticPair SlantedPlane(int w, int h, double a, double b, double c) {
  SyntheticPair p{Image<uint8_t>(w, h), Image<uint8_t>(w, h), Image<float>(w, h),
                  Image<uint8_t>(w, h)};
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      p.left(x, y) = Pixel(Texture(x, y, 1));
      p.disparity(x, y) = static_cast<float>(a + b * x + c * y);
      // x_left - d(x_left) = x_right  =>  x_left = (x_right + a + c y) / (1 - b).
      p.right(x, y) = Pixel(Texture((x + a + c * y) / (1.0 - b), y, 1));
      p.occluded(x, y) = 0;
    }
  }
  return p;
}

// Background at disparity d_back, a rectangle [x0, x1) x [y0, y1) in front at d_front > d_back.
inline SyntheticPair Step(int w, int h, int d_back, int d_front, int x0, int x1, int y0, int y1) {
  SyntheticPair p{Image<uint8_t>(w, h), Image<uint8_t>(w, h), Image<float>(w, h),
                  Image<uint8_t>(w, h)};
  auto in_front = [&](int x, int y) { return x >= x0 && x < x1 && y >= y0 && y < y1; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const bool f = in_front(x, y);
      p.left(x, y) = Pixel(f ? Texture(x, y, 2) : Texture(x, y, 3));
      p.disparity(x, y) = static_cast<float>(f ? d_front : d_back);
      // Right pixel x: the front layer if it covers it, else the background.
      p.right(x, y) =
          Pixel(in_front(x + d_front, y) ? Texture(x + d_front, y, 2) : Texture(x + d_back, y, 3));
      // A background left pixel is occluded when the front layer covers its right position.
      p.occluded(x, y) = (!f && in_front(x - d_back + d_front, y)) ? 1 : 0;
    }
  }
  return p;
}

}  // namespace terranav::stereo::scenes
