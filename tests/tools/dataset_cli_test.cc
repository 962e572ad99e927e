// Pipeline commands read a simulated dataset's observations only (README.md, "Naming rule" and
// "Simulated dataset"): a dataset is copied, truth.json and truth/ are removed from the copy (root
// ignores permissions, so the truth is deleted rather than made unreadable), and every command that
// consumes a dataset runs on both: the dataset reader, `terranav stereo` on a pair with the
// manifest's nominal rig, and `terranav horizon detect` on a raw view. The outputs must be
// byte-identical.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "terranav/core/dataset.h"
#include "terranav/core/json_io.h"
#include "testing/data.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

using CliRun = terranav::testing::CommandResult;

CliRun Exec(const std::string& args) {
  const std::string cmd = std::string(TERRANAV_CLI) + " " + args;
  return terranav::testing::RunCommand(cmd);
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// The dataset under base/name, and a copy under base/name_observed without truth.json and truth/.
// Returns false (after a visible skip) when there is no EGL context to simulate with.
bool MakeDatasetAndCopy(const std::string& base, const std::string& name,
                        const std::string& simulate_args) {
  const std::string dir = base + "/" + name;
  const CliRun r = Exec("simulate " + simulate_args + " -o " + dir);
  const char* require = std::getenv("TERRANAV_REQUIRE_EGL");
  if (r.code == 4 && !(require && std::string(require) == "1")) return false;
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(fs::exists(dir + "/truth.json"));
  EXPECT_TRUE(fs::is_directory(dir + "/truth"));
  const std::string copy = dir + "_observed";
  fs::copy(dir, copy, fs::copy_options::recursive);
  fs::remove(copy + "/truth.json");
  fs::remove_all(copy + "/truth");
  return r.code == 0;
}

// Runs `terranav stereo` on a pair of dataset d with its manifest's rig; returns the outputs.
std::string StereoOutputs(const DatasetManifest& d, const std::string& left,
                          const std::string& right, const std::string& out) {
  fs::create_directories(out);
  WriteRigJson(out + "/rig.json", d.rig);
  const CliRun r = Exec("stereo " + left + " " + right + " --rig " + out + "/rig.json -o " + out +
                        "/disp.pfm --num-disparities 32 --png " + out + "/disp.png --points " +
                        out + "/cloud.ply");
  EXPECT_EQ(r.code, 0) << r.out;
  return Bytes(out + "/disp.pfm") + Bytes(out + "/disp.png") + Bytes(out + "/cloud.ply");
}

std::string HorizonOutputs(const DatasetManifest& d, const std::string& image,
                           const std::string& out) {
  fs::create_directories(out);
  WriteCameraJson(out + "/camera.json", d.rig.left);
  const CliRun r = Exec("horizon detect " + image + " --camera " + out + "/camera.json -o " + out +
                        "/curve.csv --png " + out + "/overlay.png");
  EXPECT_EQ(r.code, 0) << r.out;
  return Bytes(out + "/curve.csv") + Bytes(out + "/overlay.png");
}

TEST(DatasetWithoutTruth, LanderPipelineOutputsAreIdentical) {
  const std::string base = testing::TempDir();
  if (!MakeDatasetAndCopy(
          base, "lander",
          "lander --seed 3 --extent-m 16 --posting-m 0.05 --image-size-px 96 --rings 1")) {
    GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 makes this a failure)";
  }
  const DatasetManifest with = ReadDatasetManifest(base + "/lander");
  const DatasetManifest without = ReadDatasetManifest(base + "/lander_observed");
  ASSERT_EQ(with.pairs.size(), without.pairs.size());
  ASSERT_FALSE(without.pairs.empty());
  EXPECT_EQ(Bytes(with.pairs[0].left_image), Bytes(without.pairs[0].left_image));
  const std::string a =
      StereoOutputs(with, with.pairs[0].left_image, with.pairs[0].right_image, base + "/out_with");
  const std::string b = StereoOutputs(without, without.pairs[0].left_image,
                                      without.pairs[0].right_image, base + "/out_without");
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "terranav stereo differs without the truth";
}

TEST(DatasetWithoutTruth, TraversePipelineOutputsAreIdentical) {
  const std::string base = testing::TempDir();
  if (!MakeDatasetAndCopy(
          base, "traverse",
          "traverse --seed 3 --extent-m 16 --posting-m 0.05 --width-px 128 --height-px 96 "
          "--duration-s 0.5 --path-xy-m '0,-3;1,0'")) {
    GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 makes this a failure)";
  }
  const DatasetManifest with = ReadDatasetManifest(base + "/traverse");
  const DatasetManifest without = ReadDatasetManifest(base + "/traverse_observed");
  ASSERT_EQ(with.frames.size(), 2u);
  ASSERT_EQ(without.frames.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(with.frames[i].odometry.heading_rad, without.frames[i].odometry.heading_rad);
    EXPECT_EQ(with.frames[i].time_s, without.frames[i].time_s);
  }
  EXPECT_EQ(Bytes(base + "/traverse/odometry.csv"),
            Bytes(base + "/traverse_observed/odometry.csv"));
  const auto& fw = with.frames[1];
  const auto& fo = without.frames[1];
  const std::string a = StereoOutputs(with, fw.left_image, fw.right_image, base + "/stereo_with");
  const std::string b =
      StereoOutputs(without, fo.left_image, fo.right_image, base + "/stereo_without");
  EXPECT_FALSE(a.empty());
  EXPECT_TRUE(a == b) << "terranav stereo differs without the truth";
  const std::string c = HorizonOutputs(with, fw.left_image, base + "/horizon_with");
  const std::string d = HorizonOutputs(without, fo.left_image, base + "/horizon_without");
  EXPECT_FALSE(c.empty());
  EXPECT_TRUE(c == d) << "terranav horizon detect differs without the truth";
}

TEST(DatasetWithoutTruth, ViewAndTerrainManifestsRead) {
  const std::string base = testing::TempDir();
  if (!MakeDatasetAndCopy(
          base, "view",
          "view --seed 3 --extent-m 16 --posting-m 0.05 --rover-x-m 2 --rover-y-m 1")) {
    GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 makes this a failure)";
  }
  const DatasetManifest v = ReadDatasetManifest(base + "/view_observed");
  EXPECT_EQ(v.scenario, "view");
  EXPECT_NEAR(v.rover_command.heading_rad, 60 * M_PI / 180, 1e-12);
  EXPECT_EQ(Bytes(v.operator_view_image), Bytes(base + "/view/operator_view.png"));
  ASSERT_TRUE(MakeDatasetAndCopy(base, "terrain", "terrain --seed 3 --extent-m 8"));
  EXPECT_EQ(ReadDatasetManifest(base + "/terrain_observed").scenario, "terrain");
}

}  // namespace
}  // namespace terranav
