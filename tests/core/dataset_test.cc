// The dataset manifest reader (README "Simulated datasets"): a hand-written traverse manifest
// reads back; each kind of fault names the file, the field and the value.
#include "terranav/core/dataset.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>

#include "terranav/core/error.h"
#include "testing/data.h"

namespace terranav {
namespace {

const char* kRig =
    R"({"left": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
        "right": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
        "right_from_left": {"rotation_wxyz": [1, 0, 0, 0], "translation_m": [-0.3, 0, 0]}})";
const char* kPose = R"({"rotation_wxyz": [1, 0, 0, 0], "translation_m": [1, 2, 0]})";

std::string Traverse(const std::string& heading = "90",
                     const std::string& image = "frames/f0000_left.png") {
  return std::string(
             R"({"format": "terranav-sim-dataset", "schema_version": 2, "scenario": "traverse",
    "site_frame": {"definition": "x east, y north, z up, metres", "crs_wkt": "", "body_radius_m": 3389500},
    "rig": )") +
         kRig + R"(, "rover_from_left_camera": )" + kPose + R"(,
    "chassis": {"wheelbase_m": 0.8, "track_m": 0.7}, "frame_rate_hz": 2,
    "start_pose": {"site_from_rover": )" +
         kPose + R"(},
    "frames": [{"index": 0, "time_s": 0, "left": {"image": ")" +
         image + R"("},
                "right": {"image": "frames/f0000_right.png"},
                "odometry": {"x_m": 1, "y_m": 2, "heading_deg": )" +
         heading + R"(},
                "gravity_direction_rover": [0, 0, -1]}]})";
}

std::string MakeDataset(const std::string& manifest) {
  const std::string dir = testing::TempDir();
  std::filesystem::create_directories(dir + "/frames");
  for (const char* f : {"frames/f0000_left.png", "frames/f0000_right.png"})
    std::ofstream(dir + "/" + f) << "x";
  std::ofstream(dir + "/manifest.json") << manifest;
  return dir;
}

std::string ErrorOf(const std::string& manifest) {
  try {
    ReadDatasetManifest(MakeDataset(manifest));
  } catch (const IoError& e) {
    return e.what();
  }
  return "no error";
}

TEST(DatasetManifest, ReadsATraverse) {
  const std::string dir = MakeDataset(Traverse());
  const DatasetManifest m = ReadDatasetManifest(dir);
  EXPECT_EQ(m.scenario, "traverse");
  EXPECT_EQ(m.schema_version, 2);  // the previous version is still read, without the odometry model
  EXPECT_FALSE(m.odometry_model.has_odometry_model);
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_EQ(m.frames[0].left_image, dir + "/frames/f0000_left.png");
  EXPECT_NEAR(m.frames[0].odometry.heading_rad, M_PI / 2, 1e-15);  // east
  EXPECT_EQ(m.rig.left.width, 64);
  EXPECT_DOUBLE_EQ(m.site_from_rover_start.translation().y(), 2);
  EXPECT_EQ(ReadDatasetManifest(dir + "/manifest.json").frames.size(), 1u);
}

TEST(DatasetManifest, ErrorsNameFileFieldAndValue) {
  std::string e = ErrorOf(Traverse("\"east\""));
  EXPECT_NE(
      e.find("manifest.json: field 'frames[0].odometry.heading_deg' = \"east\": expected a number"),
      std::string::npos)
      << e;
  e = ErrorOf(Traverse("400"));
  EXPECT_NE(e.find("'frames[0].odometry.heading_deg' = 400: must be in [0, 360)"),
            std::string::npos)
      << e;
  e = ErrorOf(Traverse("90", "frames/missing.png"));
  EXPECT_NE(e.find("'frames[0].left.image' = \"frames/missing.png\": no such file"),
            std::string::npos)
      << e;
  std::string m = Traverse();
  m.replace(m.find("\"schema_version\": 2"), 19, "\"schema_version\": 1");
  e = ErrorOf(m);
  EXPECT_NE(e.find("field 'schema_version' = 1: this reader reads schema_version 2"),
            std::string::npos)
      << e;
  m = Traverse();
  m.replace(m.find("\"frame_rate_hz\": 2"), 18, "\"frame_rate_hz\": 0");
  e = ErrorOf(m);
  EXPECT_NE(e.find("field 'frame_rate_hz' = 0: must be > 0"), std::string::npos) << e;
  m = Traverse();
  m.replace(m.find("\"chassis\""), 9, "\"chassis_\"");
  e = ErrorOf(m);
  EXPECT_NE(e.find("missing field 'chassis'"), std::string::npos) << e;
  e = ErrorOf("{\"format\": ");
  EXPECT_NE(e.find("malformed JSON"), std::string::npos) << e;
  e = ErrorOf(Traverse().replace(Traverse().find("[1, 0, 0, 0]"), 12, "[2, 0, 0, 0]"));
  EXPECT_NE(e.find("manifest.json (field 'rig'): field 'right_from_left.rotation_wxyz' has norm 2"),
            std::string::npos)
      << e;
  EXPECT_THROW(ReadDatasetManifest(testing::TempDir()), IoError);  // no manifest.json
}

