// Stereo rectification (Bouguet's method through OpenCV's cv::stereoRectify and
// cv::initUndistortRectifyMap): both views are resampled so that epipolar lines are image rows,
// x_right = x_left - d. The rectified rig (focal length, principal points, baseline, OpenCV's Q
// matrix) is written as JSON; a rig that is already rectified is passed through unchanged.
#pragma once

#include <Eigen/Core>
#include <string>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"

namespace terranav::stereo {

// The geometry of a rectified pair. Depth from disparity d: Z = f * B / (d - (cx_left - cx_right)).
struct RectifiedRig {
  int width = 0, height = 0;  // [px]
  double f_px = 0;            // focal length of both rectified views [px]
  double cx_left_px = 0, cx_right_px = 0, cy_px = 0;
  double baseline_m = 0;
  // OpenCV's disparity-to-depth matrix: [X Y Z W]^T = Q [x y d 1]^T, point = (X, Y, Z) / W, in
  // the rectified left camera frame.
  Eigen::Matrix4d Q = Eigen::Matrix4d::Zero();
  // Rotation from the original left camera frame to the rectified one (OpenCV's R1).
  Eigen::Matrix3d rectified_from_left = Eigen::Matrix3d::Identity();

  std::string ToJson() const;
  static RectifiedRig FromJsonText(const std::string& text, const std::string& source);
  // Q from the other fields.
  void UpdateQ();
};

struct RectifyOptions {
  // cv::stereoRectify's alpha in [0, 1]: 0 keeps only valid pixels (zoomed in), 1 keeps all.
  double alpha = 0.0;
  // Tolerances under which a rig counts as already rectified (IsRectified).
  double rectified_rotation_tol_rad = 1e-6;
  double rectified_offset_tol = 1e-6;  // |t_y|, |t_z| relative to |t_x|; |fx - fy|, |cy| diffs [px]
};

// The library's one test for "already rectified" (the matcher's StereoRectifier and the
// simulator's RenderStereo both use it): no distortion, a relative rotation of at most
// rectified_rotation_tol_rad, a baseline along x (|t_y|, |t_z| <= rectified_offset_tol * |t_x|,
// right camera at +x), focal lengths and cy equal within rectified_offset_tol px, equal sizes; cx
// may differ (a constant disparity offset, RectifiedRig::cx_right_px). Tolerance rule: treating
// such a rig as rectified moves an epipolar line by at most about f * 1e-6 + d * 1e-6 px (1e-3 px
// at f = 1000 px), far below the matcher's 1/16 px disparity step, while a rig whose pose went
// through float arithmetic (a product of rotations that should cancel) still counts; exact
// equality would send such rigs through a needless resampling (or re-rendering).
bool IsRectified(const StereoRig& rig, const RectifyOptions& options = {});

// The rectified geometry of a rig (Bouguet's method, cv::stereoRectify with
// CALIB_ZERO_DISPARITY, so cx_left_px == cx_right_px unless the rig passes through), without the
// resampling maps: what StereoRectifier uses, and what the simulator renders its rectified views
// with. Both rectified views share the orientation rectified_from_left (the right one's is
// rectified_from_left * left_from_right). Throws as StereoRectifier does.
RectifiedRig ComputeRectifiedRig(const StereoRig& rig, const RectifyOptions& options = {});

class StereoRectifier {
 public:
  // Throws InvalidArgument for an invalid rig (StereoRig::Validate) or different image sizes.
  explicit StereoRectifier(const StereoRig& rig, const RectifyOptions& options = {});

  bool passthrough() const { return passthrough_; }  // the rig was already rectified
  const RectifiedRig& rectified() const { return rectified_; }

  // Resamples (bilinear) a pair of the rig's size; throws InvalidArgument naming the sizes when
  // they do not match the rig. Grey or colour (same channels in and out).
  void Rectify(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
               Image<uint8_t>& left_out, Image<uint8_t>& right_out) const;

 private:
  StereoRig rig_;
  bool passthrough_ = false;
  RectifiedRig rectified_;
  Image<float> map_left_x_, map_left_y_, map_right_x_, map_right_y_;
};

}  // namespace terranav::stereo
