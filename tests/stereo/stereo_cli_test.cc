// End-to-end tests of `terranav stereo`: outputs on a synthetic pair with known disparities,
// colour input, point cloud through a rig, and bad input (different sizes, unreadable file,
// disparity range wider than the image, rig of another size) -> clear message, exit code, no file.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "stereo_scenes.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "testing/data.h"

namespace terranav::stereo {
namespace {

std::string Binary() {
  const char* dir = std::getenv("TERRANAV_BINARY_DIR");
  return std::string(dir != nullptr ? dir : TERRANAV_BINARY_DIR_DEFAULT) + "/tools/terranav";
}

using CliRun = terranav::testing::CommandResult;

CliRun Exec(const std::string& args) {
  const std::string cmd = Binary() + " stereo " + args;
  return terranav::testing::RunCommand(cmd);
}

class StereoCli : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::exists(Binary())) << Binary();
    dir_ = ::terranav::testing::TempDir();
    scene_ = scenes::Step(160, 90, 5, 17, 60, 110, 20, 70);
    WriteImage(dir_ + "/l.png", scene_.left);
    WriteImage(dir_ + "/r.png", scene_.right);
  }
  std::string dir_;
  scenes::SyntheticPair scene_;
};

// The naming rule (README.md "Naming rule"): names from before it still work for one release,
// hidden from --help, with one deprecation line each on stderr.
TEST_F(StereoCli, OldOptionNamesStillWorkWithADeprecationLine) {
  const std::string right = dir_ + "/old_dr.pfm";
  std::filesystem::remove(right);
  const CliRun r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + dir_ + "/old_d.pfm --right-out " +
                        right + " --min-disparity 0 --num-disparities 32 --backend cpu");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::filesystem::exists(right));
  EXPECT_NE(r.out.find(
                "terranav: --right-out is deprecated and will be removed; use --right-disparity\n"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("--min-disparity is deprecated and will be removed; use --min-disparity-px"),
            std::string::npos)
      << r.out;
  const CliRun help = Exec("--help");
  EXPECT_NE(help.out.find("--right-disparity"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("--right-out"), std::string::npos) << help.out;
  EXPECT_EQ(help.out.find("--rectified-out"), std::string::npos) << help.out;
}

TEST_F(StereoCli, WritesPfmPreviewAndJson) {
  const CliRun r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + dir_ +
                        "/d.pfm --right-disparity " + dir_ + "/dr.pfm --png " + dir_ +
                        "/p.png --min-disparity-px 0 --num-disparities 32 --backend cpu --json");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_EQ(r.out.find("deprecated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"density\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"timing_ms\""), std::string::npos) << r.out;
  const Image<float> d = ReadPfm(dir_ + "/d.pfm");
  ASSERT_EQ(d.width(), 160);
  ASSERT_EQ(d.height(), 90);
  long long n = 0, good = 0, inf = 0;
  for (int y = 5; y < 85; ++y)
    for (int x = 40; x < 150; ++x) {
      if (scene_.occluded(x, y)) continue;
      ++n;
      inf += std::isinf(d(x, y));
      good += std::abs(d(x, y) - scene_.disparity(x, y)) <= 1.0f;
    }
  EXPECT_GT(static_cast<double>(good) / n, 0.95);
  long long occluded_inf = 0, occluded = 0;
  for (int y = 25; y < 65; ++y)
    for (int x = 0; x < 160; ++x)
      if (scene_.occluded(x, y)) {
        ++occluded;
        occluded_inf += std::isinf(d(x, y)) && d(x, y) > 0;
      }
  EXPECT_GT(static_cast<double>(occluded_inf) / occluded, 0.8);  // +inf marks invalid
  const Image<float> dr = ReadPfm(dir_ + "/dr.pfm");
  EXPECT_EQ(dr.width(), 160);
  const Image<uint8_t> png = ReadImage8(dir_ + "/p.png");
  EXPECT_EQ(png.channels(), 3);
  EXPECT_EQ(png.width(), 160);
  EXPECT_GT(png.height(), 90);  // the legend below the map
}