// Schema version 3: the traverse's odometry model (the rover's specification), the gyro's heading
// and the wheels' distance per frame, each checked and named when wrong.
std::string TraverseV3(const std::string& model_slip_mean = "0.05",
                       const std::string& wheel_distance = "0") {
  std::string m = Traverse();
  m.replace(m.find("\"schema_version\": 2"), 19, "\"schema_version\": 3");
  m.replace(m.find("\"frame_rate_hz\": 2"), 18,
            "\"frame_rate_hz\": 2, \"odometry_model\": {\"slip_mean\": " + model_slip_mean +
                ", \"slip_sigma\": 0.03, \"slip_slope_gain_per_deg\": 0.01, "
                "\"gyro_bias_deg_per_s\": 0.01, \"gyro_noise_deg_per_sqrt_s\": 0.005, "
                "\"gravity_noise_deg\": 0.05}");
  m.replace(m.find("\"gravity_direction_rover\""), 25,
            "\"gyro_heading_deg\": 45, \"wheel_distance_m\": " + wheel_distance +
                ", \"gravity_direction_rover\"");
  return m;
}

TEST(DatasetManifest, ReadsAVersion3TraverseWithItsOdometryModel) {
  const DatasetManifest m = ReadDatasetManifest(MakeDataset(TraverseV3()));
  EXPECT_EQ(m.schema_version, 3);
  ASSERT_TRUE(m.odometry_model.has_odometry_model);
  EXPECT_EQ(m.odometry_model.slip_mean, 0.05);
  EXPECT_EQ(m.odometry_model.slip_slope_gain_per_deg, 0.01);
  EXPECT_NEAR(m.odometry_model.gyro_bias_rad_per_s, 0.01 * M_PI / 180, 1e-18);
  EXPECT_NEAR(m.odometry_model.gyro_noise_rad_per_sqrt_s, 0.005 * M_PI / 180, 1e-18);
  EXPECT_NEAR(m.odometry_model.gravity_noise_rad, 0.05 * M_PI / 180, 1e-18);
  ASSERT_EQ(m.frames.size(), 1u);
  EXPECT_NEAR(m.frames[0].gyro_heading_rad, M_PI / 4, 1e-15);
  EXPECT_EQ(m.frames[0].wheel_distance_m, 0);
  std::string e = ErrorOf(TraverseV3("-0.1"));
  EXPECT_NE(e.find("field 'odometry_model.slip_mean' = -0.1: must be >= 0"), std::string::npos)
      << e;
  e = ErrorOf(TraverseV3("0.05", "-1"));
  EXPECT_NE(e.find("field 'frames[0].wheel_distance_m' = -1: must be >= 0"), std::string::npos)
      << e;
  std::string v3 = TraverseV3();
  v3.replace(v3.find("\"odometry_model\""), 16, "\"odometry_mode_\"");
  e = ErrorOf(v3);
  EXPECT_NE(e.find("missing field 'odometry_model'"), std::string::npos) << e;
  e = ErrorOf(
      Traverse().replace(Traverse().find("\"schema_version\": 2"), 19, "\"schema_version\": 4"));
  EXPECT_NE(e.find("field 'schema_version' = 4: this reader reads schema_version 2 to 3"),
            std::string::npos)
      << e;
}

// The fuzzer's seeds (tests/fuzz/seeds/dataset_manifest) are valid manifests, version 2 and 3: a
// schema change that forgets them leaves the fuzzer starting from rejected inputs only.
TEST(DatasetManifest, FuzzSeedsAreValidManifests) {
  const std::string dir = testing::TempDir();
  for (const char* f : {"pairs/r0_s00_left.png", "pairs/r0_s00_right.png", "frames/f0000_left.png",
                        "frames/f0000_right.png", "frames/f0001_left.png", "frames/f0001_right.png",
                        "operator_view.png"}) {
    std::filesystem::create_directories(std::filesystem::path(dir + "/" + f).parent_path());
    std::ofstream(dir + "/" + f) << "x";
  }
  std::set<int> versions;
  int seeds = 0;
  for (const auto& e : std::filesystem::directory_iterator(TN_DATASET_MANIFEST_SEEDS)) {
    std::ifstream in(e.path(), std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    DatasetManifest m;
    EXPECT_NO_THROW(m = DatasetManifestFromJsonText(text, e.path().string(), dir)) << e.path();
    versions.insert(m.schema_version);
    if (m.scenario == "traverse" && m.schema_version == kDatasetSchemaVersion) {
      EXPECT_TRUE(m.odometry_model.has_odometry_model) << e.path();
    }
    ++seeds;
  }
  EXPECT_GE(seeds, 5);
  EXPECT_TRUE(versions.count(kDatasetSchemaVersion));
  EXPECT_TRUE(versions.count(kDatasetOldestSchemaVersion));
}

}  // namespace
}  // namespace terranav
