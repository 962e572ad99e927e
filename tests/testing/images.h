// Random images with fixed seeds, and image comparison with diagnostics (mismatch count, largest
// difference, first coordinates).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>

#include "terranav/core/image.h"

namespace terranav::testing {

// Uniform random pixels in [lo, hi]; stride may pad rows (-1: contiguous).
template <typename T>
Image<T> RandomImage(int width, int height, uint32_t seed, T lo = std::numeric_limits<T>::min(),
                     T hi = std::numeric_limits<T>::max(), std::ptrdiff_t stride = -1,
                     int channels = 1) {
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

namespace internal {

// A pixel value for a failure message: integers as integers (64-bit codes also in hex, where a
// one-bit difference shows), floats as they print.
template <typename T>
std::string PixelText(T v) {
  std::ostringstream os;
  if constexpr (std::is_integral_v<T>) {
    if constexpr (std::is_signed_v<T>) {
      os << static_cast<long long>(v);
    } else {
      os << static_cast<unsigned long long>(v);
    }
    if constexpr (sizeof(T) == 8)
      os << " (0x" << std::hex << static_cast<unsigned long long>(v) << ")";
  } else {
    os << +v;
  }
  return os.str();
}

// |e - a| without rounding: integers in 64-bit unsigned arithmetic (no double: it holds 53 bits,
// a 9x7 census code 62), floats in double (exact for float and double inputs).
template <typename T>
auto AbsDifference(T e, T a) {
  if constexpr (std::is_integral_v<T>) {
    using W = std::conditional_t<std::is_signed_v<T>, long long, unsigned long long>;
    const W we = static_cast<W>(e), wa = static_cast<W>(a);
    return we > wa ? static_cast<unsigned long long>(we) - static_cast<unsigned long long>(wa)
                   : static_cast<unsigned long long>(wa) - static_cast<unsigned long long>(we);
  } else {
    const double de = static_cast<double>(e), da = static_cast<double>(a);
    const bool both_nan = std::isnan(de) && std::isnan(da);
    const bool same_inf = std::isinf(de) && de == da;
    return (both_nan || same_inf) ? 0.0 : std::abs(de - da);
  }
}

}  // namespace internal

// Compares two images pixel by pixel. Integer images are compared as integers (a pixel differs
// when |e - a| > floor(tolerance)); float images in double (NaN equals NaN, an infinity itself).
// A failure names the mismatch count, the first kShownMismatches mismatches with their
// coordinates and values, and the largest difference with its coordinates.
inline constexpr int kShownMismatches = 5;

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
  using Diff = decltype(internal::AbsDifference<T>(T{}, T{}));
  Diff allowed{};
  if constexpr (std::is_integral_v<T>) {
    allowed = tolerance >= 0 ? static_cast<Diff>(std::floor(tolerance)) : Diff{0};
  } else {
    allowed = tolerance;
  }
  const int channels = expected.channels();
  long long mismatches = 0;
  Diff largest{};
  int largest_x = -1, largest_y = -1, largest_c = 0;
  std::ostringstream shown;
  auto where = [channels](int x, int y, int c) {
    std::ostringstream os;
    os << "(" << x << "," << y;
    if (channels > 1) os << ", channel " << c;
    os << ")";
    return os.str();
  };
  for (int y = 0; y < expected.height(); ++y) {
    const T* er = expected.row(y);
    const T* ar = actual.row(y);
    for (int i = 0; i < expected.width() * channels; ++i) {
      const Diff diff = internal::AbsDifference<T>(er[i], ar[i]);
      bool differs;
      if constexpr (std::is_integral_v<T>) {
        differs = tolerance < 0 || diff > allowed;  // as the double comparison: diff >= 0
      } else {
        differs = diff > allowed || std::isnan(diff);
      }
      if (!differs) continue;
      if (mismatches < kShownMismatches) {
        shown << "\n  at " << where(i / channels, y, i % channels) << ": expected "
              << internal::PixelText(er[i]) << ", actual " << internal::PixelText(ar[i]);
      }
      ++mismatches;
      if (largest_x < 0 || !(diff <= largest)) {
        largest = diff;
        largest_x = i / channels;
        largest_y = y;
        largest_c = i % channels;
      }
    }
  }
  if (mismatches == 0) return ::testing::AssertionSuccess();
  const long long total = static_cast<long long>(expected.width()) * expected.height() * channels;
  ::testing::AssertionResult failure = ::testing::AssertionFailure();
  failure << mismatches << " of " << total << " values differ by more than ";
  if constexpr (std::is_integral_v<T>) {
    failure << static_cast<unsigned long long>(allowed);
  } else {
    failure << tolerance;
  }
  failure << "; largest difference " << largest << " at " << where(largest_x, largest_y, largest_c)
          << "; first " << std::min<long long>(mismatches, kShownMismatches) << ":" << shown.str();
  return failure;
}

// Exact equality: integers as integers, floats bit for bit in value (NaN equals NaN).
template <typename T>
::testing::AssertionResult ImagesEqual(ImageView<const T> expected, ImageView<const T> actual) {
  return ImagesNear<T>(expected, actual, 0.0);
}

}  // namespace terranav::testing
