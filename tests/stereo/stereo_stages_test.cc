// Unit tests of the ref:: stereo stages (stages.h contract) on small inputs whose results are
// worked out by hand, and of StereoMatcherOptions::Validate.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "stereo/internal/stages_cpu.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {
namespace {

TEST(StereoStages, CensusCostIsHammingDistanceAndMaxOutside) {
  Image<uint64_t> l(4, 1), r(4, 1);
  for (int x = 0; x < 4; ++x) {
    l(x, 0) = 0b1011u << x;
    r(x, 0) = 0b0001u << x;
  }
  CostVolume cost(4, 1, 3);
  ref::CensusCost(l, r, /*min_disparity=*/0, /*max_cost=*/62, cost);
  EXPECT_EQ(cost.at(0, 0)[0], 2);   // 1011 ^ 0001
  EXPECT_EQ(cost.at(0, 0)[1], 62);  // x - 1 < 0
  EXPECT_EQ(cost.at(2, 0)[2], __builtin_popcountll((0b1011u << 2) ^ 0b0001u));
  CostVolume neg(4, 1, 2);
  ref::CensusCost(l, r, /*min_disparity=*/-1, 62, neg);
  EXPECT_EQ(neg.at(3, 0)[0], 62);  // x + 1 = 4 outside
  EXPECT_EQ(neg.at(2, 0)[0], __builtin_popcountll((0b1011u << 2) ^ (0b0001u << 3)));
}

TEST(StereoStages, NccCostOfEqualInvertedAndFlatWindows) {
  Image<uint8_t> a(9, 9), inv(9, 9), flat(9, 9, 1, 50);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 9; ++x) {
      a(x, y) = static_cast<uint8_t>((x * 37 + y * 91) % 200);
      inv(x, y) = static_cast<uint8_t>(255 - a(x, y));
    }
  CostVolume c(9, 9, 2);
  ref::NccCost(a, a, 3, 0, c);
  EXPECT_EQ(c.at(4, 4)[0], 0);    // rho = 1
  EXPECT_EQ(c.at(0, 4)[1], 127);  // x - 1 < 0
  ref::NccCost(a, inv, 5, 0, c);
  EXPECT_EQ(c.at(4, 4)[0], 127);  // rho = -1
  ref::NccCost(a, flat, 3, 0, c);
  EXPECT_EQ(c.at(4, 4)[0], 64);  // zero variance: rho = 0, round(63.5) = 64
}

TEST(StereoStages, SgmOnePathMatchesHandComputedRecurrence) {
  CostVolume cost(2, 1, 3);
  const uint8_t c0[3] = {0, 5, 9}, c1[3] = {7, 1, 4};
  std::copy(c0, c0 + 3, cost.at(0, 0));
  std::copy(c1, c1 + 3, cost.at(1, 0));
  Image<uint8_t> grey(2, 1, 1, 100);
  CostSum s;
  ref::AggregateSgm(cost, grey, SgmParams{1, 2, 6, false}, s);
  // L(1, d) = C(1, d) + min(L(0, d), L(0, d +- 1) + 2, 0 + 6) - 0.
  EXPECT_EQ(s.at(0, 0)[0], 0);
  EXPECT_EQ(s.at(1, 0)[0], 7);
  EXPECT_EQ(s.at(1, 0)[1], 3);
  EXPECT_EQ(s.at(1, 0)[2], 10);
  // Edge-adaptive: |dI| = 16 halves P2 to 3 (above P1 + 1 = 3).
  grey(1, 0) = 116;
  ref::AggregateSgm(cost, grey, SgmParams{1, 2, 6, true}, s);
  EXPECT_EQ(s.at(1, 0)[2], 7);
  EXPECT_EQ(EffectiveP2(SgmParams{1, 2, 6, true}, 0, 255), 3);  // floored at P1 + 1
}

TEST(StereoStages, SgmPathsOnOnePixelSumTheCost) {
  CostVolume cost(1, 1, 4);
  for (int d = 0; d < 4; ++d) cost.at(0, 0)[d] = static_cast<uint8_t>(3 * d + 1);
  Image<uint8_t> grey(1, 1);
  for (int paths : {1, 4, 8}) {
    CostSum s;
    ref::AggregateSgm(cost, grey, SgmParams{paths, 1, 5, false}, s);
    for (int d = 0; d < 4; ++d) EXPECT_EQ(s.at(0, 0)[d], paths * (3 * d + 1));
  }
}

