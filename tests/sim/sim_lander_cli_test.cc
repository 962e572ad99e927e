// `terranav simulate lander` with the calibration experiments' options (issue 13, item 6): the
// paper's experiment as one command (a plane textured with the ground of the real Mars
// panorama, 9 pairs, a true rig rotation of 10 degrees about (0,1,0), the nominal rig 0.5 degrees
// off), checked on its dataset: the planar truth terrain, the pairs, both heads, the albedo's
// pixels and the texture in the rendered images; and every new option's bad values (exit 2, one
// line naming the option and its value, nothing written).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "terranav/core/dataset.h"
#include "terranav/core/image_io.h"
#include "terranav/sim/terrain.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav {
namespace {

testing::CommandResult Cli(const std::string& args) {
  return testing::RunCommand(std::string(TERRANAV_CLI) + " " + args);
}

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream f(path);
  return nlohmann::json::parse(f);
}

Rigid3d PoseOf(const nlohmann::json& j) {
  const std::vector<double> q = j["rotation_wxyz"].get<std::vector<double>>();
  const std::vector<double> t = j["translation_m"].get<std::vector<double>>();
  return Rigid3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized(),
                 Eigen::Vector3d(t[0], t[1], t[2]));
}

int Mirrored(int i, int n) {  // 0 1 .. n-1 n-1 .. 1 0 0 1 ..
  const int m = i % (2 * n);
  return m < n ? m : 2 * n - 1 - m;
}

std::string Panorama() {
  return testing::DataDir() + "/stellarium-mars-spirit-husband-hill/mars.png";
}

// Pearson correlation of two samples.
double Correlation(const std::vector<double>& a, const std::vector<double>& b) {
  const Eigen::Map<const Eigen::ArrayXd> x(a.data(), a.size()), y(b.data(), b.size());
  const Eigen::ArrayXd dx = x - x.mean(), dy = y - y.mean();
  return (dx * dy).sum() / std::sqrt(dx.square().sum() * dy.square().sum());
}

