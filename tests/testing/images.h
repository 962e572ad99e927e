// Random images with fixed seeds, and image comparison with diagnostics (mismatch count, largest
// difference, first coordinates).
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <type_traits>

#include "terranav/core/image.h"

namespace terranav::testing {

// Uniform random pixels in [lo, hi]; stride may pad rows (-1: contiguous).
template <typename T>
Image<T> RandomImage(int width, int height, uint32_t seed, T lo = std::numeric_limits<T>::min(),
                     T hi = std::numeric_limits<T>::max(), std::ptrdiff_t stride = -1, int channels = 1) {
  Image<T> img(width, height, channels, T{}, stride);
  std::mt19937 rng(seed);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width * channels; ++x) {
      if constexpr (std::is_integral_v<T>) {
        std::uniform_int_distribution<long long> d(lo, hi);
        img.row(y)[x] = static_cast<T>(d(rng));
      } else {
        std::uniform_real_distribution<double> d(lo, hi);
        img.row(y)[x] = static_cast<T>(d(rng));
      }
    }
  }
  return img;
}

// Smooth random texture (sum of a few sinusoids plus noise) that stereo and features can match.
Image<uint8_t> TexturedImage(int width, int height, uint32_t seed);

template <typename T>
::testing::AssertionResult ImagesNear(ImageView<const T> expected, ImageView<const T> actual,
                                      double tolerance) {
  if (expected.width() != actual.width() || expected.height() != actual.height() ||
      expected.channels() != actual.channels()) {
    return ::testing::AssertionFailure()
           << "size differs: expected " << expected.width() << "x" << expected.height() << "x"
           << expected.channels() << ", actual " << actual.width() << "x" << actual.height() << "x"
           << actual.channels();
  }
  long long mismatches = 0;
  double largest = 0;
  int first_x = -1, first_y = -1, largest_x = -1, largest_y = -1;
  for (int y = 0; y < expected.height(); ++y) {
    for (int x = 0; x < expected.width() * expected.channels(); ++x) {
      const double e = static_cast<double>(expected.row(y)[x]);
      const double a = static_cast<double>(actual.row(y)[x]);
      const bool both_nan = std::isnan(e) && std::isnan(a);
      const bool same_inf = std::isinf(e) && e == a;
      const double diff = (both_nan || same_inf) ? 0.0 : std::abs(e - a);
      if (diff > tolerance || (std::isnan(diff))) {
        if (mismatches == 0) {
          first_x = x / expected.channels();
          first_y = y;
        }
        ++mismatches;
        if (!(diff <= largest)) {
          largest = diff;
          largest_x = x / expected.channels();
          largest_y = y;
        }
      }
    }
  }
  if (mismatches == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << mismatches << " of " << static_cast<long long>(expected.width()) * expected.height()
         << " pixels differ by more than " << tolerance << "; first at (" << first_x << ","
         << first_y << "): expected " << +expected(first_x, first_y) << ", actual "
         << +actual(first_x, first_y) << "; largest difference " << largest << " at (" << largest_x
         << "," << largest_y << ")";
}

template <typename T>
::testing::AssertionResult ImagesEqual(ImageView<const T> expected, ImageView<const T> actual) {
  return ImagesNear<T>(expected, actual, 0.0);
}

}  // namespace terranav::testing