TEST(StereoStages, SgmFourPathsOnAConstantColumnFavourTheCommonMinimum) {
  // Every pixel prefers d = 2 except one outlier preferring d = 0: aggregation fixes it.
  CostVolume cost(5, 5, 4);
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 5; ++x)
      for (int d = 0; d < 4; ++d) cost.at(x, y)[d] = static_cast<uint8_t>(d == 2 ? 0 : 10);
  for (int d = 0; d < 4; ++d) cost.at(2, 2)[d] = static_cast<uint8_t>(d == 0 ? 0 : 12);
  Image<uint8_t> grey(5, 5);
  CostSum s;
  ref::AggregateSgm(cost, grey, SgmParams{4, 3, 20, false}, s);
  Image<int16_t> disp(5, 5);
  ref::WinnerTakeAll(s, 0, 0, false, disp);
  EXPECT_EQ(disp(2, 2), 2 * 16);
}

CostSum OneRowSum(const std::vector<std::vector<int>>& per_pixel) {
  CostSum s(static_cast<int>(per_pixel.size()), 1, static_cast<int>(per_pixel[0].size()));
  for (size_t x = 0; x < per_pixel.size(); ++x)
    for (size_t d = 0; d < per_pixel[x].size(); ++d)
      s.at(static_cast<int>(x), 0)[d] = static_cast<uint16_t>(per_pixel[x][d]);
  return s;
}

TEST(StereoStages, WtaSubpixelUsesFloorDivisionAndTiesTakeSmallestD) {
  const CostSum s = OneRowSum({{50, 20, 10, 14, 60}, {50, 14, 10, 20, 60}, {5, 5, 9, 9, 9}});
  Image<int16_t> d(3, 1);
  ref::WinnerTakeAll(s, /*min_disparity=*/3, /*uniqueness=*/0, /*subpixel=*/true, d);
  // den = 20 + 14 - 20 = 14: floor((6 * 16 + 14) / 28) = 3; floor((-96 + 14) / 28) = -3.
  EXPECT_EQ(d(0, 0), (3 + 2) * 16 + 3);
  EXPECT_EQ(d(1, 0), (3 + 2) * 16 - 3);
  EXPECT_EQ(d(2, 0), 3 * 16);  // tie -> d = 0, no sub-pixel at the range border
  ref::WinnerTakeAll(s, 3, 0, false, d);
  EXPECT_EQ(d(0, 0), 5 * 16);
}

TEST(StereoStages, UniquenessFollowsOpenCvRule) {
  // Best 100 at d = 1; d = 4 (|4 - 1| > 1) has 104: 104 * 95 < 100 * 100 fails ratio 5.
  const CostSum s = OneRowSum({{120, 100, 101, 130, 104}});
  Image<int16_t> d(1, 1);
  ref::WinnerTakeAll(s, 0, 5, false, d);
  EXPECT_EQ(d(0, 0), kInvalidQ4);
  ref::WinnerTakeAll(s, 0, 3, false, d);  // 104 * 97 = 10088 >= 10000: unique
  EXPECT_EQ(d(0, 0), 16);
}

TEST(StereoStages, RightMapReadsTheDiagonalOfS) {
  // w = 4, D = 2, min 0: S_R(xr, d) = S(xr + d, d).
  const CostSum s = OneRowSum({{1, 9}, {9, 9}, {9, 2}, {3, 9}});
  Image<int16_t> r(4, 1);
  ref::RightDisparity(s, 0, false, r);
  EXPECT_EQ(r(0, 0), 0);   // S(0,0)=1 vs S(1,1)=9
  EXPECT_EQ(r(1, 0), 16);  // S(1,0)=9 vs S(2,1)=2
  EXPECT_EQ(r(2, 0), 0);   // S(2,0)=9 vs S(3,1)=9: tie -> 0
  EXPECT_EQ(r(3, 0), 0);   // only d = 0 inside
}

TEST(StereoStages, MedianKeepsInvalidCentreAndSortsInvalidLowest) {
  Image<int16_t> in(3, 3, 1, 32), out(3, 3);
  in(0, 0) = kInvalidQ4;
  in(1, 0) = kInvalidQ4;
  in(2, 2) = 400;
  in(1, 2) = kInvalidQ4;
  ref::Median3x3(in, out);
  EXPECT_EQ(out(1, 1), 32);
  in(1, 1) = kInvalidQ4;
  ref::Median3x3(in, out);
  EXPECT_EQ(out(1, 1), kInvalidQ4);
  // (2, 0) sees, clamped, 3 invalid and 6 valid values.
  EXPECT_EQ(out(2, 0), 32);
}

