// terranav odometry end to end: the KITTI track CSV and PNG, a truth-free copy of a simulated
// traverse giving the same track CSV, and bad input (no input, both inputs, a wrong extension, an
// unknown feature type, a folder without calib.txt, an image of another size, a single frame, a
// black frame): exit codes, one clear line, no output left behind, lost frames reported.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "terranav/nav/track.h"
#include "testing/data.h"

namespace {

namespace fs = std::filesystem;
using terranav::testing::RunCommand;
using terranav::testing::TempDir;

terranav::testing::CommandResult Exec(const std::string& args) {
  return RunCommand(std::string(TERRANAV_CLI) + " " + args);
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

std::string Kitti() { return terranav::testing::DataDir() + "/kitti-odometry-seq06-vs1"; }

// A copy of the first `frames` KITTI frames (calib.txt and the images).
std::string KittiCopy(const std::string& name, int frames) {
  const std::string dir = TempDir() + "/" + name;
  fs::create_directories(dir + "/image_l");
  fs::create_directories(dir + "/image_r");
  fs::copy_file(Kitti() + "/calib.txt", dir + "/calib.txt");
  for (int i = 0; i < frames; ++i) {
    char n[32];
    std::snprintf(n, sizeof(n), "%06d.png", i);
    fs::copy_file(Kitti() + "/image_l/" + n, dir + "/image_l/" + n);
    fs::copy_file(Kitti() + "/image_r/" + n, dir + "/image_r/" + n);
  }
  return dir;
}

TEST(OdometryCli, KittiTrackCsvAndPng) {
  TN_REQUIRE_DATA_DIR();
  const std::string dir = KittiCopy("k5", 5);
  fs::copy_file(Kitti() + "/poses.txt", dir + "/poses.txt");
  const std::string out = TempDir();
  const auto r =
      Exec("odometry --kitti " + dir + " -o " + out + "/track.csv --png " + out + "/track.png");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("5 frames, 4 tracked, 0 lost"), std::string::npos) << r.out;
  const auto rows = terranav::nav::ReadTrackCsv(out + "/track.csv");
  ASSERT_EQ(rows.size(), 5u);
  EXPECT_EQ(rows[0].status, "vo_first");
  EXPECT_EQ(rows[0].y_m, 0.0);
  for (size_t i = 1; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].status, "vo_tracked");
    // KITTI's site frame: y is the first camera's forward axis; the car drives about 1.2 m a frame.
    EXPECT_GT(rows[i].y_m - rows[i - 1].y_m, 1.0);
    EXPECT_GT(rows[i].sigma_x_m, 0);
    EXPECT_GE(rows[i].sigma_y_m, rows[i - 1].sigma_y_m);
  }
  EXPECT_FALSE(cv::imread(out + "/track.png").empty());
}

TEST(OdometryCli, BadInputExitCodesAndNoOutput) {
  TN_REQUIRE_DATA_DIR();
  const std::string out = TempDir();
  const std::string csv = out + "/t.csv";
  auto expect_fails = [&](const std::string& args, int code, const std::string& words) {
    const auto r = Exec("odometry " + args);
    EXPECT_EQ(r.code, code) << args << ": " << r.out;
    EXPECT_NE(r.out.find(words), std::string::npos) << args << ": " << r.out;
    EXPECT_FALSE(fs::exists(csv)) << args;
  };
  expect_fails("-o " + csv, 2, "either a dataset MANIFEST");
  expect_fails("--kitti " + Kitti() + " " + Kitti() + " -o " + csv, 2, "not both");
  expect_fails("--kitti " + Kitti() + " -o " + out + "/t.txt", 2, ".txt");
  expect_fails("--kitti " + Kitti() + " -o " + csv + " --features surf", 2, "surf");
  const std::string no_calib = KittiCopy("nocalib", 2);
  fs::remove(no_calib + "/calib.txt");
  expect_fails("--kitti " + no_calib + " -o " + csv, 3, "calib.txt");
  const std::string sizes = KittiCopy("sizes", 3);
  const cv::Mat small = cv::imread(sizes + "/image_r/000002.png", cv::IMREAD_GRAYSCALE);
  cv::Mat half;
  cv::resize(small, half, cv::Size(small.cols / 2, small.rows / 2));
  cv::imwrite(sizes + "/image_r/000002.png", half);
  expect_fails("--kitti " + sizes + " -o " + csv, 3, "000002.png: image is 613x185");
  const std::string missing = KittiCopy("missing", 3);
  fs::remove(missing + "/image_r/000001.png");
  expect_fails("--kitti " + missing + " -o " + csv, 3, "left images but");
}

TEST(OdometryCli, OneFrameAndABlackFrame) {
  TN_REQUIRE_DATA_DIR();
  const std::string out = TempDir();
  const std::string one = KittiCopy("one", 1);
  auto r = Exec("odometry --kitti " + one + " -o " + out + "/one.csv");
  ASSERT_EQ(r.code, 0) << r.out;
  auto rows = terranav::nav::ReadTrackCsv(out + "/one.csv");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].status, "vo_first");
  const std::string black = KittiCopy("black", 4);
  const cv::Mat img = cv::imread(black + "/image_l/000002.png", cv::IMREAD_GRAYSCALE);
  cv::imwrite(black + "/image_l/000002.png", cv::Mat::zeros(img.size(), CV_8U));
  r = Exec("odometry --kitti " + black + " -o " + out + "/black.csv");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("frame 2 lost: too few keypoints"), std::string::npos) << r.out;
  rows = terranav::nav::ReadTrackCsv(out + "/black.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[2].status, "vo_lost");
  EXPECT_EQ(rows[2].y_m, rows[1].y_m);  // held, no jump
  EXPECT_EQ(rows[3].status, "vo_tracked");
  // Frame 3 is matched with frame 1 across the gap: two steps of about 1.2 m.
  EXPECT_NEAR(rows[3].y_m - rows[1].y_m, 2.4, 0.2);
}

TEST(OdometryCli, TruthFreeCopyGivesTheSameTrack) {
  const std::string base = TempDir();
  const std::string dir = base + "/traverse";
  const auto sim = Exec(
      "simulate traverse --seed 4 --extent-m 16 --posting-m 0.05 --width-px 192 --height-px 144 "
      "--duration-s 2 --path-xy-m '0,-3;1,0' -o " +
      dir);
  const char* require = std::getenv("TERRANAV_REQUIRE_EGL");
  if (sim.code == 4 && !(require && std::string(require) == "1")) {
    GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 makes this a failure)";
  }
  ASSERT_EQ(sim.code, 0) << sim.out;
  const std::string copy = base + "/observed";
  fs::copy(dir, copy, fs::copy_options::recursive);
  fs::remove(copy + "/truth.json");
  fs::remove_all(copy + "/truth");
  const auto a = Exec("odometry " + dir + " -o " + base + "/a.csv --png " + base + "/a.png");
  const auto b =
      Exec("odometry " + copy + "/manifest.json -o " + base + "/b.csv --png " + base + "/b.png");
  ASSERT_EQ(a.code, 0) << a.out;
  ASSERT_EQ(b.code, 0) << b.out;
  EXPECT_FALSE(Bytes(base + "/a.csv").empty());
  EXPECT_EQ(Bytes(base + "/a.csv"), Bytes(base + "/b.csv"));
  // The drawings differ: only the dataset with truth.json has the truth drawn.
  EXPECT_NE(Bytes(base + "/a.png"), Bytes(base + "/b.png"));
  EXPECT_EQ(terranav::nav::ReadTrackCsv(base + "/a.csv").size(), 5u);
}

}  // namespace
