#include "terranav/core/camera.h"

#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <random>

#include "testing/tolerances.h"

namespace terranav {
namespace {

PinholeCamera TestCamera() {
  PinholeCamera c;
  c.width = 1388;
  c.height = 1038;
  c.fx = 1050.5;
  c.fy = 1049.0;
  c.cx = 690.2;
  c.cy = 515.7;
  c.distortion = {-0.21, 0.05, 0.0012, -0.0007, 0.01};
  return c;
}

// Oracle: OpenCV's projectPoints implements the same Brown-Conrady model.
TEST(PinholeCamera, ProjectMatchesOpenCv) {
  const PinholeCamera cam = TestCamera();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.6, 0.6), z(1.0, 30.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) {
    const double zz = z(rng);
    pts.emplace_back(u(rng) * zz, u(rng) * zz, zz);
  }
  cv::Mat k = (cv::Mat_<double>(3, 3) << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1);
  const auto d = cam.distortion.AsOpenCv();
  cv::Mat dist = (cv::Mat_<double>(1, 5) << d[0], d[1], d[2], d[3], d[4]);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, expected);
  for (size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector2d p = cam.Project({pts[i].x, pts[i].y, pts[i].z});
    EXPECT_NEAR(p.x(), expected[i].x, 1e-9);
    EXPECT_NEAR(p.y(), expected[i].y, 1e-9);
  }
}

TEST(PinholeCamera, UnprojectInvertsProject) {
  const PinholeCamera cam = TestCamera();
  for (int y = 0; y < cam.height; y += 97) {
    for (int x = 0; x < cam.width; x += 89) {
      const Eigen::Vector3d ray = cam.Unproject({x, y});
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      const Eigen::Vector2d back = cam.Project(ray * 7.0);
      EXPECT_NEAR(back.x(), x, testing::kDistortionRoundTripPx);
      EXPECT_NEAR(back.y(), y, testing::kDistortionRoundTripPx);
    }
  }
}

TEST(PinholeCamera, FieldOfViewRoundTrip) {
  const double fov = 23.0 * M_PI / 180.0;
  const PinholeCamera cam = PinholeCamera::FromFov(1024, 1024, fov);
  EXPECT_NEAR(cam.HorizontalFovRad(), fov, 1e-12);
  EXPECT_NEAR(cam.VerticalFovRad(), fov, 1e-12);
  EXPECT_DOUBLE_EQ(cam.cx, 511.5);
  EXPECT_THROW(PinholeCamera::FromFov(10, 10, 4.0), InvalidArgument);
}

TEST(PinholeCamera, ValidateNamesField) {
  PinholeCamera cam = TestCamera();
  cam.fy = -1;
  try {
    cam.Validate("left");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("left.fy=-1"), std::string::npos) << e.what();
  }
  cam = TestCamera();
  cam.distortion.k2 = std::nan("");
  EXPECT_THROW(cam.Validate(), InvalidArgument);
}

TEST(Rigid3d, ComposeAndInverse) {
  const Rigid3d world_from_rover(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())),
      Eigen::Vector3d(10, -4, 2));
  const Rigid3d rover_from_camera(
      Eigen::Quaterniond(Eigen::AngleAxisd(-1.1, Eigen::Vector3d::UnitZ())),
      Eigen::Vector3d(0.2, 0, 1.5));
  const Rigid3d world_from_camera = world_from_rover * rover_from_camera;
  const Eigen::Vector3d p_camera(1, 2, 3);
  const Eigen::Vector3d expected = world_from_rover * (rover_from_camera * p_camera);
  EXPECT_LT((world_from_camera * p_camera - expected).norm(), testing::kRigidRoundTripM);
  const Rigid3d identity = world_from_camera * world_from_camera.Inverse();
  EXPECT_LT(identity.translation().norm(), testing::kRigidRoundTripM);
  EXPECT_NEAR(std::abs(identity.rotation().w()), 1.0, 1e-12);
  // Matrix form agrees with the quaternion form.
  const Eigen::Vector4d h = world_from_camera.ToMatrix4() * Eigen::Vector4d(1, 2, 3, 1);
  EXPECT_LT((h.head<3>() - expected).norm(), 1e-12);
}

TEST(StereoRig, ValidateAndBaseline) {
  StereoRig rig;
  rig.left = rig.right = TestCamera();
  rig.right_from_left = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.3, 0, 0));
  EXPECT_NO_THROW(rig.Validate());
  EXPECT_DOUBLE_EQ(rig.BaselineM(), 0.3);
  rig.right_from_left = Rigid3d();
  EXPECT_THROW(rig.Validate(), InvalidArgument);
}

}  // namespace
}  // namespace terranav

namespace terranav {
namespace {

// Decoded values that pass "finite and > 0" but mean nothing (fx = 1e20, 1e-300; cx = 1e9; k1 =
// 1e6 or 1e300) are refused by name, value and rule; real lenses pass.
TEST(CameraValidate, RefusesAbsurdValuesAndKeepsRealLenses) {
  PinholeCamera c;
  c.width = 1388;
  c.height = 1038;
  c.fx = c.fy = 1050;
  c.cx = 690;
  c.cy = 515;
  c.distortion = {-0.21, 0.05, 0.0012, -0.0007, 0.01};  // README's example camera
  EXPECT_NO_THROW(c.Validate("cam"));
  PinholeCamera wide = c;  // a 150-degree lens, mild barrel distortion
  wide.fx = wide.fy = 186;
  wide.distortion = {-0.05, 0.002, 0, 0, 0};
  EXPECT_NO_THROW(wide.Validate("cam"));
  auto refused = [](PinholeCamera bad, const std::string& field) {
    try {
      bad.Validate("cam");
      ADD_FAILURE() << "accepted " << field;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("cam." + field), std::string::npos) << e.what();
    }
  };
  for (double f : {1e20, 1e308, 1e-300, 1.0}) {
    PinholeCamera b = c;
    b.fx = f;
    refused(b, "fx");
  }
  PinholeCamera b = c;
  b.cx = 1e9;
  refused(b, "cx");
  b = c;
  b.cy = -2000;
  refused(b, "cy");
  for (double k : {1e6, 1e300, -5.0}) {
    b = c;
    b.distortion.k1 = k;
    refused(b, "distortion");
  }
  b = c;
  b.distortion.p2 = 0.5;
  refused(b, "distortion.p2");
  b = c;
  b.width = 100000;
  refused(b, "width");
}

}  // namespace
}  // namespace terranav
