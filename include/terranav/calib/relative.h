// Relative calibration of a stereo head from terrain images (the lander paper, SPEC.md 1.1):
// corners matched in every pair are pooled (the left-right transform is the same for every pair,
// which also lifts the planar-scene degeneracy of one pair), a RANSAC epipolar geometry over the
// pooled set (the paper's fundamental matrix then E = K_r^T F K_l, or Nistér's 5-point essential
// matrix), the decomposition with the cheirality check, and a Levenberg-Marquardt refinement
// (Ceres) of the 5 degrees of freedom (rotation, translation direction on the sphere) minimising
// the symmetric point-to-epipolar-line distances over all inliers. The baseline length is the
// nominal one (images carry no scale).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/features/corners.h"
#include "terranav/features/epipolar_match.h"

namespace terranav::calib {

enum class RelativeRoute {
  kFundamental,      // the paper's: RANSAC F on pixels (7/8-point), E = K_r^T F K_l
  kEssential5Point,  // cv::findEssentialMat (Nistér 2004) on normalised coordinates
};
const char* RelativeRouteName(RelativeRoute route);  // "fundamental", "essential-5pt"
// "fundamental" or "essential-5pt"; throws InvalidArgument naming `flag` otherwise.
RelativeRoute ParseRelativeRoute(const std::string& text, const std::string& flag);

// The correspondences of one stereo pair (pixels of the raw images, with their distortion).
struct PairCorrespondences {
  std::vector<Eigen::Vector2d> left_px, right_px;
};

struct RelativeCalibrationOptions {
  // The 5-point route is the default: on the development seeds (calib_lander_long_test, lander
  // seeds 1 and 2, 320 px, two rings) its worst rotation error was the smaller, 0.026 deg against
  // the fundamental route's 0.035 deg (0.017 / 0.005 deg on the other seed); the two differ only
  // in the RANSAC start and its inliers, the refinement is the same.
  RelativeRoute route = RelativeRoute::kEssential5Point;
  // [px] > 0: RANSAC's inlier threshold on the epipolar distance, and the re-selection's after
  // each refinement. 1 px is about 5 sigma of the sub-pixel corners' error (~0.2 px) and far
  // below the mismatches' (tens of px within the band).
  double ransac_threshold_px = 1.0;
  double ransac_confidence = 0.9999;  // in (0, 1)
  int ransac_max_iterations = 5000;   // >= 1 (the fundamental route's OpenCV cap)
  // [px] > 0: Huber's scale in the refinement, at the inlier threshold so that inliers count
  // quadratically and the few wrong inliers left near the threshold only linearly.
  double huber_px = 1.0;
  // >= 1: refine, re-select the inliers with the refined pose, refine again.
  int refinement_rounds = 3;
  int min_correspondences = 15;  // >= 8: fewer pooled correspondences give success = false
  int min_inliers = 30;          // >= 8: fewer RANSAC inliers give success = false
  // [rad] > 0: a refined rotation whose largest standard deviation exceeds this is refused
  // (success = false, "ill-conditioned"): one pair of a planar scene, or too few or badly spread
  // correspondences, give a minimum the images do not determine. 0.1 deg is twice the issue's
  // target accuracy (0.0465 deg); measured: two rings of lander pairs at 320 px 0.018 deg, one
  // pair of a flat scene 0.155 and 0.205 deg (calib_lander_test). One ring of a flat scene
  // (0.04 deg) passes it with a wrong answer: it cannot replace calibrating from two rings.
  double max_rotation_sigma_rad = 0.1 * 3.14159265358979323846 / 180;
  uint64_t random_seed = 1;  // RANSAC's (OpenCV's RNG is seeded with it)
  void Validate() const;
};

struct RelativeCalibrationResult {
  bool success = false;
  std::string reason;       // why not, when !success (one line)
  Rigid3d right_from_left;  // calibrated; |translation| = the nominal baseline
  RelativeRoute route = RelativeRoute::kEssential5Point;
  int num_correspondences = 0;  // pooled, before RANSAC
  int num_ransac_inliers = 0;
  int num_inliers = 0;  // after the last re-selection; the refinement's
  std::vector<int> correspondences_per_pair, inliers_per_pair;
  // Epipolar distance [px]: RMS over the final inliers of both image distances (the right point's
  // to the left one's epipolar line and vice versa), with the nominal and the calibrated rig.
  double rms_epipolar_nominal_px = 0, rms_epipolar_calibrated_px = 0;
  // Per correspondence of every pair (pair order): the final inliers, and the signed symmetric
  // distances [px] before and after (for pictures of the residuals).
  std::vector<std::vector<bool>> inlier_mask;
  std::vector<std::vector<double>> residual_nominal_px, residual_calibrated_px;
  // Covariance of the 5 parameters, scaled by the residuals' variance: rows 0-2 the rotation's
  // tangent (a small rotation about the right camera's x, y, z applied after the estimate
  // [rad]), rows 3-4 the translation direction's tangent on the unit sphere [rad].
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Vector3d rotation_sigma_rad = Eigen::Vector3d::Zero();
  Eigen::Vector2d translation_direction_sigma_rad = Eigen::Vector2d::Zero();
  double condition_number = 0;  // of the refinement's J^T J (largest / smallest eigenvalue)
  TimingReport timing;          // ransac, refinement
};

// Calibrates right_from_left from the pooled correspondences of every pair. Never throws for
// expected failures (too few correspondences, no RANSAC model, too few inliers, a zero nominal
// baseline, an ill-conditioned refinement): success = false with the reason; throws
// InvalidArgument for bad options or a bad rig.
RelativeCalibrationResult CalibrateRelative(const StereoRig& nominal_rig,
                                            const std::vector<PairCorrespondences>& pairs,
                                            const RelativeCalibrationOptions& options = {});

// Signed symmetric epipolar distance [px] of one correspondence under rig.right_from_left: the
// RMS of the right point's distance to the left one's epipolar line and the left point's to the
// right one's, in the undistorted pixels of each camera, with the sign of the first.
double SymmetricEpipolarDistancePx(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                   const Eigen::Vector2d& right_px);

// Corners and matches of one pair with the nominal rig (features module), as the calibration
// takes them; timing gets "features" and "matching".
struct PairMatchOptions {
  features::CornerOptions corners;
  features::EpipolarMatchOptions matching;
};
PairCorrespondences MatchPair(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                              const StereoRig& nominal_rig, const PairMatchOptions& options,
                              TimingReport* timing = nullptr);

}  // namespace terranav::calib

namespace terranav::calib {

// A picture of the epipolar residuals before (top panel) and after (bottom panel) the
// calibration: every final inlier as a dot at its left-image x (across the panel) and its signed
// symmetric distance (up the panel, the same scale in both: +-max(3 RMS before, 1) px, a grey
// zero line and grey lines at +-1 px), black; outliers are left out. width_px wide, two panels of
// width_px / 3 high. Empty (0x0) when there are no residuals.
Image<uint8_t> DrawEpipolarResiduals(const RelativeCalibrationResult& result,
                                     const std::vector<PairCorrespondences>& pairs,
                                     int left_width_px, int width_px = 768);

}  // namespace terranav::calib
