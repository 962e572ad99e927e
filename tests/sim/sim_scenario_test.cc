// Scenarios end to end on small sizes: the lander dataset (manifest, truth files, perturbed
// calibration, encoder noise), same seed same bytes, different seeds differ; a short traverse;
// the operator view; bad input (camera outside the terrain, impossible paths). Every scenario's
// manifest.json holds observation keys only (an explicit allow-list, README "Simulated
// datasets"), every truth file lives under truth/, and the dataset reader reads the manifest.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"
#include "terranav/stereo/rectify.h"
#include "testing/data.h"
#include "testing/egl_test.h"
#include "testing/tolerances.h"

namespace terranav::sim {
namespace {

std::shared_ptr<render::EglContext> Context() {
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  return ctx;
}
// Skips visibly without EGL; fails under TERRANAV_REQUIRE_EGL=1 (testing/egl_test.h).
#define TN_REQUIRE_EGL() TN_SKIP_WITHOUT_EGL(Context())

Terrain SiteTerrain(uint64_t seed) {
  TerrainGenOptions o;
  o.extent_m = 16;
  o.posting_m = 0.05;
  o.seed = seed;
  o.albedo_oversample = 2;
  return GenerateTerrain(o);
}

LanderOptions TinyLander(uint64_t seed) {
  LanderOptions o;
  o.image_size_px = 48;
  o.max_range_m = 6;
  o.max_rings = 1;
  o.segment_overlap_rad = 0;
  o.seed = seed;
  o.stereo.render.shadow_map_size = 512;
  return o;
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Every regular file under dir, relative path -> bytes.
std::map<std::string, std::string> Tree(const std::string& dir) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), dir).string()] = Bytes(e.path().string());
  }
  return out;
}

// Every leaf of a JSON document as a dotted path; array elements that are objects become "[]",
// arrays of numbers or strings are leaves.
void LeafPaths(const nlohmann::json& j, const std::string& path, std::set<std::string>& out) {
  if (j.is_object()) {
    for (const auto& [key, value] : j.items())
      LeafPaths(value, path.empty() ? key : path + "." + key, out);
  } else if (j.is_array() && !j.empty() && (j[0].is_object() || j[0].is_array())) {
    for (const auto& e : j) LeafPaths(e, path + "[]", out);
  } else {
    out.insert(path);
  }
}

void AddPose(std::set<std::string>& keys, const std::string& p) {
  keys.insert(p + ".rotation_wxyz");
  keys.insert(p + ".translation_m");
}

void AddRig(std::set<std::string>& keys, const std::string& p) {
  for (const char* side : {"left", "right"}) {
    for (const char* f : {"width", "height", "fx", "fy", "cx", "cy", "distortion.k1",
                          "distortion.k2", "distortion.p1", "distortion.p2", "distortion.k3"}) {
      keys.insert(p + "." + side + "." + f);
    }
  }
  AddPose(keys, p + ".right_from_left");
}

// What the vehicle observes (README.md, "Naming rule" and "Simulated dataset"): raw images, encoder
// readings, the nominal head or rig, wheel odometry, gravity, timestamps, the start pose, the site
// frame; and definitions.
std::set<std::string> ObservationKeys(const std::string& scenario) {
  std::set<std::string> k = {"format",
                             "schema_version",
                             "scenario",
                             "site_frame.definition",
                             "site_frame.crs_wkt",
                             "site_frame.body_radius_m"};
  if (scenario == "lander") {
    for (const char* d : {"mast", "head", "camera", "pan_tilt_model"})
      k.insert(std::string("frame_definitions.") + d);
    for (const char* f :
         {"head.mast_height_m", "head.pan_axis.direction", "head.pan_axis.point_m",
          "head.tilt_axis.direction", "head.tilt_axis.point_m", "encoder_sigma_deg", "rings",
          "segments_per_ring", "pairs[].ring", "pairs[].segment", "pairs[].encoder.pan_deg",
          "pairs[].encoder.tilt_deg", "pairs[].left.image", "pairs[].right.image"}) {
      k.insert(f);
    }
    AddPose(k, "head.head_from_left_camera");
    AddPose(k, "head.head_from_right_camera");
    AddRig(k, "head.rig");
  } else if (scenario == "traverse") {
    for (const char* d : {"rover", "camera", "odometry", "gyro", "wheels", "gravity"})
      k.insert(std::string("frame_definitions.") + d);
    // The odometry model is the rover's specification of its sensors, not this traverse's draws.
    for (const char* f : {"chassis.wheelbase_m",
                          "chassis.track_m",
                          "frame_rate_hz",
                          "track_csv",
                          "odometry_model.slip_mean",
                          "odometry_model.slip_sigma",
                          "odometry_model.slip_slope_gain_per_deg",
                          "odometry_model.gyro_bias_deg_per_s",
                          "odometry_model.gyro_noise_deg_per_sqrt_s",
                          "odometry_model.gravity_noise_deg",
                          "frames[].index",
                          "frames[].time_s",
                          "frames[].left.image",
                          "frames[].right.image",
                          "frames[].odometry.x_m",
                          "frames[].odometry.y_m",
                          "frames[].odometry.heading_deg",
                          "frames[].gyro_heading_deg",
                          "frames[].wheel_distance_m",
                          "frames[].gravity_direction_rover"}) {
      k.insert(f);
    }
    AddRig(k, "rig");
    AddPose(k, "rover_from_left_camera");
    AddPose(k, "start_pose.site_from_rover");
  } else if (scenario == "view") {
    for (const char* d : {"rover", "camera"}) k.insert(std::string("frame_definitions.") + d);
    for (const char* f : {"rover.x_m", "rover.y_m", "rover.heading_deg", "operator_view.image",
                          "operator_view.panels", "operator_view.panel_width_px",
                          "operator_view.panel_height_px"}) {
      k.insert(f);
    }
    AddRig(k, "rig");
    AddPose(k, "rover_from_left_camera");
  }
  return k;
}

