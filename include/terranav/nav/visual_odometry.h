// Stereo visual odometry (rover paper, SPEC.md 2.2): keypoints (ORB or SIFT, bucketed), depth by
// left-right matching along the rectified rows or from a dense disparity map, mutual matches to
// the previous frame, RANSAC on a homography (the paper's) and the rigidity of 3D distances, then
// 3D-3D RANSAC (Kabsch/Umeyama 1991 on minimal sets) and a Ceres refinement of the reprojection
// error in both current images, with its covariance (ceres::Covariance).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"

namespace terranav::nav {

enum class FeatureType { kOrb, kSift };
std::string FeatureTypeName(FeatureType type);       // "orb", "sift"
FeatureType ParseFeatureType(const std::string& s);  // throws InvalidArgument

// Where a keypoint's depth comes from.
enum class DepthSource {
  kStereoMatch,   // descriptor match in the right image along the row band, then a sub-pixel
                  // SAD refinement of the disparity
  kDisparityMap,  // the dense disparity map given with the frame (StereoMatcher output)
};
std::string DepthSourceName(DepthSource source);     // "stereo-match", "disparity-map"
DepthSource ParseDepthSource(const std::string& s);  // throws InvalidArgument

struct VisualOdometryOptions {
  FeatureType features = FeatureType::kOrb;  // ORB for speed (README.md, "Visual odometry")
  // Depth from the dense disparity map by default: on KITTI seq06 with ORB, 1.33 % translation
  // error against 2.22 % for left-right keypoint matching (one refinement round: 3.35 % against
  // 4.16 %; tests/nav/nav_kitti_test.cc, DepthSourcesCompared), and the rover computes that map
  // anyway for its terrain (SPEC.md 2.1).
  DepthSource depth = DepthSource::kDisparityMap;
  // Bucketing: the image is cut into buckets_x x buckets_y cells and the keypoints of strongest
  // response are kept, at most per_bucket in each, so that motion is constrained from every part
  // of the view rather than from the one most textured patch.
  int buckets_x = 12, buckets_y = 6;  // [1, 64]
  int per_bucket = 16;                // [1, 1000]
  int fast_threshold = 10;            // ORB's FAST threshold, grey levels [1, 100]
  // Left-right matching (kStereoMatch): candidates within row_band_px of the left row and
  // disparity in [min_disparity_px, max_disparity_px]; the best descriptor distance must be below
  // max_descriptor_distance (ORB: Hamming bits of 256) or max_sift_distance (SIFT: L2), and
  // beat the second best by ratio (Lowe's ratio test).
  double row_band_px = 2.0;          // [0, 10]
  double min_disparity_px = 0.5;     // [0, max)
  double max_disparity_px = 192;     // (min, 4096]
  int max_descriptor_distance = 64;  // [1, 256]
  double max_sift_distance = 250;    // (0, 1000]
  double ratio = 0.95;               // (0, 1]
  int refine_window_px = 5;          // half window of the sub-pixel SAD refinement [1, 15]
  // Temporal matching: mutual nearest neighbours (the paper's two-way check), then the paper's
  // homography RANSAC with this threshold relative to the image width (a loose gross-outlier
  // filter: near points break a homography under forward motion); 0 turns it off.
  double homography_threshold_frac = 0.05;  // [0, 1]
  // Rigidity: a pair of points is consistent when their 3D distance changes by less than
  // rigidity_sigmas stereo standard deviations (disparity_sigma_px propagated) plus
  // rigidity_abs_m; a point is kept when consistent with at least rigidity_min_share of the
  // best-connected point's partners.
  double disparity_sigma_px = 0.5;  // (0, 10]
  double rigidity_sigmas = 3;       // (0, 100]
  double rigidity_abs_m = 0.02;     // [0, 10]
  double rigidity_min_share = 0.5;  // (0, 1]
  // 3D-3D RANSAC: inlier when the reprojection into both current images is within
  // inlier_threshold_px.
  int ransac_iterations = 300;       // [1, 100000]
  double inlier_threshold_px = 2.0;  // (0, 100]
  uint64_t random_seed = 1;
  // Ceres refinement: Huber loss scale [px], iterations.
  double huber_px = 1.0;           // (0, 100]
  int refine_max_iterations = 20;  // [0, 1000]; 0: no refinement (RANSAC's Kabsch pose)
  // Refinement rounds [1, 20]: after each, the inliers are re-selected with the refined pose (every
  // match it reprojects within inlier_threshold_px) and the pose refined again, until the set is
  // stable. RANSAC's consensus comes from a Kabsch fit to three points, whose depth noise leaves
  // good matches out. 1: RANSAC's inliers only. 5 chosen on the development data: KITTI seq06 with
  // ORB 1.33 % translation error against 3.35 % with one round; the development traverse (seed 5)
  // 0.40 % against 0.26 %, still within its targets (README.md, "Visual odometry").
  int refine_rounds = 5;
  // Also the reprojection of the current frame's points into the reference images (both frames'
  // depth errors then weigh alike). Off: no gain measured on KITTI seq06 (4.23 % against 4.16 %
  // translation error with ORB), at twice the residuals.
  bool symmetric_refinement = false;
  double max_depth_m = 80;  // points farther than this carry no translation [m] (0, 1e4]
  // Lost-frame rules.
  int min_features = 30;  // keypoints with depth a frame needs [3, 100000]
  int min_inliers = 12;   // inliers a motion needs [3, 100000]
  // After this many lost frames in a row, the current frame becomes the reference (the track
  // holds the last good pose across the gap) [0, 1000].
  int max_lost_before_reset = 3;

