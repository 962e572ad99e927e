// Accuracy tests of the census reference: properties that follow from its definition (Zabih &
// Woodfill 1994), the documented bit order and clamp-to-edge border; and fast-CPU parity.
#include "terranav/stereo/census.h"

#include <gtest/gtest.h>

#include "stereo/internal/stages_fast.h"
#include "testing/images.h"
#include "testing/tolerances.h"

namespace terranav::stereo {
namespace {

const CensusWindow kWindows[] = {CensusWindow::k5x5, CensusWindow::k7x7, CensusWindow::k9x7};

Image<uint64_t> Census(const Image<uint8_t>& img, CensusWindow w) {
  Image<uint64_t> codes(img.width(), img.height());
  CensusTransformReference(img, w, codes);
  return codes;
}

TEST(Census, ShapesAndBitCounts) {
  EXPECT_EQ(GetCensusShape(CensusWindow::k5x5).bits(), 24);
  EXPECT_EQ(GetCensusShape(CensusWindow::k7x7).bits(), 48);
  EXPECT_EQ(GetCensusShape(CensusWindow::k9x7).bits(), 62);
  EXPECT_EQ(CensusWindowName(CensusWindow::k9x7), "9x7");
}

TEST(Census, ConstantImageGivesZeroCodes) {
  for (CensusWindow w : kWindows) {
    const Image<uint64_t> c = Census(Image<uint8_t>(11, 9, 1, 77), w);
    for (int y = 0; y < 9; ++y)
      for (int x = 0; x < 11; ++x) ASSERT_EQ(c(x, y), 0u);
  }
}

// Strictly increasing in row-major order: every neighbour visited before the centre is darker,
// so the first bits/2 visits (the most significant bits) are 1 and the rest 0.
TEST(Census, BitOrderIsRowMajorMsbFirst) {
  for (CensusWindow w : kWindows) {
    const CensusShape s = GetCensusShape(w);
    Image<uint8_t> img(15, 11);
    for (int y = 0; y < 11; ++y)
      for (int x = 0; x < 15; ++x) img(x, y) = static_cast<uint8_t>(y * 15 + x);
    const Image<uint64_t> c = Census(img, w);
    const int n = s.bits(), half = n / 2;
    const uint64_t expected = ((uint64_t(1) << half) - 1) << (n - half);
    EXPECT_EQ(c(7, 5), expected) << CensusWindowName(w);
    EXPECT_EQ(c(7, 5) >> n, 0u) << "bits above w*h-1 stay zero";
  }
}

// One bright pixel: the neighbours around it see it at the mirrored window offset, i.e. every
// code of a pixel within the window has exactly the bits of the other darker neighbours.
TEST(Census, SingleDarkPixelSetsTheDocumentedBit) {
  for (CensusWindow w : kWindows) {
    const CensusShape s = GetCensusShape(w);
    Image<uint8_t> img(21, 21, 1, 100);
    img(10, 10) = 20;  // one dark pixel
    const Image<uint64_t> c = Census(img, w);
    const int rw = s.width / 2, rh = s.height / 2;
    for (int dy = -rh; dy <= rh; ++dy) {
      for (int dx = -rw; dx <= rw; ++dx) {
        if (dx == 0 && dy == 0) continue;
        // For the pixel at (10 - dx, 10 - dy) the dark pixel is the neighbour at offset (dx, dy).
        int visit = (dy + rh) * s.width + (dx + rw);
        if (visit > rh * s.width + rw) --visit;  // the centre is skipped
        const uint64_t expected = uint64_t(1) << (s.bits() - 1 - visit);
        ASSERT_EQ(c(10 - dx, 10 - dy), expected)
            << CensusWindowName(w) << " offset " << dx << "," << dy;
      }
    }
    EXPECT_EQ(c(10, 10), 0u);  // nothing is darker than the dark pixel
  }
}

// Census depends only on the order of intensities: any strictly increasing remap leaves it
// unchanged (the property that makes it robust to gain and bias between cameras).
TEST(Census, InvariantUnderMonotonicRemap) {
  const Image<uint8_t> img = testing::RandomImage<uint8_t>(37, 23, 5, 0, 127);
  Image<uint8_t> remapped(37, 23);
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) remapped(x, y) = static_cast<uint8_t>(2 * img(x, y) + 1);
  for (CensusWindow w : kWindows) {
    EXPECT_TRUE(testing::ImagesEqual<uint64_t>(Census(img, w), Census(remapped, w)));
  }
}

// Clamp to edge: a column-gradient image at x = 0 has its left neighbours replaced by itself,
// so they are never darker; at the right edge the right neighbours repeat the last column.
TEST(Census, ClampToEdge) {
  Image<uint8_t> img(12, 9);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 12; ++x) img(x, y) = static_cast<uint8_t>(10 * x);
  const CensusShape s = GetCensusShape(CensusWindow::k5x5);
  const Image<uint64_t> c = Census(img, CensusWindow::k5x5);
  // At x = 0 nothing is darker (left neighbours clamp to column 0, equal to the centre).
  EXPECT_EQ(c(0, 4), 0u);
  // At x = 11: columns 9, 10 are darker (1), columns 11, 12, 13 clamp to 11 (equal: 0).
  uint64_t expected = 0;
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      if (dx == 0 && dy == 0) continue;
      expected = (expected << 1) | (dx < 0 ? 1u : 0u);
    }
  EXPECT_EQ(c(11, 4), expected);
  EXPECT_EQ(s.bits(), 24);
}

TEST(Census, RejectsMismatchedSizes) {
  Image<uint8_t> img(8, 8);
  Image<uint64_t> codes(8, 7);
  EXPECT_THROW(CensusTransformReference(img, CensusWindow::k5x5, codes), InvalidArgument);
  EXPECT_THROW(CensusTransformFast(img, CensusWindow::k5x5, codes), InvalidArgument);
}

// The fast CPU path is bit-exact with the reference (awkward sizes, padded strides, threads), at
// every SIMD level this build and CPU have (the census kernel of the fast matcher, stages_fast.h).
TEST(Census, FastPathMatchesReference) {
  for (auto [w, h, stride] : {std::tuple{1, 1, -1}, {7, 5, 9}, {4, 30, -1}, {631, 479, 640}}) {
    const Image<uint8_t> img = testing::RandomImage<uint8_t>(w, h, 17, 0, 255, stride);
    for (CensusWindow win : kWindows) {
      Image<uint64_t> expected(w, h);
      CensusTransformReference(img, win, expected);
      for (int threads : {1, 2, 7}) {
        Image<uint64_t> actual(w, h, 1, 0, w + 5);
        CensusTransformFast(img, win, actual, threads);
        ASSERT_TRUE(testing::ImagesEqual<uint64_t>(expected, actual))
            << w << "x" << h << " " << CensusWindowName(win) << " threads " << threads;
      }
      for (fast::SimdLevel level : fast::AvailableSimdLevels()) {
        Image<uint64_t> actual(w, h, 1, 0, w + 5);
        fast::CensusTransform(img, win, actual, level, 2);
        ASSERT_TRUE(testing::ImagesEqual<uint64_t>(expected, actual))
            << w << "x" << h << " " << CensusWindowName(win) << " simd "
            << fast::SimdLevelName(level);
      }
    }
  }
}

}  // namespace
}  // namespace terranav::stereo
