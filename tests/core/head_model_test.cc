// The pan-tilt head model (terranav/core/dataset.h): SiteFromHead's formula on constructed axes,
// and the head-model JSON reader, which is the manifest's head parser (the simulator's true poses
// are checked against SiteFromHead in tests/site/lander_dem_test.cc).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "testing/data.h"
#include "testing/expect.h"

namespace terranav {
namespace {

// A head like the simulator's nominal one: two cameras 0.5 m apart, toed in by 1.5 degrees.
DatasetPanTiltHead SimLikeHead() {
  DatasetPanTiltHead h;
  h.mast_height_m = 1.5;
  h.pan_axis.direction = Eigen::Vector3d(0, 0, -1);
  h.tilt_axis.direction = Eigen::Vector3d(1, 0, 0);
  h.tilt_axis.point_m = Eigen::Vector3d(0.01, -0.02, 0.003);
  auto camera = [](double x_m, double yaw_rad) {
    const Eigen::Vector3d z(std::sin(yaw_rad), std::cos(yaw_rad), 0);
    const Eigen::Vector3d x(std::cos(yaw_rad), -std::sin(yaw_rad), 0);
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    return Rigid3d(r, Eigen::Vector3d(x_m, 0.1, 0.15));
  };
  const double toe_rad = 1.5 * M_PI / 180;
  h.head_from_left_camera = camera(-0.25, toe_rad);
  h.head_from_right_camera = camera(0.25, -toe_rad);
  h.rig.left = h.rig.right = PinholeCamera::FromFov(256, 256, 23 * M_PI / 180);
  h.rig.right_from_left = h.head_from_right_camera.Inverse() * h.head_from_left_camera;
  return h;
}

TEST(HeadModel, SiteFromHeadRotatesAboutTheAxisLines) {
  DatasetPanTiltHead h = SimLikeHead();
  // pan = tilt = 0: the mast translation alone.
  const Rigid3d zero = SiteFromHead(h, 0, 0);
  EXPECT_LT((zero.translation() - Eigen::Vector3d(0, 0, 1.5)).norm(), 1e-15);
  EXPECT_LT(zero.rotation().angularDistance(Eigen::Quaterniond::Identity()), 1e-15);
  // Pan 90 degrees about (0, 0, -1): clockwise from north, the head's y (north) turns east.
  const Rigid3d pan = SiteFromHead(h, M_PI / 2, 0);
  EXPECT_LT((pan.RotationMatrix() * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitX()).norm(),
            1e-15);
  // Tilt about a line through point_m: that point stays where it is (raised by the mast).
  const Rigid3d tilt = SiteFromHead(h, 0, 0.3);
  EXPECT_LT(
      (tilt * h.tilt_axis.point_m - (h.tilt_axis.point_m + Eigen::Vector3d(0, 0, 1.5))).norm(),
      1e-15);
  // A point off the axis moves: the model is not a rotation about the origin.
  EXPECT_GT((tilt * Eigen::Vector3d::Zero() - Eigen::Vector3d(0, 0, 1.5)).norm(), 1e-3);
  // Composition order: pan applied after tilt (site_from_mast * R(pan) * R(tilt)).
  const Rigid3d both = SiteFromHead(h, 0.7, -0.4);
  const Eigen::Matrix3d expected =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(0, 0, -1)).toRotationMatrix() *
      Eigen::AngleAxisd(-0.4, Eigen::Vector3d(1, 0, 0)).toRotationMatrix();
  EXPECT_LT((both.RotationMatrix() - expected).norm(), 1e-14);
}

TEST(HeadModel, JsonRoundTripGivesTheSameHead) {
  const DatasetPanTiltHead h = SimLikeHead();
  const std::string path = testing::TempDir() + "/head.json";
  WriteHeadModelJson(path, h);
  const DatasetPanTiltHead back = ReadHeadModelJson(path);
  EXPECT_EQ(back.mast_height_m, h.mast_height_m);
  EXPECT_EQ(back.tilt_axis.point_m, h.tilt_axis.point_m);
  EXPECT_EQ(back.pan_axis.direction, h.pan_axis.direction);
  EXPECT_LT(
      back.head_from_left_camera.rotation().angularDistance(h.head_from_left_camera.rotation()),
      1e-15);
  EXPECT_EQ(back.head_from_right_camera.translation(), h.head_from_right_camera.translation());
  EXPECT_EQ(back.rig.left.fx, h.rig.left.fx);
  for (double pan : {0.0, 1.0, 4.0}) {
    const Rigid3d a = SiteFromHead(h, pan, -0.6) * h.head_from_left_camera;
    const Rigid3d b = SiteFromHead(back, pan, -0.6) * back.head_from_left_camera;
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-15);
  }
  // The file is the manifest's head object: a manifest reader sees the same keys.
  const nlohmann::json j = nlohmann::json::parse(HeadModelToJsonText(h));
  for (const char* key : {"mast_height_m", "pan_axis", "tilt_axis", "head_from_left_camera",
                          "head_from_right_camera", "rig"})
    EXPECT_TRUE(j.contains(key)) << key;
}