  void Validate() const;  // throws InvalidArgument naming the field, value and rule
};

// One rectified stereo frame: grey images of the rig's size; disparity_px optional (empty view
// unless depth == kDisparityMap): left-image disparity [px], non-finite or <= 0 where invalid.
struct StereoFrameInput {
  double time_s = 0;
  ImageView<const uint8_t> left, right;
  ImageView<const float> disparity_px;
};

enum class FrameStatus {
  kFirst,  // the first frame (or the first after a reset): the reference, identity motion
  kTracked,
  kLost,  // no motion estimate: `reason` says why; the accumulated pose is held
};
std::string FrameStatusName(FrameStatus status);  // "first", "tracked", "lost"

struct VisualOdometryDiagnostics {
  int features_left = 0, features_right = 0;
  int stereo_points = 0;     // keypoints with a depth
  int temporal_matches = 0;  // mutual matches to the reference frame
  int after_homography = 0;
  int after_rigidity = 0;
  int ransac_inliers = 0;
  int final_inliers = 0;  // after the refinement (reprojection within the threshold)
  double reprojection_rms_px = 0;
  TimingReport timing;  // detect, stereo, temporal, homography, rigidity, ransac, refine [ms]
};

struct VisualOdometryResult {
  FrameStatus status = FrameStatus::kLost;
  std::string reason;              // why lost; empty otherwise
  int frames_since_reference = 0;  // 1 normally; more after lost frames
  // Motion of the left camera from the reference (the last good frame) to this frame:
  // reference_from_current maps current camera points into the reference camera frame. For
  // a frame right after its predecessor this is previous_from_current.
  Rigid3d reference_from_current;
  // 6x6 covariance of reference_from_current: rotation vector [rad] then translation [m], both
  // in the reference camera frame; a posteriori (scaled by the residuals' variance).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  // The first camera frame from this one (the accumulated track) and its covariance (rotation as
  // a perturbation in the first camera frame [rad], then position [m]), first-order propagated.
  Rigid3d first_from_current;
  Eigen::Matrix<double, 6, 6> accumulated_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  VisualOdometryDiagnostics diagnostics;
};

// The rig must be rectified: equal intrinsics, no distortion, right_from_left a pure translation
// along -x (a baseline to the right). Process() never throws for image content (black,
// textureless, blurred): it reports kLost with a reason. It throws InvalidArgument for inputs that
// do not fit the rig (sizes, channels, a missing disparity map in kDisparityMap mode).
class VisualOdometry {
 public:
  VisualOdometry(const StereoRig& rectified_rig, const VisualOdometryOptions& options = {});
  ~VisualOdometry();
  VisualOdometry(const VisualOdometry&) = delete;
  VisualOdometry& operator=(const VisualOdometry&) = delete;

  VisualOdometryResult Process(const StereoFrameInput& frame);
  const VisualOdometryOptions& options() const { return options_; }
  const StereoRig& rig() const { return rig_; }

 private:
  struct Impl;
  VisualOdometryOptions options_;
  StereoRig rig_;
  std::unique_ptr<Impl> impl_;
};

// ---------- building blocks (public for tests and benchmarks) ----------

// Least-squares rigid motion (no scale) with b_i ~ R a_i + t: Kabsch/Umeyama through the SVD of
// the cross-covariance. Needs >= 3 points not all on a line; returns false otherwise.
bool EstimateRigidKabsch(const std::vector<Eigen::Vector3d>& a,
                         const std::vector<Eigen::Vector3d>& b, Rigid3d* b_from_a);

struct RigidRansacOptions {
  int iterations = 300;     // [1, 100000]
  double threshold = 0.05;  // inlier bound on the score function's value (caller's unit)
  uint64_t random_seed = 1;
};
struct RigidRansacResult {
  bool success = false;
  Rigid3d b_from_a;
  std::vector<int> inliers;  // indices into the input
};
// RANSAC over minimal sets of 3 with Kabsch, scored by `error(b_from_a, i)` against threshold
// (nullptr: the 3D distance |b_i - (R a_i + t)| [m]); the best model is re-fitted on its inliers.
using RigidErrorFn = double (*)(const Rigid3d& b_from_a, int i, const void* context);
RigidRansacResult RansacRigid(const std::vector<Eigen::Vector3d>& a,
                              const std::vector<Eigen::Vector3d>& b,
                              const RigidRansacOptions& options, RigidErrorFn error = nullptr,
                              const void* context = nullptr);

}  // namespace terranav::nav