TEST(SimulateLanderCli, PaperExperimentIsOneCommand) {
  TN_REQUIRE_DATA_DIR();
  // The README's command at a test's sizes (256 px cameras, a 16 m site). Rows 511-655: the
  // ground between the panorama's horizon (its alpha: rows 511 on are opaque) and the top of the
  // rover's mast and deck below it (looked at, not scored).
  const std::string out = testing::TempDir() + "/paper";
  const testing::CommandResult r =
      Cli("simulate lander --terrain plane --pairs 9 --rig-rotation-axis 0,1,0 "
          "--rig-rotation-deg 10 --texture " +
          Panorama() + " --texture-rows 511:655 --texture-resolution-m 0.01 --image-size-px 256 " +
          "--extent-m 16 -o " + out + " 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  const DatasetManifest m = ReadDatasetManifest(out);
  const nlohmann::json truth = ReadJson(out + "/truth.json");
  // 9 pairs: segments 0-2 of the 3 rings, listed ring by ring.
  ASSERT_EQ(m.rings, 3);
  ASSERT_EQ(m.pairs.size(), 9u);
  for (size_t i = 0; i < 9; ++i) {
    EXPECT_EQ(m.pairs[i].ring, static_cast<int>(i / 3));
    EXPECT_EQ(m.pairs[i].segment, static_cast<int>(i % 3));
  }
  // The true rig is the requested rotation; the nominal one (the manifest's) is 0.5 deg off.
  const Eigen::Quaterniond requested(Eigen::AngleAxisd(10 * M_PI / 180, Eigen::Vector3d::UnitY()));
  const Rigid3d true_rig = PoseOf(truth["head"]["rig"]["right_from_left"]);
  EXPECT_LE(true_rig.rotation().angularDistance(requested), testing::kChosenRigRad);
  EXPECT_NEAR(m.rig.right_from_left.rotation().angularDistance(requested), 0.5 * M_PI / 180,
              testing::kChosenRigRad);
  // The truth terrain is the level plane.
  const sim::Terrain t = sim::ReadTerrainGeoTiff(out + "/truth/terrain.tif");
  for (int y = 0; y < t.height(); ++y) {
    for (int x = 0; x < t.width(); ++x) ASSERT_EQ(t.height_m(x, y), 0.0f) << x << "," << y;
  }
  // The albedo: the panorama's rows 511-655 (its grey), 1 cm a pixel, mirrored at the edges.
  const Image<uint8_t> pano = ReadGray8(Panorama());
  const Image<uint8_t> albedo = ReadGray8(out + "/truth/albedo.png");
  ASSERT_EQ(albedo.width(), 1601);  // 16 m at 1 cm
  for (int y = 0; y < albedo.height(); y += 7) {
    for (int x = 0; x < albedo.width(); x += 3) {
      ASSERT_EQ(albedo(x, y), pano(Mirrored(x, pano.width()), 511 + Mirrored(y, 145)))
          << x << "," << y;
    }
  }
  // The texture is in the images: each ring-0 left image against the albedo at its pixels' ground
  // points (the ray's crossing of z = 0), and against the albedo half a metre away (a control:
  // what the correlation is without the texture's registration).
  const double spacing = (t.XMax() - t.XMin()) / (albedo.width() - 1);
  auto albedo_at = [&](double x, double y) -> double {
    const double u = (x - t.XMin()) / spacing, v = (t.YMax() - y) / spacing;
    const int c = static_cast<int>(std::floor(u)), r0 = static_cast<int>(std::floor(v));
    if (c < 0 || r0 < 0 || c + 1 >= albedo.width() || r0 + 1 >= albedo.height()) return NAN;
    const double fu = u - c, fv = v - r0;
    return (1 - fv) * ((1 - fu) * albedo(c, r0) + fu * albedo(c + 1, r0)) +
           fv * ((1 - fu) * albedo(c, r0 + 1) + fu * albedo(c + 1, r0 + 1));
  };
  const PinholeCamera& cam = m.rig.left;
  for (int i = 0; i < 3; ++i) {
    const Image<uint8_t> image = ReadGray8(m.pairs[i].left_image);
    const Rigid3d site_from_left = PoseOf(truth["pairs"][i]["poses"]["site_from_left_camera"]);
    std::vector<double> seen, registered, shifted;
    for (int v = 0; v < image.height(); ++v) {
      for (int u = 0; u < image.width(); ++u) {
        const Eigen::Vector3d d = site_from_left.RotationMatrix() *
                                  Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1);
        if (d.z() > -1e-3) continue;
        const Eigen::Vector3d p =
            site_from_left.translation() - site_from_left.translation().z() / d.z() * d;
        const double a = albedo_at(p.x(), p.y()), b = albedo_at(p.x() + 0.3, p.y() + 0.4);
        if (std::isnan(a) || std::isnan(b)) continue;
        seen.push_back(image(u, v));
        registered.push_back(a);
        shifted.push_back(b);
      }
    }
    ASSERT_GT(seen.size(), 0.9 * image.width() * image.height()) << "pair " << i;
    const double with = Correlation(seen, registered), without = Correlation(seen, shifted);
    std::printf("pair %d: correlation with the draped panorama %.3f, shifted by 0.5 m %.3f\n", i,
                with, without);
    EXPECT_GE(with, testing::kTextureCorrelationMin) << "pair " << i;
    EXPECT_LE(without, testing::kTextureCorrelationControlMax) << "pair " << i;
  }
}

// An RGBA texture: rows 0-3 sky (transparent), 4-11 ground.
std::string TestTexture(const std::string& dir) {
  Image<uint8_t> bgra(16, 12, 4, 255);
  for (int y = 0; y < 12; ++y) {
    for (int x = 0; x < 16; ++x) {
      for (int c = 0; c < 3; ++c) bgra(x, y, c) = static_cast<uint8_t>(13 * x + 7 * y);
      bgra(x, y, 3) = y < 4 ? 0 : 255;
    }
  }
  const std::string path = dir + "/sky.png";
  WriteImage(path, bgra);
  return path;
}

