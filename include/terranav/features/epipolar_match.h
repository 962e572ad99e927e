// Left-right corner matching for a stereo rig whose pose is known only approximately (the nominal
// design): candidates lie in a band around the epipolar segment that the nominal rig predicts
// (between the point at infinity and the point at the nearest depth), are scored by normalised
// cross-correlation (the lander paper, SPEC.md 1.1) and kept only as mutual best matches.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"

namespace terranav::features {

struct EpipolarMatchOptions {
  int window_px = 11;    // [px] odd >= 3: the NCC window's side
  double min_ncc = 0.8;  // in (-1, 1]: weaker best matches are dropped
  // The supported error of the nominal rig: the band around the predicted epipolar segment is
  // band_margin_px + f * tan(max_rotation_error_rad) + f * max_translation_error_m /
  // min_depth_m wide on each side (f the right camera's larger focal length). A rotation error
  // of the nominal rig moves a right-image point by up to about f times the angle, a translation
  // error by f times its size over the depth. The defaults support twice the simulator's default
  // perturbations (0.5 deg and 5 mm, sim/scenario.h LanderOptions): 28 px at the 384 px lander.
  double max_rotation_error_rad = 1.0 * 3.14159265358979323846 / 180;
  double max_translation_error_m = 0.01;  // [m] >= 0
  double band_margin_px = 2;  // [px] >= 0: the corners' own localisation error, both images
  // [m] > 0: the nearest scene depth (left camera z) the segment reaches; 1 m lies below the
  // lander's nearest ground (about 2 m along the optical axis from a 1.5 m mast at 1.3 m range).
  double min_depth_m = 1.0;
  void Validate() const;
};

struct Correspondence {
  Eigen::Vector2d left_px, right_px;
  double ncc = 0;
};

// Half-width of the band [px] for these options and rig (the formula above).
double EpipolarBandHalfWidthPx(const StereoRig& nominal_rig, const EpipolarMatchOptions& options);

// Matches corners of the left image (left_corners) with corners of the right image
// (right_corners). Pixel coordinates are the images' own (with their distortion); the band is
// computed on undistorted rays. Deterministic: the order of the left corners.
std::vector<Correspondence> MatchEpipolarNcc(ImageView<const uint8_t> left,
                                             ImageView<const uint8_t> right,
                                             const std::vector<Eigen::Vector2d>& left_corners,
                                             const std::vector<Eigen::Vector2d>& right_corners,
                                             const StereoRig& nominal_rig,
                                             const EpipolarMatchOptions& options = {});

}  // namespace terranav::features