// The manifest holds observation keys only; every file outside truth/ (but manifest.json and
// truth.json) is named by the manifest, and every file named by truth.json is under truth/.
void ExpectObservationsOnly(const std::string& dir, const std::string& scenario) {
  const nlohmann::json m = nlohmann::json::parse(Bytes(dir + "/manifest.json"));
  const nlohmann::json t = nlohmann::json::parse(Bytes(dir + "/truth.json"));
  EXPECT_EQ(m["scenario"], scenario);
  EXPECT_EQ(t["scenario"], scenario);
  EXPECT_EQ(m["schema_version"], kDatasetSchemaVersion);
  std::set<std::string> keys;
  LeafPaths(m, "", keys);
  const std::set<std::string> allowed = ObservationKeys(scenario);
  for (const std::string& k : keys)
    EXPECT_TRUE(allowed.count(k)) << scenario << " manifest.json holds '" << k << "'";
  std::set<std::string> named;
  std::function<void(const nlohmann::json&)> strings = [&](const nlohmann::json& j) {
    if (j.is_string()) named.insert(j.get<std::string>());
    if (j.is_structured()) {
      for (const auto& e : j) strings(e);
    }
  };
  strings(m);
  for (const auto& [name, bytes] : Tree(dir)) {
    if (name == "manifest.json" || name == "truth.json" || name.rfind("truth/", 0) == 0) continue;
    EXPECT_TRUE(named.count(name))
        << scenario << ": " << name << " is outside truth/ but not an observation";
  }
  std::set<std::string> true_files;
  std::function<void(const nlohmann::json&, const std::string&)> files =
      [&](const nlohmann::json& j, const std::string& key) {
        if (j.is_string() &&
            (key == "file" || key == "albedo" || key == "depth" || key == "sky_mask" ||
             key == "disparity" || key == "left" || key == "right" || key == "disparity_left" ||
             key == "disparity_right" || key == "track_csv")) {
          true_files.insert(j.get<std::string>());
        } else if (j.is_object()) {
          for (const auto& [k, v] : j.items()) {
            if (k != "formats") files(v, k);  // descriptions of the file formats, not files
          }
        } else if (j.is_array()) {
          for (const auto& e : j) files(e, key);
        }
      };
  files(t, "");
  EXPECT_FALSE(true_files.empty());
  for (const std::string& f : true_files) {
    EXPECT_EQ(f.rfind("truth/", 0), 0u)
        << scenario << " truth.json names " << f << " outside truth/";
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
}

TEST(LanderScenario, WritesDatasetWithPerturbedTruth) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(1);
  Scene scene(Context(), t);
  const std::string out = testing::TempDir();
  LanderOptions o = TinyLander(1);
  int calls = 0;
  const LanderResult r = RunLanderScenario(scene, o, out, [&](int, int) { ++calls; });
  const int segments = static_cast<int>(std::ceil(2 * M_PI / o.fov_rad));
  ASSERT_EQ(static_cast<int>(r.pairs.size()), segments);
  EXPECT_EQ(calls, segments);
  ExpectObservationsOnly(out, "lander");
  const nlohmann::json m = nlohmann::json::parse(Bytes(out + "/manifest.json"));
  const nlohmann::json truth = nlohmann::json::parse(Bytes(out + "/truth.json"));
  ASSERT_EQ(m["pairs"].size(), r.pairs.size());
  ASSERT_EQ(truth["pairs"].size(), r.pairs.size());
  for (size_t i = 0; i < r.pairs.size(); ++i) {
    const nlohmann::json& p = m["pairs"][i];
    const nlohmann::json& tp = truth["pairs"][i];
    EXPECT_TRUE(std::filesystem::exists(out + "/" + p["left"]["image"].get<std::string>()));
    EXPECT_TRUE(std::filesystem::exists(out + "/" + p["right"]["image"].get<std::string>()));
    for (const char* key : {"depth", "sky_mask"}) {
      EXPECT_TRUE(std::filesystem::exists(out + "/" + tp["left"][key].get<std::string>()));
      EXPECT_TRUE(std::filesystem::exists(out + "/" + tp["right"][key].get<std::string>()));
    }
    EXPECT_TRUE(
        std::filesystem::exists(out + "/" + tp["rectified"]["disparity_left"].get<std::string>()));
    // The same keys where the two mirror each other: the encoder readings and the true angles.
    EXPECT_EQ(p["ring"], tp["ring"]);
    EXPECT_EQ(p["segment"], tp["segment"]);
    const double noise =
        std::abs(p["encoder"]["pan_deg"].get<double>() - tp["encoder"]["pan_deg"].get<double>());
    EXPECT_LT(noise, 5 * o.encoder_noise_rad * 180 / M_PI);
  }
  const Image<float> depth =
      ReadPfm(out + "/" + truth["pairs"][0]["left"]["depth"].get<std::string>());
  EXPECT_EQ(depth.width(), 48);
  // The reader gives the observations: encoder readings, the nominal head and rig.
  const DatasetManifest read = ReadDatasetManifest(out);
  ASSERT_EQ(read.pairs.size(), r.pairs.size());
  for (size_t i = 0; i < r.pairs.size(); ++i) {
    EXPECT_NEAR(read.pairs[i].pan_encoder_rad, r.pairs[i].pan_encoder_rad, 1e-12);
    EXPECT_NEAR(read.pairs[i].tilt_encoder_rad, r.pairs[i].tilt_encoder_rad, 1e-12);
    EXPECT_EQ(read.pairs[i].left_image,
              out + "/" + m["pairs"][i]["left"]["image"].get<std::string>());
  }
  EXPECT_LT((read.head.pan_axis.direction - r.nominal.pan_axis.direction).norm(), 1e-12);
  EXPECT_LT(
      read.rig.right_from_left.rotation().angularDistance(r.nominal_rig.right_from_left.rotation()),
      1e-9);
  EXPECT_NEAR(read.encoder_sigma_rad, o.encoder_noise_rad, 1e-15);
  // True calibration differs from nominal within the configured perturbation.
  const double axis_err = std::acos(
      std::clamp(r.truth.pan_axis.direction.dot(r.nominal.pan_axis.direction), -1.0, 1.0));
  EXPECT_GT(axis_err, 0);
  EXPECT_LE(axis_err, o.axis_perturbation_rad + 1e-12);
  const double rig_err = r.true_rig.right_from_left.rotation().angularDistance(
      r.nominal_rig.right_from_left.rotation());
  EXPECT_NEAR(rig_err, o.rig_rotation_perturbation_rad, 1e-9);
  // Truth files: the terrain and a visibility mask with seen cells inside the rings only.
  const Terrain back = ReadTerrainGeoTiff(out + "/truth/terrain.tif");
  EXPECT_EQ(back.width(), t.width());
  EXPECT_GT(r.visible_cells, 100);
  EXPECT_TRUE(std::filesystem::exists(out + "/truth/visibility.tif"));
  EXPECT_EQ(truth["visibility"]["cells"], r.visible_cells);
}

