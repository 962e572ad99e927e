// Scenarios end to end on small sizes: the lander dataset (manifest, truth files, perturbed
// calibration, encoder noise), same seed same bytes, different seeds differ; a short traverse;
// the operator view; bad input (camera outside the terrain, impossible paths).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"
#include "testing/egl_test.h"
#include "testing/data.h"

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
    if (e.is_regular_file()) out[std::filesystem::relative(e.path(), dir).string()] = Bytes(e.path().string());
  }
  return out;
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
  const nlohmann::json m = nlohmann::json::parse(Bytes(out + "/manifest.json"));
  EXPECT_EQ(m["scenario"], "lander");
  ASSERT_EQ(m["pairs"].size(), r.pairs.size());
  for (const auto& p : m["pairs"]) {
    for (const char* key : {"image", "depth", "sky_mask"}) {
      EXPECT_TRUE(std::filesystem::exists(out + "/" + p["left"][key].get<std::string>()));
      EXPECT_TRUE(std::filesystem::exists(out + "/" + p["right"][key].get<std::string>()));
    }
    EXPECT_TRUE(std::filesystem::exists(out + "/" + p["rectified"]["disparity_left"].get<std::string>()));
    const double noise = std::abs(p["encoder"]["pan_deg"].get<double>() - p["true"]["pan_deg"].get<double>());
    EXPECT_LT(noise, 5 * o.encoder_noise_rad * 180 / M_PI);
  }
  const Image<float> depth = ReadPfm(out + "/" + m["pairs"][0]["left"]["depth"].get<std::string>());
  EXPECT_EQ(depth.width(), 48);
  // True calibration differs from nominal within the configured perturbation.
  const double axis_err = std::acos(std::clamp(r.truth.pan_axis.direction.dot(r.nominal.pan_axis.direction), -1.0, 1.0));
  EXPECT_GT(axis_err, 0);
  EXPECT_LE(axis_err, o.axis_perturbation_rad + 1e-12);
  const double rig_err = r.true_rig.right_from_left.rotation().angularDistance(r.nominal_rig.right_from_left.rotation());
  EXPECT_NEAR(rig_err, o.rig_rotation_perturbation_rad, 1e-9);
  // Truth files: the terrain and a visibility mask with seen cells inside the rings only.
  const Terrain back = ReadTerrainGeoTiff(out + "/true_terrain.tif");
  EXPECT_EQ(back.width(), t.width());
  EXPECT_GT(r.visible_cells, 100);
  EXPECT_TRUE(std::filesystem::exists(out + "/true_visibility.tif"));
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
  for (const auto& [name, bytes] : ta) EXPECT_TRUE(tb.at(name) == bytes) << name << " differs for the same seed";
  EXPECT_NE(ta.at("manifest.json"), tc.at("manifest.json"));
  EXPECT_NE(ta.at("pairs/r0_s00_left.png"), tc.at("pairs/r0_s00_left.png"));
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
  const nlohmann::json m = nlohmann::json::parse(Bytes(out + "/manifest.json"));
  ASSERT_EQ(m["frames"].size(), 5u);
  const double step = (r.frames[1].site_from_rover.translation() - r.frames[0].site_from_rover.translation()).norm();
  EXPECT_NEAR(step, 0.4, 0.05);  // 0.8 m/s at 2 Hz, plus the terrain's vertical change
  // The wheels rest on the DEM: the rover origin is on the ground within the contact-plane fit.
  for (const RoverFrame& f : r.frames) {
    const Eigen::Vector3d p = f.site_from_rover.translation();
    EXPECT_NEAR(p.z(), t.HeightAt(p.x(), p.y()), 0.1);
  }
  const Image<float> disp = ReadPfm(out + "/" + m["frames"][0]["left"]["disparity"].get<std::string>());
  EXPECT_EQ(disp.width(), 64);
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
  EXPECT_THROW(scene.Render(cam, Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(50, 0, 2)), {}),
               InvalidArgument);
  EXPECT_THROW(scene.Render(cam, Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, -3)), {}),
               InvalidArgument);
}

}  // namespace
}  // namespace terranav::sim
