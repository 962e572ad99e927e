// The image comparisons of tests/testing/images.h: integers are compared as integers, so a
// one-bit difference in the high bits of a 62-bit census code fails (a comparison through double,
// 53 bits of mantissa, would not see it), and a failure names the count, coordinates and values.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include "testing/images.h"

namespace terranav::testing {
namespace {

TEST(ImagesCompare, OneLowBitOfAHighCensusCodeFails) {
  // A 9x7 census code uses 62 bits; near 2^61 a double cannot tell codes one apart.
  const uint64_t code = (uint64_t(1) << 61) | (uint64_t(1) << 40) | 0x5a5a5a5aull;
  static_assert((uint64_t(1) << 61) > (uint64_t(1) << 53));
  ASSERT_EQ(static_cast<double>(code), static_cast<double>(code ^ 1u));  // the trap
  Image<uint64_t> expected(7, 5, 1, code), actual(7, 5, 1, code);
  EXPECT_TRUE(ImagesEqual<uint64_t>(expected, actual));
  actual(3, 2) = code ^ 1u;
  const ::testing::AssertionResult r = ImagesEqual<uint64_t>(expected, actual);
  EXPECT_FALSE(r);
  const std::string msg = r.message();
  EXPECT_NE(msg.find("1 of 35 values differ"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at (3,2)"), std::string::npos) << msg;
  EXPECT_NE(msg.find(std::to_string(code)), std::string::npos) << msg;
  EXPECT_NE(msg.find(std::to_string(code ^ 1u)), std::string::npos) << msg;
  EXPECT_FALSE(ImagesNear<uint64_t>(expected, actual, 0.5));  // floor(0.5) = 0: still exact
  EXPECT_TRUE(ImagesNear<uint64_t>(expected, actual, 1.0));
}

TEST(ImagesCompare, TheTopBitAndLargeDifferencesAreExact) {
  const uint64_t top = uint64_t(1) << 63;
  Image<uint64_t> expected(2, 1, 1, top), actual(2, 1, 1, top);
  actual(1, 0) = top | 1u;
  EXPECT_FALSE(ImagesEqual<uint64_t>(expected, actual));
  actual(1, 0) = 0;  // a difference of 2^63: no overflow in the difference
  EXPECT_FALSE(ImagesNear<uint64_t>(expected, actual, 1e18));
  EXPECT_TRUE(ImagesNear<uint64_t>(expected, actual, 9.3e18));
}

TEST(ImagesCompare, SignedIntegersAndFirstMismatchesAreListed) {
  Image<int16_t> expected(10, 3, 1, int16_t{-32768}), actual(10, 3, 1, int16_t{-32768});
  for (int x = 0; x < 8; ++x) actual(x, 1) = 32767;
  const ::testing::AssertionResult r = ImagesEqual<int16_t>(expected, actual);
  EXPECT_FALSE(r);
  const std::string msg = r.message();
  EXPECT_NE(msg.find("8 of 30 values differ"), std::string::npos) << msg;
  EXPECT_NE(msg.find("largest difference 65535"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at (0,1): expected -32768, actual 32767"), std::string::npos) << msg;
  EXPECT_NE(msg.find("at (4,1)"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("at (5,1)"), std::string::npos) << msg;  // only the first five are listed
}

TEST(ImagesCompare, FloatsKeepNanAndInfinityRules) {
  Image<float> expected(3, 1, 1, 1.0f), actual(3, 1, 1, 1.0f);
  expected(0, 0) = actual(0, 0) = std::numeric_limits<float>::quiet_NaN();
  expected(1, 0) = actual(1, 0) = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(ImagesEqual<float>(expected, actual));
  actual(2, 0) = std::nextafter(1.0f, 2.0f);
  EXPECT_FALSE(ImagesEqual<float>(expected, actual));
  EXPECT_TRUE(ImagesNear<float>(expected, actual, 1e-6));
  actual(0, 0) = 0.0f;
  EXPECT_FALSE(ImagesNear<float>(expected, actual, 1e6));
}

}  // namespace
}  // namespace terranav::testing
