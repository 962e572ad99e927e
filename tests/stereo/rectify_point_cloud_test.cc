// Rectification and point clouds: a rig with rotation, distortion and different intrinsics sees a
// textured plane at Z = 5 m (images ray-cast through each distorted camera); after rectification
// the matcher's disparities reproject through Q onto that plane. Also: pass-through of an already
// rectified rig, Q against Z = f B / (d - doffs), range limit, the 3x3 opening, PLY, JSON.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>

#include "stereo_scenes.h"
#include "terranav/core/image_io.h"
#include "terranav/stereo/point_cloud.h"
#include "terranav/stereo/rectify.h"
#include "terranav/stereo/stereo_matcher.h"
#include "testing/data.h"

namespace terranav::stereo {
namespace {

constexpr double kPlaneZ = 5.0;

PinholeCamera Camera(double f, double cx, double cy, double k1) {
  PinholeCamera c;
  c.width = 320;
  c.height = 240;
  c.fx = f;
  c.fy = f * 1.002;
  c.cx = cx;
  c.cy = cy;
  c.distortion.k1 = k1;
  c.distortion.k2 = -0.01;
  return c;
}

StereoRig TestRig() {
  StereoRig rig;
  rig.left = Camera(300, 161.3, 118.2, -0.08);
  rig.right = Camera(303, 157.9, 121.0, -0.06);
  // The right camera 0.25 m to the right, slightly rotated.
  const Eigen::Matrix3d rot = (Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(-0.01, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(0.005, Eigen::Vector3d::UnitZ()))
                                  .toRotationMatrix();
  const Eigen::Vector3d centre_right_in_left(0.25, 0.004, -0.003);
  rig.right_from_left = Rigid3d(rot, -(rot * centre_right_in_left));
  return rig;
}

// Image of the plane Z = kPlaneZ (left frame) textured in metric coordinates.
Image<uint8_t> Render(const PinholeCamera& cam, const Rigid3d& cam_from_left) {
  const Rigid3d left_from_cam = cam_from_left.Inverse();
  Image<uint8_t> img(cam.width, cam.height);
  for (int y = 0; y < cam.height; ++y)
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d ray = left_from_cam.rotation() * cam.Unproject(Eigen::Vector2d(x, y));
      const Eigen::Vector3d origin = left_from_cam.translation();
      const double t = (kPlaneZ - origin.z()) / ray.z();
      const Eigen::Vector3d p = origin + t * ray;
      img(x, y) = scenes::Pixel(scenes::Texture(p.x() * 60.0, p.y() * 60.0, 5));
    }
  return img;
}

TEST(Rectify, DistortedRotatedRigReconstructsThePlane) {
  const StereoRig rig = TestRig();
  ASSERT_FALSE(IsRectified(rig));
  const Image<uint8_t> left = Render(rig.left, Rigid3d());
  const Image<uint8_t> right = Render(rig.right, rig.right_from_left);
  StereoRectifier rectifier(rig);
  EXPECT_FALSE(rectifier.passthrough());
  Image<uint8_t> lr, rr;
  rectifier.Rectify(left, right, lr, rr);
  const RectifiedRig& rr_rig = rectifier.rectified();
  EXPECT_NEAR(rr_rig.baseline_m, std::sqrt(0.25 * 0.25 + 0.004 * 0.004 + 0.003 * 0.003), 1e-9);

  StereoMatcherOptions o;
  o.num_disparities = 32;
  o.min_disparity = 0;
  const double expected_d =
      rr_rig.f_px * rr_rig.baseline_m / kPlaneZ + (rr_rig.cx_left_px - rr_rig.cx_right_px);
  ASSERT_GT(expected_d, 4);
  ASSERT_LT(expected_d, 28);
  auto m = StereoMatcher::Create(o, Backend::kCpu);
  Image<int16_t> d(lr.width(), lr.height());
  m->Compute(lr, rr, d);
  PointCloudOptions pco;
  const PointCloud cloud = DisparityToPointCloud(d, rr_rig, lr, pco);
  ASSERT_GT(cloud.points_m.size(), 0.5 * lr.width() * lr.height());
  std::vector<double> err;
  for (const auto& p : cloud.points_m) {
    const Eigen::Vector3d in_left = rr_rig.rectified_from_left.transpose() * p.cast<double>();
    err.push_back(std::abs(in_left.z() - kPlaneZ));
  }
  std::sort(err.begin(), err.end());
  // Depth per px of disparity here: Z^2 / (f B) ~ 0.33 m; sub-pixel matching gets well under it.
  const double median = err[err.size() / 2], p95 = err[err.size() * 95 / 100];
  std::printf("plane at %.1f m: %zu points, median |dz| %.4f m, 95%% %.4f m\n", kPlaneZ,
              cloud.points_m.size(), median, p95);
  EXPECT_LT(median, 0.05);
  EXPECT_LT(p95, 0.15);
}

TEST(Rectify, AlreadyRectifiedRigPassesThroughAndQMatchesDepthFormula) {
  StereoRig rig;
  rig.left = Camera(994.978, 311.193, 254.877, 0.0);
  rig.left.fy = rig.left.fx;
  rig.left.distortion = {};
  rig.right = rig.left;
  rig.right.cx = 311.193 + 31.086;  // the motorcycle's doffs
  rig.right_from_left = Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.193001, 0, 0));
  ASSERT_TRUE(IsRectified(rig));
  StereoRectifier r(rig);
  EXPECT_TRUE(r.passthrough());
  Image<uint8_t> a(320, 240, 1, 7), b(320, 240, 1, 9), ao, bo;
  r.Rectify(a, b, ao, bo);
  EXPECT_EQ(ao(5, 5), 7);
  EXPECT_EQ(bo(5, 5), 9);
  // Z = B f / (d + doffs) (Middlebury 2014 README) through Q.
  const RectifiedRig& q = r.rectified();
  const double d = 120.0;
  const Eigen::Vector4d p = q.Q * Eigen::Vector4d(100, 50, d, 1);
  EXPECT_NEAR(p.z() / p.w(), 0.193001 * 994.978 / (d + 31.086), 1e-9);
  EXPECT_NEAR(p.x() / p.w(), (100 - 311.193) * (p.z() / p.w()) / 994.978, 1e-9);
  // JSON round trip.
  const RectifiedRig back = RectifiedRig::FromJsonText(q.ToJson(), "test");
  EXPECT_NEAR((back.Q - q.Q).norm(), 0.0, 1e-12);
  EXPECT_THROW(RectifiedRig::FromJsonText("{\"width\": 3}", "x.json"), IoError);
  // A rig of another size than the images.
  Image<uint8_t> big(640, 480);
  EXPECT_THROW(r.Rectify(big, big, ao, bo), InvalidArgument);
}