TEST(LanderScenario, SameSeedSameBytesDifferentSeedsDiffer) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(2);
  Scene scene(Context(), t);
  const std::string a = testing::TempDir(), b = testing::TempDir(), c = testing::TempDir();
  RunLanderScenario(scene, TinyLander(7), a);
  RunLanderScenario(scene, TinyLander(7), b);
  RunLanderScenario(scene, TinyLander(8), c);
  const auto ta = Tree(a), tb = Tree(b), tc = Tree(c);
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, bytes] : ta)
    EXPECT_TRUE(tb.at(name) == bytes) << name << " differs for the same seed";
  EXPECT_NE(ta.at("manifest.json"), tc.at("manifest.json"));
  EXPECT_NE(ta.at("truth.json"), tc.at("truth.json"));
  EXPECT_NE(ta.at("pairs/r0_s00_left.png"), tc.at("pairs/r0_s00_left.png"));
}

Rigid3d PoseOf(const nlohmann::json& j) {
  const std::vector<double> q = j["rotation_wxyz"].get<std::vector<double>>();
  const std::vector<double> t = j["translation_m"].get<std::vector<double>>();
  return Rigid3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(),
                 Eigen::Vector3d(t[0], t[1], t[2]));
}

// The first N pairs read segment by segment (LanderOptions::max_pairs), listed ring by ring,
// each the same bytes as that pair of a larger part; the reader takes the part.
TEST(LanderScenario, ChosenPairCountIsHonoured) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(4);
  Scene scene(Context(), t);
  LanderOptions o = TinyLander(5);
  o.max_rings = 2;
  const LanderLayout layout = PlanLanderLayout(o);
  ASSERT_EQ(layout.rings(), 2);
  o.max_pairs = 5;  // segment 0 and 1 of both rings, segment 2 of ring 0
  const std::string a = testing::TempDir(), b = testing::TempDir();
  int calls = 0, last_total = 0;
  const LanderResult r = RunLanderScenario(scene, o, a, [&](int, int total) {
    ++calls;
    last_total = total;
  });
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(last_total, 5);
  const std::vector<std::pair<int, int>> expected = {{0, 0}, {0, 1}, {0, 2}, {1, 0}, {1, 1}};
  ASSERT_EQ(r.pairs.size(), expected.size());
  const nlohmann::json m = nlohmann::json::parse(Bytes(a + "/manifest.json"));
  const nlohmann::json truth = nlohmann::json::parse(Bytes(a + "/truth.json"));
  ASSERT_EQ(m["pairs"].size(), expected.size());
  ASSERT_EQ(truth["pairs"].size(), expected.size());
  EXPECT_EQ(m["rings"], 2);
  EXPECT_EQ(m["segments_per_ring"], layout.segments);
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.pairs[i].ring, expected[i].first) << i;
    EXPECT_EQ(r.pairs[i].segment, expected[i].second) << i;
    EXPECT_EQ(m["pairs"][i]["ring"], expected[i].first) << i;
    EXPECT_EQ(m["pairs"][i]["segment"], expected[i].second) << i;
  }
  ExpectObservationsOnly(a, "lander");
  const DatasetManifest read = ReadDatasetManifest(a);
  EXPECT_EQ(read.pairs.size(), expected.size());
  {  // a pair listed twice is refused by the reader
    nlohmann::json twice = m;
    twice["pairs"][4]["ring"] = 0;
    twice["pairs"][4]["segment"] = 0;
    std::ofstream(a + "/twice.json") << twice.dump();
    try {
      ReadDatasetManifest(a + "/twice.json");
      FAIL();
    } catch (const IoError& e) {
      EXPECT_NE(std::string(e.what()).find("repeats ring 0, segment 0"), std::string::npos)
          << e.what();
    }
    std::filesystem::remove(a + "/twice.json");
  }
  // A part of the part: the same pairs, byte for byte (images, encoder readings).
  o.max_pairs = 3;
  const LanderResult r3 = RunLanderScenario(scene, o, b);
  ASSERT_EQ(r3.pairs.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const int k = r3.pairs[i].ring == 0 ? r3.pairs[i].segment : 3 + r3.pairs[i].segment;
    EXPECT_EQ(r3.pairs[i].pan_encoder_rad, r.pairs[k].pan_encoder_rad);
    EXPECT_EQ(r3.pairs[i].tilt_encoder_rad, r.pairs[k].tilt_encoder_rad);
  }
  const auto ta = Tree(a), tb = Tree(b);
  int compared = 0;
  for (const auto& [name, bytes] : tb) {
    if (name.rfind("pairs/", 0) != 0) continue;
    ASSERT_TRUE(ta.count(name)) << name;
    EXPECT_TRUE(ta.at(name) == bytes) << name << " differs from the same pair of the larger part";
    ++compared;
  }
  EXPECT_EQ(compared, 6);  // three pairs, two images each
  // More pairs than the layout, or a negative count: refused before any work.
  for (int bad : {layout.pairs() + 1, -1}) {
    o.max_pairs = bad;
    try {
      o.Validate();
      FAIL() << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("max_pairs=" + std::to_string(bad)), std::string::npos)
          << e.what();
    }
  }
}

