#include "terranav/core/json_io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "terranav/core/image_io.h"
#include "testing/data.h"

namespace terranav {
namespace {

const char* kRig = R"({
  "left":  {"width": 640, "height": 480, "fx": 500.5, "fy": 501, "cx": 319.5, "cy": 239.5,
            "distortion": {"k1": -0.1, "k2": 0.01}},
  "right": {"width": 640, "height": 480, "fx": 500.5, "fy": 501, "cx": 321, "cy": 240},
  "right_from_left": {"rotation_wxyz": [1, 0, 0, 0], "translation_m": [-0.3, 0, 0]}
})";

std::string ErrorOf(const std::string& text) {
  try {
    RigFromJsonText(text, "rig.json");
  } catch (const IoError& e) {
    return e.what();
  }
  return "";
}

TEST(JsonIo, ReadsRig) {
  const StereoRig rig = RigFromJsonText(kRig, "rig.json");
  EXPECT_EQ(rig.left.width, 640);
  EXPECT_DOUBLE_EQ(rig.left.distortion.k1, -0.1);
  EXPECT_DOUBLE_EQ(rig.left.distortion.p1, 0.0);
  EXPECT_DOUBLE_EQ(rig.right.cx, 321);
  EXPECT_DOUBLE_EQ(rig.BaselineM(), 0.3);
}

TEST(JsonIo, RigRoundTripThroughFile) {
  StereoRig rig = RigFromJsonText(kRig, "rig.json");
  rig.right_from_left =
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY())),
              Eigen::Vector3d(-0.5, 0.001, 0.002));
  const std::string path = testing::TempDir() + "/rig.json";
  WriteRigJson(path, rig);
  const StereoRig back = ReadRigJson(path);
  EXPECT_DOUBLE_EQ(back.left.fx, rig.left.fx);
  EXPECT_LT((back.right_from_left.translation() - rig.right_from_left.translation()).norm(), 1e-15);
  EXPECT_LT(back.right_from_left.rotation().angularDistance(rig.right_from_left.rotation()), 1e-12);
  const std::string cam_path = testing::TempDir() + "/cam.json";
  WriteCameraJson(cam_path, rig.right);
  EXPECT_DOUBLE_EQ(ReadCameraJson(cam_path).cx, rig.right.cx);
}

TEST(JsonIo, ErrorsNameFileFieldAndValue) {
  EXPECT_NE(ErrorOf("{").find("rig.json: malformed JSON"), std::string::npos);
  std::string e = ErrorOf(R"({"left": {"width": 640}})");
  EXPECT_NE(e.find("missing field 'left.height'"), std::string::npos) << e;
  e = ErrorOf(std::string(kRig).replace(std::string(kRig).find("500.5"), 5, "\"abc\""));
  EXPECT_NE(e.find("field 'left.fx' = \"abc\": expected a number"), std::string::npos) << e;
  e = ErrorOf(std::string(kRig).replace(std::string(kRig).find("640"), 3, "-640"));
  EXPECT_NE(e.find("field 'left.width' = -640"), std::string::npos) << e;
  e = ErrorOf(
      std::string(kRig).replace(std::string(kRig).find("[1, 0, 0, 0]"), 12, "[2, 0, 0, 0]"));
  EXPECT_NE(e.find("rotation_wxyz' has norm 2"), std::string::npos) << e;
  e = ErrorOf(std::string(kRig).replace(std::string(kRig).find("[-0.3, 0, 0]"), 12, "[-0.3, 0]"));
  EXPECT_NE(e.find("translation_m' = [-0.3,0]: expected an array of 3"), std::string::npos) << e;
  // JSON has no NaN literal; a NaN in a file is a syntax error that names the file.
  EXPECT_NE(ErrorOf(std::string(kRig).replace(std::string(kRig).find("319.5"), 5, "NaN"))
                .find("malformed JSON"),
            std::string::npos);
}

TEST(JsonIo, MissingFileIsIoError) {
  try {
    ReadRigJson("/nonexistent/rig.json");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.json: no such file"), std::string::npos);
  }
}

TEST(JsonIo, CameraRoundTrip) {
  const StereoRig rig = RigFromJsonText(kRig, "rig.json");
  const PinholeCamera back = CameraFromJsonText(CameraToJsonText(rig.left), "cam.json");
  EXPECT_DOUBLE_EQ(back.fy, rig.left.fy);
  EXPECT_DOUBLE_EQ(back.distortion.k2, rig.left.distortion.k2);
  EXPECT_THROW(CameraFromJsonText(
                   R"({"width": 1, "height": 1, "fx": 0, "fy": 1, "cx": 0, "cy": 0})", "c.json"),
               IoError);
}

}  // namespace
}  // namespace terranav
