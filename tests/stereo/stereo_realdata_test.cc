// Accuracy on every Middlebury scene of ../shared/data against the ground truth, beside OpenCV's
// StereoSGBM (MODE_SGBM_3WAY and MODE_SGBM, the settings) on the same pairs and ranges.
// Metric (Scharstein & Szeliski 2003): bad-2 over all pixels with ground truth, invalid output
// counted bad; also bad-1, density and bad-2 over output pixels. aloe runs at half size (images
// INTER_AREA, ground truth subsampled and halved) in the quick test and at full size in the slow
// one.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/calib3d.hpp>

#include "middlebury.h"
#include "testing/data.h"

namespace terranav::stereo {
namespace {

using middlebury::Metrics;

struct Row {
  std::string method;
  Metrics m;
};

void PrintRow(const std::string& scene, const Row& r) {
  std::printf(
      "  %-14s %-22s bad2_all %6.2f%%  bad1_all %6.2f%%  density %6.2f%%  bad2_out %6.2f%%\n",
      scene.c_str(), r.method.c_str(), 100 * r.m.bad2_all, 100 * r.m.bad1_all, 100 * r.m.density,
      100 * r.m.bad2_output);
}

struct Config {
  std::string name;
  StereoMatcherOptions options;
};

// Runs terranav configurations and both SGBM modes on every scene, prints the table and returns
// the mean bad-2 (all pixels) per method, in the order: configs..., SGBM_3WAY, SGBM.
std::vector<double> RunTable(const std::vector<Config>& configs, bool aloe_half) {
  const auto scenes = middlebury::LoadAll(::terranav::testing::DataDir(), aloe_half);
  std::vector<double> mean(configs.size() + 2, 0.0);
  std::printf("scene          method                 (all = every pixel with ground truth)\n");
  for (const auto& s : scenes) {
    std::vector<Row> rows;
    for (const Config& c : configs) {
      StereoMatcherOptions o = c.options;
      o.num_disparities = s.num_disparities;
      rows.push_back(
          {c.name,
           middlebury::Evaluate(middlebury::RunTerranav(s.left, s.right, o, Backend::kCpu), s.gt)});
    }
    rows.push_back(
        {"opencv SGBM_3WAY",
         middlebury::Evaluate(middlebury::RunOpenCvSgbm(s.left, s.right, 0, s.num_disparities,
                                                        cv::StereoSGBM::MODE_SGBM_3WAY),
                              s.gt)});
    rows.push_back({"opencv SGBM", middlebury::Evaluate(middlebury::RunOpenCvSgbm(
                                                            s.left, s.right, 0, s.num_disparities,
                                                            cv::StereoSGBM::MODE_SGBM),
                                                        s.gt)});
    std::printf("  %s: %dx%d, %d disparities\n", s.name.c_str(), s.left.width(), s.left.height(),
                s.num_disparities);
    for (size_t i = 0; i < rows.size(); ++i) {
      PrintRow(s.name, rows[i]);
      mean[i] += rows[i].m.bad2_all / scenes.size();
    }
  }
  std::printf("mean bad-2 (all pixels) over %zu scenes:\n", scenes.size());
  for (size_t i = 0; i < configs.size(); ++i)
    std::printf("  %-22s %6.2f%%\n", configs[i].name.c_str(), 100 * mean[i]);
  std::printf("  %-22s %6.2f%%\n  %-22s %6.2f%%\n", "opencv SGBM_3WAY", 100 * mean[configs.size()],
              "opencv SGBM", 100 * mean[configs.size() + 1]);
  std::fflush(stdout);
  return mean;
}

// One source, two binaries: the quick test (label realdata) and, with TERRANAV_REALDATA_SLOW, the
// full-size table of several configurations (label slow).
#ifndef TERRANAV_REALDATA_SLOW
TEST(StereoRealdata, DefaultsBeatOpenCvSgbmOnMiddlebury) {
  TN_REQUIRE_DATA_DIR();
  const std::vector<double> mean = RunTable({{"terranav default", StereoMatcherOptions{}}}, true);
  EXPECT_LT(mean[0], mean[1]) << "terranav default vs SGBM_3WAY, mean bad-2 over all GT pixels";
  EXPECT_LT(mean[0], mean[2]) << "terranav default vs SGBM, mean bad-2 over all GT pixels";
}

#else
TEST(StereoRealdataSlow, ConfigurationsFullSize) {
  TN_REQUIRE_DATA_DIR();
  std::vector<Config> configs;
  configs.push_back({"terranav default", StereoMatcherOptions{}});
  StereoMatcherOptions o;
  o.paths = 4;
  configs.push_back({"census9x7 4 paths", o});
  o = {};
  o.paths = 1;  // the papers' left-to-right scan-line DP
  configs.push_back({"census9x7 1 path", o});
  const std::vector<double> mean = RunTable(configs, false);
  EXPECT_LT(mean[0], mean[configs.size()]) << "terranav default vs SGBM_3WAY";
  EXPECT_LT(mean[0], mean[configs.size() + 1]) << "terranav default vs SGBM";
}
#endif

}  // namespace
}  // namespace terranav::stereo