// A chosen true rig rotation (LanderOptions::rig_rotation_rad, _axis): the truth is the
// requested rotation, the nominal head (the manifest's) is off from it by the requested
// perturbation, and both heads agree with their rigs and the stored poses with the truth.
TEST(LanderScenario, ChosenTrueRigRotationAndNominalPerturbation) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(5);
  Scene scene(Context(), t);
  struct Case {
    Eigen::Vector3d axis;
    double deg, perturbation_deg;
  };
  for (const Case& c :
       {Case{Eigen::Vector3d(0, 1, 0), 10, 0.5}, Case{Eigen::Vector3d(1, -2, 3), 7, 1.25}}) {
    LanderOptions o = TinyLander(6);
    o.max_pairs = 2;
    o.rig_rotation_axis = c.axis;
    o.rig_rotation_rad = c.deg * M_PI / 180;
    o.rig_rotation_perturbation_rad = c.perturbation_deg * M_PI / 180;
    const std::string out = testing::TempDir();
    const LanderResult r = RunLanderScenario(scene, o, out);
    const Eigen::Quaterniond requested(Eigen::AngleAxisd(o.rig_rotation_rad, c.axis.normalized()));
    EXPECT_LE(r.true_rig.right_from_left.rotation().angularDistance(requested),
              testing::kChosenRigRad);
    EXPECT_NEAR(r.true_rig.right_from_left.rotation().angularDistance(
                    r.nominal_rig.right_from_left.rotation()),
                o.rig_rotation_perturbation_rad, testing::kChosenRigRad);
    // Each camera turned by half the rotation: the left's optical axis makes half the angle
    // with the head's straight ahead (north at pan 0) as far as the axis lets it turn.
    const Eigen::Vector3d fwd_left = r.truth.head_from_left.RotationMatrix().col(2);
    const Eigen::Vector3d fwd_right = r.truth.head_from_right.RotationMatrix().col(2);
    EXPECT_NEAR(std::acos(fwd_left.dot(Eigen::Vector3d::UnitY())),
                std::acos(fwd_right.dot(Eigen::Vector3d::UnitY())), testing::kChosenRigRad);
    // The dataset: truth.json's head is the truth, the manifest's the nominal; in each, the
    // cameras' mounts give that head's rig.
    const nlohmann::json m = nlohmann::json::parse(Bytes(out + "/manifest.json"));
    const nlohmann::json truth = nlohmann::json::parse(Bytes(out + "/truth.json"));
    for (const auto& [head, rig] :
         {std::pair{m["head"], r.nominal_rig}, std::pair{truth["head"], r.true_rig}}) {
      const Rigid3d stated = PoseOf(head["rig"]["right_from_left"]);
      const Rigid3d mounts =
          PoseOf(head["head_from_right_camera"]).Inverse() * PoseOf(head["head_from_left_camera"]);
      EXPECT_LE(stated.rotation().angularDistance(rig.right_from_left.rotation()),
                testing::kChosenRigRad);
      EXPECT_LE(mounts.rotation().angularDistance(stated.rotation()), testing::kChosenRigRad);
      EXPECT_LE((mounts.translation() - stated.translation()).norm(), testing::kChosenRigRad);
    }
    const DatasetManifest read = ReadDatasetManifest(out);  // also checks mounts against its rig
    EXPECT_NEAR(read.rig.right_from_left.rotation().angularDistance(requested),
                o.rig_rotation_perturbation_rad, testing::kChosenRigRad);
    // The true poses of every rendered pair: right camera = left camera through the true rig.
    for (const nlohmann::json& p : truth["pairs"]) {
      const Rigid3d right_from_left = PoseOf(p["poses"]["site_from_right_camera"]).Inverse() *
                                      PoseOf(p["poses"]["site_from_left_camera"]);
      EXPECT_LE(right_from_left.rotation().angularDistance(requested), testing::kChosenRigRad);
    }
  }
  // Bad values refused, naming the field.
  LanderOptions o = TinyLander(6);
  o.rig_rotation_rad = 100 * M_PI / 180;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o.rig_rotation_rad = -0.1;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o.rig_rotation_rad = 0.1;
  o.rig_rotation_axis = Eigen::Vector3d::Zero();
  try {
    o.Validate();
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("rig_rotation_axis"), std::string::npos) << e.what();
  }
  o.rig_rotation_axis = Eigen::Vector3d(0, NAN, 1);
  EXPECT_THROW(o.Validate(), InvalidArgument);
}

