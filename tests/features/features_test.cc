// Corners and epipolar NCC matching on synthetic images with known correspondences: a textured
// image and its copy moved by a sub-pixel shift (a rectified rig seeing a fronto-parallel plane)
// or warped by the homography of a small rotation of the right camera (a perturbed rig seeing a
// far plane). Every match must land on the known map; the bucket grid spreads the corners.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "terranav/core/opencv.h"
#include "terranav/features/corners.h"
#include "terranav/features/epipolar_match.h"
#include "testing/tolerances.h"

namespace terranav::features {
namespace {

// Random overlapping rectangles of random grey levels, slightly blurred: true corners (rock
// edges on terrain are such junctions), whose sub-pixel positions are well defined, and enough
// repetition of similar junctions that NCC alone would pick wrong partners along a long segment.
cv::Mat Texture(int size, uint64_t seed) {
  cv::Mat img(size, size, CV_8U, cv::Scalar(128));
  cv::RNG rng(seed);
  for (int i = 0; i < size * size / 15; ++i) {
    const int x = rng.uniform(-10, size), y = rng.uniform(-10, size);
    const int w = rng.uniform(3, 16), h = rng.uniform(3, 16);
    cv::rectangle(img, cv::Rect(x, y, w, h), cv::Scalar(rng.uniform(0, 256)), cv::FILLED);
  }
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  return img;
}

StereoRig Rig(int size, double baseline_m) {
  StereoRig rig;
  rig.left = PinholeCamera::FromFov(size, size, 23.0 * M_PI / 180);
  rig.right = rig.left;
  rig.right_from_left = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-baseline_m, 0, 0));
  return rig;
}