TEST(SimulateLanderCli, BadValuesExitTwoNamingTheOptionBeforeAnyWork) {
  const std::string dir = testing::TempDir();
  const std::string tex = TestTexture(dir);
  struct Case {
    std::string args, expect;  // expect: in the one error line
  };
  // One or two a check (each run costs the binary's start-up, ~0.3 s of CPU); the options'
  // limits themselves are the library's (sim_scenario_test, sim_terrain_test) or CLI11's.
  const std::vector<Case> cases = {
      {"--pairs 1000", "--pairs=1000: more than the layout's 57 pairs (3 rings x 19 segments)"},
      {"--rig-rotation-deg 100", "--rig-rotation-deg: value 100"},
      {"--rig-rotation-deg 5 --rig-rotation-axis 0,0,0", "--rig-rotation-axis=0,0,0"},
      {"--rig-rotation-deg 5 --rig-rotation-axis 1,2", "--rig-rotation-axis=1,2"},
      {"--rig-rotation-axis 0,1,0", "--rig-rotation-axis requires --rig-rotation-deg"},
      {"--rig-rotation-perturbation-deg 20", "--rig-rotation-perturbation-deg: value 20"},
      {"--encoder-noise-deg -0.5", "--encoder-noise-deg: value -0.5"},
      {"--terrain plane --plane-slope-deg 50", "--plane-slope-deg: value 50"},
      {"--plane-slope-deg 5",
       "--plane-slope-deg, --plane-uphill-azimuth-deg: need --terrain plane"},
      {"--texture " + tex + " --texture-rows 9:3", "--texture-rows=9:3: must be FIRST:LAST"},
      {"--texture " + tex + " --texture-rows 2:8",
       "--texture-rows=2:8: --texture " + tex + ": rows 2:8: row 2 has transparent (sky) pixels"},
      {"--texture " + tex + " --texture-rows 4:12",
       "--texture-rows=4:12: --texture " + tex + ": rows 4:12 outside the image's 12 rows"},
      {"--texture " + tex + " --texture-resolution-m 0.00001",
       "--texture-resolution-m=1e-05: 1600001 texels over the 16 m terrain, more than 16383"},
  };
  // All at once (each run is mostly the binary's start-up), each with its own output folder.
  std::string script;
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string k = dir + "/" + std::to_string(i);
    // Appended piece by piece (GCC 12's -Wrestrict misfires on one long concatenation).
    script += "(";
    script += TERRANAV_CLI;
    script += " simulate lander --extent-m 16 --image-size-px 32 -o " + k + ".out ";
    script += cases[i].args;
    script += " >" + k + ".log 2>&1; echo $? >" + k + ".rc) & ";
  }
  ASSERT_EQ(testing::RunCommand(script + "wait").code, 0);
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string k = dir + "/" + std::to_string(i);
    std::ifstream rc_file(k + ".rc"), log_file(k + ".log");
    int rc = -1;
    rc_file >> rc;
    const std::string log((std::istreambuf_iterator<char>(log_file)), {});
    EXPECT_EQ(rc, 2) << cases[i].args << "\n" << log;
    EXPECT_NE(log.find(cases[i].expect), std::string::npos) << cases[i].args << "\n" << log;
    EXPECT_EQ(log.find("pair 1/"), std::string::npos) << cases[i].args << ": rendering started";
    EXPECT_FALSE(std::filesystem::exists(k + ".out")) << cases[i].args;
  }
}

// Without --texture-rows the opaque rows of an RGBA texture are used (here by `simulate terrain`,
// which shares the option parser): the dataset's albedo is those rows.
TEST(SimulateLanderCli, TextureRowsFromTheAlphaChannel) {
  const std::string dir = testing::TempDir();
  const std::string tex = TestTexture(dir);
  const testing::CommandResult r = Cli("simulate terrain --terrain plane --extent-m 4 --texture " +
                                       tex + " -o " + dir + "/t 2>&1");
  ASSERT_EQ(r.code, 0) << r.out;
  const Image<uint8_t> albedo = ReadGray8(dir + "/t/truth/albedo.png");
  const Image<uint8_t> grey = ReadGray8(tex);
  ASSERT_EQ(albedo.width(), 16);  // one copy spanning the terrain (no --texture-resolution-m)
  ASSERT_EQ(albedo.height(), 8);  // rows 4-11
  for (int y = 0; y < 8; ++y) {
    for (int x = 0; x < 16; ++x) EXPECT_EQ(albedo(x, y), grey(x, y + 4)) << x << "," << y;
  }
}

}  // namespace
}  // namespace terranav