TEST(TraverseScenario, ShortTraverseWritesFramesAndPoses) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(3);
  Scene scene(Context(), t);
  RoverOptions o;
  o.width_px = 64;
  o.height_px = 48;
  o.focal_px = 3.5e-3 / 6.45e-6 * 64 / 1388;
  o.path_xy_m = {Eigen::Vector2d(-2, -3), Eigen::Vector2d(1, 0)};
  o.max_duration_s = 2;
  o.stereo.render.shadow_map_size = 512;
  const std::string out = testing::TempDir();
  const TraverseResult r = RunTraverseScenario(scene, o, out);
  ASSERT_EQ(r.frames.size(), 5u);  // 0, 0.5, ... 2 s at 2 Hz
  ExpectObservationsOnly(out, "traverse");
  const nlohmann::json m = nlohmann::json::parse(Bytes(out + "/manifest.json"));
  const nlohmann::json truth = nlohmann::json::parse(Bytes(out + "/truth.json"));
  ASSERT_EQ(m["frames"].size(), 5u);
  ASSERT_EQ(truth["frames"].size(), 5u);
  const double step =
      (r.frames[1].site_from_rover.translation() - r.frames[0].site_from_rover.translation())
          .norm();
  EXPECT_NEAR(step, 0.4, 0.05);  // 0.8 m/s at 2 Hz, plus the terrain's vertical change
  // The wheels rest on the DEM: the rover origin is on the ground within the contact-plane fit.
  for (const RoverFrame& f : r.frames) {
    const Eigen::Vector3d p = f.site_from_rover.translation();
    EXPECT_NEAR(p.z(), t.HeightAt(p.x(), p.y()), 0.1);
  }
  const Image<float> disp =
      ReadPfm(out + "/" + truth["frames"][0]["left"]["disparity"].get<std::string>());
  EXPECT_EQ(disp.width(), 64);
  // Odometry: heading clockwise from north, from the simulator's yaw counter-clockwise from east;
  // the truth mirrors it with the same keys. The path runs north-east: heading 45 degrees.
  const DatasetManifest read = ReadDatasetManifest(out);
  ASSERT_EQ(read.frames.size(), 5u);
  for (size_t i = 0; i < 5; ++i) {
    const double yaw = r.frames[i].odometry.z();
    EXPECT_NEAR(std::cos(read.frames[i].odometry.heading_rad), std::sin(yaw), 1e-9);
    EXPECT_NEAR(std::sin(read.frames[i].odometry.heading_rad), std::cos(yaw), 1e-9);
    EXPECT_NEAR(read.frames[i].odometry.x_m, r.frames[i].odometry.x(), 1e-12);
    EXPECT_NEAR(read.frames[i].time_s, r.frames[i].time_s, 1e-12);
    // The forward axis lies in the contact plane: its horizontal direction leaves the path's by
    // about sin(pitch) sin(roll), well under a degree on this terrain's slopes.
    EXPECT_NEAR(truth["frames"][i]["odometry"]["heading_deg"].get<double>(), 45, 1.0);
    // The gyro's heading is the odometry's; the wheels' distance grows.
    EXPECT_EQ(read.frames[i].gyro_heading_rad, read.frames[i].odometry.heading_rad);
    EXPECT_EQ(read.frames[i].wheel_distance_m, r.frames[i].wheel_distance_m);
    if (i > 0) {
      EXPECT_GT(read.frames[i].wheel_distance_m, read.frames[i - 1].wheel_distance_m);
    }
    // Gravity: the truth's is the true one, the manifest's the accelerometer's, off it by the
    // roll and pitch noise (two N(0, sigma) angles).
    const Eigen::Vector3d true_down =
        r.frames[i].site_from_rover.rotation() *
        Eigen::Vector3d(truth["frames"][i]["gravity_direction_rover"][0].get<double>(),
                        truth["frames"][i]["gravity_direction_rover"][1].get<double>(),
                        truth["frames"][i]["gravity_direction_rover"][2].get<double>());
    EXPECT_LT((true_down - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);
    const double off_rad = std::acos(std::clamp(
        read.frames[i].gravity_direction_rover.dot(
            r.frames[i].site_from_rover.rotation().conjugate() * Eigen::Vector3d(0, 0, -1)),
        -1.0, 1.0));
    EXPECT_GT(off_rad, 0) << "the observed gravity is noisy by default";
    EXPECT_LT(off_rad,
              testing::kSamplingStandardErrors * std::sqrt(2.0) * o.gravity_noise_deg * M_PI / 180);
  }
  // The odometry model the rover knows, as given; the drawn gyro bias only in the truth.
  EXPECT_TRUE(read.odometry_model.has_odometry_model);
  EXPECT_EQ(read.odometry_model.slip_mean, o.slip_mean);
  EXPECT_EQ(read.odometry_model.slip_sigma, o.slip_sigma);
  EXPECT_EQ(read.odometry_model.slip_slope_gain_per_deg, o.slip_slope_gain_per_deg);
  EXPECT_EQ(m["odometry_model"]["gyro_bias_deg_per_s"].get<double>(), o.gyro_bias_deg_per_s);
  EXPECT_EQ(m["odometry_model"]["gyro_noise_deg_per_sqrt_s"].get<double>(),
            o.gyro_noise_deg_per_sqrt_s);
  EXPECT_EQ(m["odometry_model"]["gravity_noise_deg"].get<double>(), o.gravity_noise_deg);
  EXPECT_DOUBLE_EQ(std::abs(truth["odometry_model"]["gyro_bias_deg_per_s"].get<double>()),
                   o.gyro_bias_deg_per_s);
  EXPECT_LT(
      (read.site_from_rover_start.translation() - r.frames[0].site_from_rover.translation()).norm(),
      1e-12);
  // The track CSVs of README.md, "Simulated dataset".
  const std::string header =
      "index,time_s,x_m,y_m,z_m,heading_deg,pitch_deg,roll_deg,sigma_x_m,sigma_y_m,sigma_heading_"
      "deg,status\n";
  EXPECT_EQ(Bytes(out + "/odometry.csv").substr(0, header.size()), header);
  EXPECT_EQ(Bytes(out + "/truth/track.csv").substr(0, header.size()), header);
}