TEST(PointCloud, RangeLimitOpeningAndPly) {
  RectifiedRig rig;
  rig.width = 40;
  rig.height = 30;
  rig.f_px = 100;
  rig.cx_left_px = rig.cx_right_px = 20;
  rig.cy_px = 15;
  rig.baseline_m = 0.3;
  rig.UpdateQ();
  Image<int16_t> d(40, 30, 1, 16 * 10);           // Z = 100 * 0.3 / 10 = 3 m
  for (int x = 0; x < 10; ++x) d(x, 5) = 16 * 1;  // Z = 30 m row... then at the range limit
  d(30, 20) = kInvalidDisparityQ4;
  d(31, 20) = 16 * 2;  // an isolated point in a hole gets removed by the opening only if alone
  Image<int16_t> lone(40, 30, 1, kInvalidDisparityQ4);
  lone(10, 10) = 160;
  MorphologicalOpen3x3(lone);
  EXPECT_EQ(lone(10, 10), kInvalidDisparityQ4);
  PointCloudOptions o;
  o.max_range_m = 10;
  o.morphological_filter = false;
  const PointCloud c = DisparityToPointCloud(d, rig, {}, o);
  EXPECT_EQ(c.points_m.size(),
            40u * 30u - 10u - 1u - 1u);  // the 30 m row, the hole, the 15 m point
  for (const auto& p : c.points_m) EXPECT_NEAR(p.z(), 3.0f, 1e-5f);
  o.max_range_m = -1;
  EXPECT_THROW(DisparityToPointCloud(d, rig, {}, o), InvalidArgument);
  const std::string path = ::terranav::testing::TempDir() + "/c.ply";
  WritePly(path, c);
  const std::string bytes = ReadFileToString(path);
  EXPECT_EQ(bytes.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  EXPECT_NE(bytes.find("element vertex " + std::to_string(c.points_m.size())), std::string::npos);
  EXPECT_EQ(bytes.size() - (bytes.find("end_header\n") + 11), c.points_m.size() * 15);
}

}  // namespace
}  // namespace terranav::stereo