struct WarpMatches {
  size_t matches = 0, on_map = 0;  // on_map: within kMatchOnMapPx of the known map
};
// Matches of `left` with `right` = left warped by h (a 3x3 homography on pixels), scored
// against the known map.
WarpMatches MatchAgainstWarp(const cv::Mat& left, const cv::Matx33d& h, const StereoRig& rig,
                             const EpipolarMatchOptions& mo = {}) {
  cv::Mat right;
  cv::warpPerspective(left, right, h, left.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  const ImageView<const uint8_t> lv = FromCvMat<const uint8_t>(left);
  const ImageView<const uint8_t> rv = FromCvMat<const uint8_t>(right);
  const auto lc = DetectHarrisCorners(lv);
  const auto rc = DetectHarrisCorners(rv);
  const std::vector<Correspondence> m = MatchEpipolarNcc(lv, rv, lc, rc, rig, mo);
  WarpMatches out;
  out.matches = m.size();
  for (const Correspondence& c : m) {
    const cv::Vec3d p = h * cv::Vec3d(c.left_px.x(), c.left_px.y(), 1);
    out.on_map +=
        (Eigen::Vector2d(p[0] / p[2], p[1] / p[2]) - c.right_px).norm() <= testing::kMatchOnMapPx;
  }
  return out;
}

TEST(HarrisCorners, SpreadOverEveryBucketAtSubPixelAccuracy) {
  const cv::Mat img = Texture(320, 1);
  CornerOptions o;
  const auto corners = DetectHarrisCorners(FromCvMat<const uint8_t>(img), o);
  ASSERT_GT(corners.size(), 500u);
  EXPECT_LE(static_cast<int>(corners.size()), o.max_corners);
  for (const Eigen::Vector2d& c : corners) {
    EXPECT_GE(c.x(), o.border_px);
    EXPECT_LE(c.x(), 320 - 1 - o.border_px);
  }
  // The spread: with the left half's contrast cut to a tenth (a shadowed or dim part of a
  // terrain image), one global threshold (a single bucket) leaves it almost empty; the grid
  // gives it about its share of the corners.
  cv::Mat dim = img.clone();
  dim(cv::Rect(0, 0, 160, 320)).convertTo(dim(cv::Rect(0, 0, 160, 320)), CV_8U, 0.1, 115);
  auto left_share = [&](const CornerOptions& co) {
    const auto c = DetectHarrisCorners(FromCvMat<const uint8_t>(dim), co);
    const auto n = std::count_if(c.begin(), c.end(), [](const auto& p) { return p.x() < 160; });
    return static_cast<double>(n) / std::max<size_t>(1, c.size());
  };
  CornerOptions global = o;
  global.grid_cols = global.grid_rows = 1;
  EXPECT_LT(left_share(global), 0.1);
  EXPECT_GT(left_share(o), 0.4);
  // Sub-pixel: the corners of an image shifted by (3.3, -1.6) px are the shifted corners.
  cv::Mat shifted;
  const cv::Matx23d a(1, 0, 3.3, 0, 1, -1.6);
  cv::warpAffine(img, shifted, a, img.size(), cv::INTER_CUBIC, cv::BORDER_REFLECT);
  const auto moved = DetectHarrisCorners(FromCvMat<const uint8_t>(shifted), o);
  std::vector<double> err;
  for (const Eigen::Vector2d& c : corners) {
    const Eigen::Vector2d want = c + Eigen::Vector2d(3.3, -1.6);
    double best = 1e9;
    for (const Eigen::Vector2d& m : moved) best = std::min(best, (m - want).norm());
    if (best < 1.0) err.push_back(best);
  }
  ASSERT_GT(err.size(), corners.size() / 2);
  std::sort(err.begin(), err.end());
  EXPECT_LE(err[err.size() / 2], testing::kCornerShiftMedianPx);
}

TEST(EpipolarNcc, ShiftedCopyMatchesOnTheKnownMap) {
  const cv::Mat img = Texture(320, 2);
  const StereoRig rig = Rig(320, 0.5);
  // A plane at 20 m: disparity f B / Z; the right camera also 0.3 px lower (a small rig error).
  const double d = rig.left.fx * 0.5 / 20;
  const WarpMatches m = MatchAgainstWarp(img, cv::Matx33d(1, 0, -d, 0, 1, 0.3, 0, 0, 1), rig);
  EXPECT_GT(m.matches, 400u);
  EXPECT_GE(m.on_map, testing::kMatchOnMapShare * m.matches);
}

TEST(EpipolarNcc, RotatedRightCameraWithinTheBand) {
  const cv::Mat img = Texture(320, 3);
  const StereoRig rig = Rig(320, 0.5);
  // The right camera turned by 0.8 deg about (1, 1, 0.3) (below the supported 1 deg) seeing a
  // far plane: H = K R K^-1.
  const Eigen::Matrix3d k = rig.left.K();
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(0.8 * M_PI / 180, Eigen::Vector3d(1, 1, 0.3).normalized())
          .toRotationMatrix();
  const Eigen::Matrix3d h = k * r * k.inverse();
  cv::Matx33d hc;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hc(i, j) = h(i, j);
  const WarpMatches m = MatchAgainstWarp(img, hc, rig);
  EXPECT_GT(m.matches, 300u);
  EXPECT_GE(m.on_map, testing::kMatchOnMapShare * m.matches);
  // A 3 deg rotation about x (41 px across the epipolar lines) lies outside a band that
  // supports 1 deg (24 px): the true partners are never searched; what NCC accepts is wrong.
  const Eigen::Matrix3d r3 =
      Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d h3 = k * r3 * k.inverse();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) hc(i, j) = h3(i, j);
  EXPECT_EQ(MatchAgainstWarp(img, hc, rig).on_map, 0u);
}

TEST(EpipolarNcc, BandFormulaAndBadOptions) {
  const StereoRig rig = Rig(384, 0.5);
  EpipolarMatchOptions o;
  const double f = rig.right.fx;
  EXPECT_NEAR(EpipolarBandHalfWidthPx(rig, o), 2 + f * std::tan(M_PI / 180) + f * 0.01 / 1.0, 1e-9);
  o.window_px = 10;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  CornerOptions c;
  c.quality_level = 0;
  EXPECT_THROW(c.Validate(), InvalidArgument);
  // An image smaller than its border gives no corners, not an error.
  Image<uint8_t> tiny(16, 16);
  EXPECT_TRUE(DetectHarrisCorners(tiny.view()).empty());
}

}  // namespace
}  // namespace terranav::features