TEST(OperatorView, MosaicHasFourPanels) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(4);
  Scene scene(Context(), t);
  OperatorViewOptions o;
  o.panel_width_px = 96;
  o.panel_height_px = 72;
  o.rover_pose = Eigen::Vector3d(3, 2, 0.5);
  o.render.shadow_map_size = 512;
  const Image<uint8_t> m = RenderOperatorView(scene, o);
  EXPECT_EQ(m.width(), 192);
  EXPECT_EQ(m.height(), 144);
  // Each panel shows an image (not blank).
  for (int p = 0; p < 4; ++p) {
    const int x0 = (p % 2) * 96, y0 = (p / 2) * 72;
    int lo = 255, hi = 0;
    for (int y = y0 + 36; y < y0 + 72; ++y) {
      for (int x = x0; x < x0 + 96; ++x) {
        lo = std::min<int>(lo, m(x, y));
        hi = std::max<int>(hi, m(x, y));
      }
    }
    EXPECT_GT(hi - lo, 10) << "panel " << p;
  }
}

TEST(OperatorView, DatasetHoldsTheCommandAndTheTruth) {
  TN_REQUIRE_EGL();
  const Terrain t = SiteTerrain(4);
  Scene scene(Context(), t);
  OperatorViewOptions o;
  o.panel_width_px = 96;
  o.panel_height_px = 72;
  o.rover_pose = Eigen::Vector3d(3, 2, 0.5);
  o.render.shadow_map_size = 512;
  const std::string out = testing::TempDir();
  const Image<uint8_t> mosaic = RunOperatorViewScenario(scene, o, out, 4);
  EXPECT_EQ(ReadGray8(out + "/operator_view.png").width(), mosaic.width());
  ExpectObservationsOnly(out, "view");
  const DatasetManifest read = ReadDatasetManifest(out);
  EXPECT_NEAR(read.rover_command.heading_rad, M_PI / 2 - 0.5, 1e-12);
  EXPECT_EQ(read.rig.left.width, 96);
}

