// Middlebury stereo pairs of ../shared/data with their ground truth (scale factors from
// data/README.md), the bad-pixel metrics of Scharstein & Szeliski 2003, and OpenCV's StereoSGBM
// run with the settings, for the realdata tests.
#pragma once

#include <string>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo::middlebury {

struct Scene {
  std::string name;
  Image<uint8_t> left, right;  // grey
  Image<float> gt;             // [px]; NaN where unknown
  int num_disparities = 0;     // multiple of 16 covering the ground truth
};

// Every Middlebury scene of the data folder. aloe_half: aloe at half size (GT / 2).
std::vector<Scene> LoadAll(const std::string& data_dir, bool aloe_half);

struct Metrics {
  double bad1_all = 0;     // share of GT pixels with |d - gt| > 1 or no disparity
  double bad2_all = 0;     // the same for 2 px
  double density = 0;      // share of GT pixels with a disparity
  double bad2_output = 0;  // share of GT pixels with a disparity whose error exceeds 2 px
};

// disparity: [px], +inf or NaN where invalid.
Metrics Evaluate(ImageView<const float> disparity, ImageView<const float> gt);

// OpenCV StereoSGBM (blockSize 5, P1 = 8*5*5, P2 = 32*5*5, uniqueness 10, speckle 100/2, other
// settings at their defaults), mode cv::StereoSGBM::MODE_SGBM_3WAY or MODE_SGBM.
Image<float> RunOpenCvSgbm(const Image<uint8_t>& left, const Image<uint8_t>& right,
                           int min_disparity, int num_disparities, int mode);

Image<float> RunTerranav(const Image<uint8_t>& left, const Image<uint8_t>& right,
                         StereoMatcherOptions options, Backend backend);

}  // namespace terranav::stereo::middlebury
