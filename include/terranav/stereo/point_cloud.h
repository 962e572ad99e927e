// Disparity -> 3D points through the rectified rig's Q matrix (OpenCV's reprojectImageTo3D
// convention), limited to a maximum range, with the 3x3 morphological outlier filter of the rover
// localization paper (Matthies-style stereo on a 1388x1038 rover camera, points within 30 m): a
// morphological opening of the valid-disparity mask, which removes isolated points and one- or
// two-pixel-wide slivers at depth edges. PLY output (binary little endian, colour per point).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/stereo/rectify.h"

namespace terranav::stereo {

struct PointCloudOptions {
  double max_range_m = 30.0;         // (0, inf) distance from the left camera centre [m]
  bool morphological_filter = true;  // 3x3 opening of the valid mask before reprojection
  void Validate() const;
};

struct PointCloud {
  std::vector<Eigen::Vector3f> points_m;    // rectified left camera frame [m]
  std::vector<std::array<uint8_t, 3>> rgb;  // colour of each point
  std::vector<std::array<int, 2>> pixels;   // (x, y) of each point in the left image
};

// 3x3 morphological opening of the validity mask (invalid = kInvalidDisparityQ4) in place.
void MorphologicalOpen3x3(ImageView<int16_t> disparity_q4);

// colour: the left image, grey (1 channel) or BGR/BGRA (3/4), same size; empty: white points.
PointCloud DisparityToPointCloud(ImageView<const int16_t> disparity_q4, const RectifiedRig& rig,
                                 ImageView<const uint8_t> colour,
                                 const PointCloudOptions& options = {});

// Binary little-endian PLY with x y z (float) and red green blue (uchar); written atomically.
void WritePly(const std::string& path, const PointCloud& cloud);

}  // namespace terranav::stereo