TEST(TerrainDataset, TerrainIsTruth) {
  const Terrain t = SiteTerrain(6);
  const std::string out = testing::TempDir();
  WriteTerrainDataset(t, out, 6, "generated");
  ExpectObservationsOnly(out, "terrain");
  EXPECT_EQ(ReadTerrainGeoTiff(out + "/truth/terrain.tif").width(), t.width());
  EXPECT_EQ(ReadDatasetManifest(out).scenario, "terrain");
}

TEST(SimBadInput, CameraOutsideTerrainAndImpossiblePaths) {
  const Terrain t = SiteTerrain(5);
  RoverOptions o;
  o.path_xy_m = {Eigen::Vector2d(0, 0)};
  EXPECT_THROW(PlanTraverse(t, o), InvalidArgument);  // one waypoint
  o.path_xy_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(0, 0)};
  EXPECT_THROW(PlanTraverse(t, o), InvalidArgument);  // zero length
  o.path_xy_m = {Eigen::Vector2d(0, 0), Eigen::Vector2d(30, 0)};
  try {
    PlanTraverse(t, o);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("off the terrain"), std::string::npos) << e.what();
  }
  // A wall steeper than the rover can climb.
  Terrain wall = t;
  for (int y = 0; y < wall.height(); ++y) {
    for (int x = 0; x < wall.width(); ++x) wall.height_m(x, y) = x > wall.width() / 2 ? 5.f : 0.f;
  }
  o.path_xy_m = {Eigen::Vector2d(-3, 0), Eigen::Vector2d(3, 0)};
  try {
    PlanTraverse(wall, o);
    ADD_FAILURE() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("tilt"), std::string::npos) << e.what();
  }
  TN_REQUIRE_EGL();  // the camera check needs a context
  Scene scene(Context(), t);
  const PinholeCamera cam = PinholeCamera::FromFov(32, 32, 1.0);
  EXPECT_THROW(
      scene.Render(cam, Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(50, 0, 2)), {}),
      InvalidArgument);
  EXPECT_THROW(
      scene.Render(cam, Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -3)), {}),
      InvalidArgument);
}

