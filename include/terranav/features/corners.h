// Harris corners (Harris & Stephens 1988) through OpenCV's goodFeaturesToTrack, spread evenly over
// the image by grid buckets (each bucket keeps its own strongest corners, so dim or low-contrast
// parts of a terrain image still get features) and refined to sub-pixel accuracy with
// cv::cornerSubPix (Förstner's gradient-orthogonality estimator).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "terranav/core/image.h"

namespace terranav::features {

struct CornerOptions {
  int max_corners = 1500;  // most corners in the whole image, shared equally by the buckets
  int grid_cols = 8;       // buckets across, >= 1
  int grid_rows = 8;       // buckets down, >= 1
  // Harris response threshold relative to the strongest response of each bucket, in (0, 1).
  double quality_level = 0.01;
  double min_distance_px = 6;     // [px] > 0, between two corners
  int block_size_px = 5;          // [px] odd >= 3: the structure tensor's window
  double harris_k = 0.04;         // Harris' k, in (0, 0.25)
  int subpix_half_window_px = 4;  // [px] >= 1: cv::cornerSubPix's half window (9x9 by default)
  // [px] >= 0: no corner closer to the border (the matcher's NCC window must fit around it).
  int border_px = 12;
  void Validate() const;  // throws InvalidArgument naming the field, the value and the rule
};

// Sub-pixel corner positions (pixel (0, 0) is the centre of the top-left pixel), bucket by bucket
// in row-major order, strongest first within a bucket. An image too small for the border gives
// none.
std::vector<Eigen::Vector2d> DetectHarrisCorners(ImageView<const uint8_t> image,
                                                 const CornerOptions& options = {});

}  // namespace terranav::features