// The message of reading `text` as a head-model file, which must be an IoError.
std::string HeadError(const std::string& text) {
  try {
    HeadModelFromJsonText(text, "head.json");
  } catch (const IoError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no IoError for " << text;
  return "";
}

TEST(HeadModel, FaultsNameFileFieldAndValue) {
  const nlohmann::json good = nlohmann::json::parse(HeadModelToJsonText(SimLikeHead()));
  ASSERT_NO_THROW(HeadModelFromJsonText(good.dump(), "head.json"));
  {  // zero baseline: both cameras in one place
    nlohmann::json j = good;
    j["rig"]["right_from_left"]["translation_m"] = {0, 0, 0};
    const std::string e = HeadError(j.dump());
    EXPECT_CONTAINS(e, "head.json");
    EXPECT_CONTAINS(e, "right_from_left.translation_m");
    EXPECT_CONTAINS(e, "baseline must be > 0");
  }
  {
    nlohmann::json j = good;
    j["pan_axis"]["direction"] = {0, 0, -2};
    const std::string e = HeadError(j.dump());
    EXPECT_CONTAINS(e, "head.json: field 'pan_axis.direction' = [0,0,-2]");
    EXPECT_CONTAINS(e, "unit vector");
  }
  {
    nlohmann::json j = good;
    j["head_from_left_camera"]["rotation_wxyz"] = {1, 0.5, 0, 0};
    const std::string e = HeadError(j.dump());
    EXPECT_CONTAINS(e, "head.json: field 'head_from_left_camera.rotation_wxyz' = [1,0.5,0,0]");
    EXPECT_CONTAINS(e, "unit quaternion");
  }
  {  // the right camera's mounting disagrees with the rig's right_from_left
    nlohmann::json j = good;
    j["head_from_right_camera"]["translation_m"][0] = 0.3;
    const std::string e = HeadError(j.dump());
    EXPECT_CONTAINS(e, "head.json: field 'head_from_right_camera'");
    EXPECT_CONTAINS(e, "differs from rig.right_from_left");
  }
  {
    nlohmann::json j = good;
    j.erase("tilt_axis");
    EXPECT_CONTAINS(HeadError(j.dump()), "head.json: missing field 'tilt_axis'");
  }
  {
    nlohmann::json j = good;
    j["mast_height_m"] = "high";
    EXPECT_CONTAINS(HeadError(j.dump()), "field 'mast_height_m' = \"high\": expected a number");
  }
  EXPECT_CONTAINS(HeadError("[1, 2]"), "expected an object");
  EXPECT_CONTAINS(HeadError("{\"mast_height_m\": 1e400}"), "head.json");
  // A manifest's head goes through the same checks, named under 'head.'.
  EXPECT_THROW(ReadHeadModelJson(testing::TempDir() + "/missing.json"), IoError);
}

}  // namespace
}  // namespace terranav