// The simulator rectifies with the matcher's geometry (stereo::StereoRectifier, Bouguet): same
// focal length, principal point and rotations, so its ground-truth disparity belongs to the pair
// StereoRectifier makes of the raw images; and it passes rigs through by stereo::IsRectified.
TEST(SimRectification, IsTheMatchersRectification) {
  StereoRig rig;
  rig.left = rig.right = PinholeCamera::FromFov(200, 150, 0.8);
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  rig.right_from_left = Rigid3d(r, -(r * Eigen::Vector3d(0.5, 0.01, 0)));
  const Rectification sim = ComputeRectification(rig);
  const stereo::StereoRectifier matcher(rig);
  ASSERT_FALSE(matcher.passthrough());
  const stereo::RectifiedRig& m = matcher.rectified();
  EXPECT_EQ(sim.camera.fx, m.f_px);
  EXPECT_EQ(sim.camera.fy, m.f_px);
  EXPECT_EQ(sim.camera.cx, m.cx_left_px);
  EXPECT_EQ(sim.camera.cx, m.cx_right_px);
  EXPECT_EQ(sim.camera.cy, m.cy_px);
  EXPECT_EQ(sim.baseline_m, m.baseline_m);
  const Eigen::Matrix3d rect_from_left = sim.left_from_rect_left.RotationMatrix().transpose();
  EXPECT_LT((rect_from_left - m.rectified_from_left).norm(), 1e-12);
  // Both rectified views share one orientation, x along the baseline.
  const Rigid3d rr_from_rl =
      sim.right_from_rect_right.Inverse() * rig.right_from_left * sim.left_from_rect_left;
  EXPECT_LT(rr_from_rl.rotation().angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
  EXPECT_NEAR(rr_from_rl.translation().x(), -sim.baseline_m, 1e-12);
  EXPECT_NEAR(rr_from_rl.translation().y(), 0, 1e-12);
  EXPECT_NEAR(rr_from_rl.translation().z(), 0, 1e-12);
  // A parallel rig whose pose went through float arithmetic is still rectified (passthrough).
  StereoRig parallel;
  parallel.left = parallel.right = rig.left;
  parallel.right_from_left =
      Rigid3d(Eigen::Matrix3d(Eigen::AngleAxisd(1e-12, Eigen::Vector3d::UnitY())),
              Eigen::Vector3d(-0.3, 1e-15, 0));
  EXPECT_TRUE(stereo::IsRectified(parallel));
  EXPECT_TRUE(stereo::StereoRectifier(parallel).passthrough());
  const Rectification same = ComputeRectification(parallel);
  EXPECT_EQ(same.camera.fx, parallel.left.fx);
  EXPECT_EQ(same.camera.cx, parallel.left.cx);
  EXPECT_LT(same.left_from_rect_left.rotation().angularDistance(Eigen::Quaterniond::Identity()),
            1e-15);
}

}  // namespace
}  // namespace terranav::sim