// --num-disparities up to 512 (the lander's innermost ring at 1024 px spans about 280 px): a
// plane at 270 to 288 px is matched over [0, 320); 528 is refused while parsing (exit 2).
TEST_F(StereoCli, SpansAbove256) {
  const auto wide = scenes::SlantedPlane(352, 24, 270.0, 0.05, 0.02);
  WriteImage(dir_ + "/lw.png", wide.left);
  WriteImage(dir_ + "/rw.png", wide.right);
  const std::string pair = dir_ + "/lw.png " + dir_ + "/rw.png -o " + dir_ + "/dw.pfm";
  CliRun r = Exec(pair + " --num-disparities 320 --backend cpu");
  ASSERT_EQ(r.code, 0) << r.out;
  const Image<float> d = ReadPfm(dir_ + "/dw.pfm");
  ASSERT_EQ(d.width(), 352);
  long long n = 0, good = 0;
  for (int y = 5; y < 19; ++y)
    for (int x = 300; x < 346; ++x) {
      ++n;
      good += std::abs(d(x, y) - wide.disparity(x, y)) <= 1.0f;
    }
  EXPECT_GT(static_cast<double>(good) / n, 0.95);
  std::filesystem::remove(dir_ + "/dw.pfm");
  r = Exec(pair + " --num-disparities 528 --backend cpu");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--num-disparities"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("528: must be in [16, 512]"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/dw.pfm"));
  EXPECT_NE(Exec("--help").out.find("multiple of 16 in [16, 512]"), std::string::npos);
}

TEST_F(StereoCli, ColourInputAndPointCloudThroughARig) {
  Image<uint8_t> lc(160, 90, 3), rc(160, 90, 3);
  for (int y = 0; y < 90; ++y)
    for (int x = 0; x < 160; ++x)
      for (int c = 0; c < 3; ++c) {
        lc(x, y, c) = scene_.left(x, y);
        rc(x, y, c) = scene_.right(x, y);
      }
  WriteImage(dir_ + "/lc.png", lc);
  WriteImage(dir_ + "/rc.png", rc);
  StereoRig rig;
  rig.left.width = 160;
  rig.left.height = 90;
  rig.left.fx = rig.left.fy = 200;
  rig.left.cx = 80;
  rig.left.cy = 45;
  rig.right = rig.left;
  rig.right_from_left = Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.2, 0, 0));
  WriteRigJson(dir_ + "/rig.json", rig);
  const CliRun r = Exec(dir_ + "/lc.png " + dir_ + "/rc.png -o " + dir_ + "/dc.pfm --rig " + dir_ +
                        "/rig.json --points " + dir_ +
                        "/c.ply --num-disparities 32 --max-range-m 20 --timing --backend cpu");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("timing:"), std::string::npos) << r.out;
  const std::string ply = ReadFileToString(dir_ + "/c.ply");
  EXPECT_EQ(ply.rfind("ply\n", 0), 0u);
  // Background Z = 200 * 0.2 / 5 = 8 m, front 200 * 0.2 / 17 = 2.35 m: both inside 20 m.
  EXPECT_NE(ply.find("element vertex "), std::string::npos);
}

TEST_F(StereoCli, BadInputFailsCleanlyWithoutOutput) {
  const std::string out = dir_ + "/bad.pfm";
  WriteImage(dir_ + "/small.png", Image<uint8_t>(100, 90, 1, 5));
  CliRun r = Exec(dir_ + "/l.png " + dir_ + "/small.png -o " + out + " --num-disparities 32");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("160x90"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = Exec(dir_ + "/l.png " + dir_ + "/missing.png -o " + out);
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("missing.png"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + out + " --num-disparities 176 --backend cpu");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("wider than the image"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + out + " --num-disparities 70");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("num_disparities=70"), std::string::npos) << r.out;

  StereoRig rig;
  rig.left.width = 640;
  rig.left.height = 480;
  rig.left.fx = rig.left.fy = 500;
  rig.left.cx = 320;
  rig.left.cy = 240;
  rig.right = rig.left;
  rig.right_from_left = Rigid3d(Eigen::Matrix3d::Identity(), Eigen::Vector3d(-0.2, 0, 0));
  WriteRigJson(dir_ + "/rig640.json", rig);
  r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + out + " --num-disparities 32 --rig " + dir_ +
           "/rig640.json");
  EXPECT_NE(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("640x480"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out));

  r = Exec(dir_ + "/l.png " + dir_ + "/r.png -o " + dir_ +
           "/no/such/dir/d.pfm --num-disparities 32");
  // An output folder that does not exist is a bad argument, found before any work.
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("does not exist"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace terranav::stereo