TEST(StereoStages, LeftRightCheck) {
  Image<int16_t> l(6, 1), r(6, 1, 1, 0);
  for (int x = 0; x < 6; ++x) l(x, 0) = 2 * 16 + 7;  // rounds to 2 (7 < 8)
  r(1, 0) = 2 * 16 + 7;
  r(2, 0) = 4 * 16;
  r(3, 0) = kInvalidQ4;
  ref::LeftRightCheck(l, r, 1);
  EXPECT_EQ(l(0, 0), kInvalidQ4);  // xr = -2
  EXPECT_EQ(l(3, 0), 2 * 16 + 7);  // xr = 1 agrees
  EXPECT_EQ(l(4, 0), kInvalidQ4);  // xr = 2: differs by 25/16 > 1 px
  EXPECT_EQ(l(5, 0), kInvalidQ4);  // xr = 3 invalid
  Image<int16_t> l2(3, 1, 1, 8);   // 0.5 px rounds up to 1
  Image<int16_t> r2(3, 1, 1, 8);
  r2(1, 0) = kInvalidQ4;
  ref::LeftRightCheck(l2, r2, 0);
  EXPECT_EQ(l2(2, 0), kInvalidQ4);
  EXPECT_EQ(l2(1, 0), 8);
}

TEST(StereoStages, SpeckleRemovalDropsSmallRegionsOnly) {
  Image<int16_t> d(8, 8, 1, 160);
  for (int y = 2; y < 4; ++y)
    for (int x = 2; x < 4; ++x) d(x, y) = 800;  // 4-pixel island
  d(6, 6) = 160 + 33;                           // one pixel more than 2 px off
  d(0, 7) = 160 + 32;                           // within range: stays
  ref::RemoveSpeckles(d, 5, 2);
  EXPECT_EQ(d(2, 2), kInvalidQ4);
  EXPECT_EQ(d(6, 6), kInvalidQ4);
  EXPECT_EQ(d(0, 7), 160 + 32);
  EXPECT_EQ(d(0, 0), 160);
  Image<int16_t> e(8, 8, 1, 160);
  for (int x = 0; x < 4; ++x) e(x, 0) = 800;
  ref::RemoveSpeckles(e, 4, 2);  // exactly the window size: kept
  EXPECT_EQ(e(0, 0), 800);
}

TEST(StereoMatcherOptions, ValidateNamesFieldValueAndRule) {
  StereoMatcherOptions o;
  o.Validate();
  o.num_disparities = 70;
  try {
    o.Validate();
    FAIL() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("StereoMatcherOptions.num_disparities=70"),
              std::string::npos);
    EXPECT_NE(std::string(e.what()).find("multiple of 16"), std::string::npos);
  }
  o = {};
  o.p2 = o.p1;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o = {};
  o.paths = 2;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o = {};
  o.cost = MatchingCost::kNcc;
  o.ncc_window = 4;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  EXPECT_EQ(ParseMatchingCost("census5x5"), MatchingCost::kCensus5x5);
  EXPECT_THROW(ParseMatchingCost("sad"), InvalidArgument);
}

// Spans above 256 (the lander's innermost ring needs about 280 px at 1024 px): every multiple of
// 16 up to kMaxNumDisparities = 512 is accepted, the next one is refused with the rule, and the
// x16 maps bound min_disparity with the widest span ((|min| + D) * 16 < 32768).
TEST(StereoMatcherOptions, SpansUpTo512) {
  EXPECT_EQ(kMaxNumDisparities, 512);
  StereoMatcherOptions o;
  for (int nd : {272, 288, 320, 496, 512}) {
    o.num_disparities = nd;
    EXPECT_NO_THROW(o.Validate()) << nd;
  }
  for (int nd : {528, 1024, 300}) {
    o.num_disparities = nd;
    try {
      o.Validate();
      ADD_FAILURE() << nd << ": no throw";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(
          std::string(e.what()).find("StereoMatcherOptions.num_disparities=" + std::to_string(nd) +
                                     ": must be a multiple of 16 in [16, 512]"),
          std::string::npos)
          << e.what();
    }
  }
  o.num_disparities = 512;
  o.min_disparity = 1535;  // (1535 + 512) * 16 = 32752
  EXPECT_NO_THROW(o.Validate());
  o.min_disparity = -1536;
  EXPECT_THROW(o.Validate(), InvalidArgument);
}

TEST(StereoMatcher, RejectsBadInputs) {
  StereoMatcherOptions o;
  o.num_disparities = 32;
  auto m = StereoMatcher::Create(o, Backend::kCpuReference);
  Image<uint8_t> a(40, 10), b(41, 10), narrow(30, 10);
  Image<int16_t> d(40, 10), dn(30, 10);
  EXPECT_THROW(m->Compute(a, b, d), InvalidArgument);
  EXPECT_THROW(m->Compute(narrow, narrow, dn), InvalidArgument);  // range [0, 31] vs width 30
  EXPECT_THROW(m->Compute(Image<uint8_t>(), Image<uint8_t>(), Image<int16_t>()), InvalidArgument);
  EXPECT_EQ(DisparityQ4ToFloat(kInvalidDisparityQ4), std::numeric_limits<float>::infinity());
  EXPECT_EQ(DisparityQ4ToFloat(int16_t{-24}), -1.5f);
}

}  // namespace
}  // namespace terranav::stereo
