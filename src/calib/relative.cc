// Relative stereo calibration from pooled terrain correspondences (calib/relative.h).
#include "terranav/calib/relative.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <sstream>

#include "terranav/core/error.h"

namespace terranav::calib {
namespace {

// x_r^T E x_l over the distance scale of each image's line, in pixels: the right point's distance
// to the epipolar line E n_l, and the left point's to E^T n_r (fx, fy of each camera turn the
// normalised line into pixels: K^-T keeps the line's direction scaled by 1/fx, 1/fy).
struct EpipolarCost {
  EpipolarCost(const Eigen::Vector3d& nl, const Eigen::Vector3d& nr, const PinholeCamera& l,
               const PinholeCamera& r)
      : nl_(nl), nr_(nr), fxl_(l.fx), fyl_(l.fy), fxr_(r.fx), fyr_(r.fy) {}
  template <typename T>
  bool operator()(const T* q, const T* t, T* residual) const {
    const Eigen::Quaternion<T> rot(q[3], q[0], q[1], q[2]);  // Eigen's storage order x, y, z, w
    const Eigen::Matrix<T, 3, 1> tt(t[0], t[1], t[2]);
    Eigen::Matrix<T, 3, 3> skew;
    skew << T(0), -tt.z(), tt.y(), tt.z(), T(0), -tt.x(), -tt.y(), tt.x(), T(0);
    const Eigen::Matrix<T, 3, 3> e = skew * rot.toRotationMatrix();
    const Eigen::Matrix<T, 3, 1> line_r = e * nl_.cast<T>();
    const Eigen::Matrix<T, 3, 1> line_l = e.transpose() * nr_.cast<T>();
    const T algebraic = nr_.cast<T>().dot(line_r);
    using std::sqrt;
    residual[0] = algebraic / sqrt(line_r.x() * line_r.x() / (fxr_ * fxr_) +
                                   line_r.y() * line_r.y() / (fyr_ * fyr_));
    residual[1] = algebraic / sqrt(line_l.x() * line_l.x() / (fxl_ * fxl_) +
                                   line_l.y() * line_l.y() / (fyl_ * fyl_));
    return true;
  }
  Eigen::Vector3d nl_, nr_;
  double fxl_, fyl_, fxr_, fyr_;
};

struct Pooled {
  std::vector<Eigen::Vector3d> nl, nr;  // normalised homogeneous (z = 1), distortion removed
  std::vector<int> pair;
};

Eigen::Vector3d Normalised(const PinholeCamera& c, const Eigen::Vector2d& px) {
  const Eigen::Vector3d ray = c.Unproject(px);
  return ray / ray.z();
}

// Both image distances [px] of one correspondence.
Eigen::Vector2d Distances(const StereoRig& rig, const Eigen::Vector3d& nl,
                          const Eigen::Vector3d& nr, const Rigid3d& right_from_left) {
  const Eigen::Quaterniond q = right_from_left.rotation();
  const double qv[4] = {q.x(), q.y(), q.z(), q.w()};
  const Eigen::Vector3d t = right_from_left.translation();
  const double tv[3] = {t.x(), t.y(), t.z()};
  Eigen::Vector2d d;
  EpipolarCost(nl, nr, rig.left, rig.right)(qv, tv, d.data());
  return d;
}

double Rms(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x * x;
  return v.empty() ? 0 : std::sqrt(s / v.size());
}

RelativeCalibrationResult Fail(RelativeCalibrationResult r, const std::string& why) {
  r.success = false;
  r.reason = why;
  return r;
}

// RANSAC on the pooled set and the decomposition with the cheirality check: the rotation and the
// unit translation, and the inliers in front of both cameras. False when no model was found.
bool InitialPose(const StereoRig& rig, const Pooled& p, const RelativeCalibrationOptions& o,
                 Eigen::Matrix3d& rotation, Eigen::Vector3d& direction, std::vector<bool>& inlier,
                 std::string& why) {
  const size_t n = p.nl.size();
  std::vector<cv::Point2d> l(n), r(n);
  for (size_t i = 0; i < n; ++i) {
    l[i] = {p.nl[i].x(), p.nl[i].y()};
    r[i] = {p.nr[i].x(), p.nr[i].y()};
  }
  const double f = 0.25 * (rig.left.fx + rig.left.fy + rig.right.fx + rig.right.fy);
  const cv::Mat identity = cv::Mat::eye(3, 3, CV_64F);
  cv::Mat e, mask;
  cv::setRNGSeed(static_cast<int>(o.random_seed & 0x7fffffff));
  if (o.route == RelativeRoute::kEssential5Point) {
    e = cv::findEssentialMat(l, r, identity, cv::RANSAC, o.ransac_confidence,
                             o.ransac_threshold_px / f, o.ransac_max_iterations, mask);
    if (e.rows > 3) e = e.rowRange(0, 3).clone();  // the first of several solutions
  } else {
    // The paper's route on the ideal (undistorted) pixels.
    std::vector<cv::Point2d> ul(n), ur(n);
    for (size_t i = 0; i < n; ++i) {
      ul[i] = {rig.left.fx * l[i].x + rig.left.cx, rig.left.fy * l[i].y + rig.left.cy};
      ur[i] = {rig.right.fx * r[i].x + rig.right.cx, rig.right.fy * r[i].y + rig.right.cy};
    }
    const cv::Mat fm = cv::findFundamentalMat(ul, ur, cv::FM_RANSAC, o.ransac_threshold_px,
                                              o.ransac_confidence, o.ransac_max_iterations, mask);
    if (fm.rows == 3 && fm.cols == 3) {
      cv::Mat kl, kr;
      cv::eigen2cv(Eigen::Matrix3d(rig.left.K()), kl);
      cv::eigen2cv(Eigen::Matrix3d(rig.right.K()), kr);
      e = kr.t() * fm * kl;
    }
  }
  if (e.rows != 3 || e.cols != 3 || mask.empty()) {
    why = std::string("RANSAC found no ") +
          (o.route == RelativeRoute::kFundamental ? "fundamental" : "essential") + " matrix";
    return false;
  }
  cv::Mat rmat, tvec;
  cv::recoverPose(e, l, r, identity, rmat, tvec, mask);
  cv::cv2eigen(rmat, rotation);
  cv::cv2eigen(tvec, direction);
  inlier.assign(n, false);
  for (size_t i = 0; i < n; ++i) inlier[i] = mask.at<uint8_t>(static_cast<int>(i)) != 0;
  return true;
}

struct Refined {
  Rigid3d right_from_left;  // unit translation
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  bool covariance_ok = false;
};

Refined Refine(const StereoRig& rig, const Pooled& p, const std::vector<bool>& inlier,
               const Rigid3d& start, const RelativeCalibrationOptions& o) {
  Eigen::Quaterniond q = start.rotation();
  double qv[4] = {q.x(), q.y(), q.z(), q.w()};
  const Eigen::Vector3d t0 = start.translation().normalized();
  double tv[3] = {t0.x(), t0.y(), t0.z()};
  ceres::Problem problem;
  int residuals = 0;
  for (size_t i = 0; i < p.nl.size(); ++i) {
    if (!inlier[i]) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<EpipolarCost, 2, 4, 3>(
                                 new EpipolarCost(p.nl[i], p.nr[i], rig.left, rig.right)),
                             new ceres::HuberLoss(o.huber_px), qv, tv);
    residuals += 2;
  }
  problem.SetManifold(qv, new ceres::EigenQuaternionManifold);
  problem.SetManifold(tv, new ceres::SphereManifold<3>);
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  // The cost is flat along the rotation about the axis across the baseline (it moves points
  // along their epipolar lines): Ceres' default tolerances stop there early, at minima that
  // differ by sigmas between starting points. Tolerances at the limit of double precision make
  // both routes' starts converge to the same minimum.
  so.max_num_iterations = 200;
  so.logging_type = ceres::SILENT;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-16;
  so.num_threads = 1;  // a few thousand residuals of 7 parameters: threads cost more than they save
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  Refined out;
  out.right_from_left = Rigid3d(Eigen::Quaterniond(qv[3], qv[0], qv[1], qv[2]).normalized(),
                                Eigen::Vector3d(tv[0], tv[1], tv[2]).normalized());
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  // A singular J^T J (one pair of a plane) must show as a huge variance, not a failure: the
  // pseudo-inverse keeps it finite and the conditioning check refuses it.
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance covariance(co);
  const std::vector<const double*> blocks = {qv, tv};
  if (covariance.Compute({{qv, qv}, {qv, tv}, {tv, tv}}, &problem)) {
    Eigen::Matrix<double, 5, 5, Eigen::RowMajor> c;
    if (covariance.GetCovarianceMatrixInTangentSpace(blocks, c.data())) {
      // Ceres assumes unit-variance residuals: scale by the residuals' own variance.
      const double dof = std::max(1, residuals - 5);
      out.covariance = c * (2 * summary.final_cost / dof);
      out.covariance_ok = out.covariance.allFinite();
    }
  }
  return out;
}

}  // namespace

const char* RelativeRouteName(RelativeRoute route) {
  return route == RelativeRoute::kFundamental ? "fundamental" : "essential-5pt";
}

RelativeRoute ParseRelativeRoute(const std::string& text, const std::string& flag) {
  if (text == "fundamental") return RelativeRoute::kFundamental;
  if (text == "essential-5pt") return RelativeRoute::kEssential5Point;
  TN_THROW(InvalidArgument, flag << "=" << text << ": must be one of fundamental, essential-5pt");
}

void RelativeCalibrationOptions::Validate() const {
  TN_OPTIONS_SCOPE("RelativeCalibrationOptions");
  TN_CHECK_OPTION_GT(ransac_threshold_px, 0);
  TN_CHECK_OPTION(ransac_confidence > 0 && ransac_confidence < 1, ransac_confidence,
                  "must be in (0, 1)");
  TN_CHECK_OPTION_GE(ransac_max_iterations, 1);
  TN_CHECK_OPTION_GT(huber_px, 0);
  TN_CHECK_OPTION_IN(refinement_rounds, 1, 20);
  TN_CHECK_OPTION_GE(min_correspondences, 8);
  TN_CHECK_OPTION_GE(min_inliers, 8);
  TN_CHECK_OPTION_GT(max_rotation_sigma_rad, 0);
}

double SymmetricEpipolarDistancePx(const StereoRig& rig, const Eigen::Vector2d& left_px,
                                   const Eigen::Vector2d& right_px) {
  const Eigen::Vector2d d = Distances(rig, Normalised(rig.left, left_px),
                                      Normalised(rig.right, right_px), rig.right_from_left);
  return std::copysign(std::sqrt(0.5 * d.squaredNorm()), d.x());
}

RelativeCalibrationResult CalibrateRelative(const StereoRig& nominal,
                                            const std::vector<PairCorrespondences>& pairs,
                                            const RelativeCalibrationOptions& o) {
  o.Validate();
  nominal.left.Validate("nominal rig.left");
  nominal.right.Validate("nominal rig.right");
  RelativeCalibrationResult r;
  r.route = o.route;
  r.right_from_left = nominal.right_from_left;
  const double baseline_m = nominal.right_from_left.translation().norm();
  if (!(baseline_m > 0) || !std::isfinite(baseline_m))
    return Fail(r, "the nominal rig's baseline is zero: the calibrated translation has no length");
  Pooled p;
  for (size_t k = 0; k < pairs.size(); ++k) {
    TN_CHECK(pairs[k].left_px.size() == pairs[k].right_px.size(), InvalidArgument,
             "CalibrateRelative: pair " << k << " has " << pairs[k].left_px.size() << " left and "
                                        << pairs[k].right_px.size() << " right points");
    r.correspondences_per_pair.push_back(static_cast<int>(pairs[k].left_px.size()));
    for (size_t i = 0; i < pairs[k].left_px.size(); ++i) {
      p.nl.push_back(Normalised(nominal.left, pairs[k].left_px[i]));
      p.nr.push_back(Normalised(nominal.right, pairs[k].right_px[i]));
      p.pair.push_back(static_cast<int>(k));
    }
  }
  r.num_correspondences = static_cast<int>(p.nl.size());
  r.inliers_per_pair.assign(pairs.size(), 0);
  if (r.num_correspondences < o.min_correspondences) {
    std::ostringstream s;
    s << "too few correspondences: " << r.num_correspondences << " over " << pairs.size()
      << " pairs, need " << o.min_correspondences;
    return Fail(r, s.str());
  }
  Eigen::Matrix3d rotation;
  Eigen::Vector3d direction;
  std::vector<bool> inlier;
  std::string why;
  {
    ScopedStageTimer timer(r.timing, "ransac");
    if (!InitialPose(nominal, p, o, rotation, direction, inlier, why)) return Fail(r, why);
  }
  r.num_ransac_inliers = static_cast<int>(std::count(inlier.begin(), inlier.end(), true));
  if (r.num_ransac_inliers < o.min_inliers) {
    std::ostringstream s;
    s << "too few RANSAC inliers: " << r.num_ransac_inliers << " of " << r.num_correspondences
      << " correspondences, need " << o.min_inliers;
    return Fail(r, s.str());
  }
  Refined refined;
  refined.right_from_left = Rigid3d(rotation, direction.normalized());
  {
    ScopedStageTimer timer(r.timing, "refinement");
    for (int round = 0; round < o.refinement_rounds; ++round) {
      refined = Refine(nominal, p, inlier, refined.right_from_left, o);
      if (round + 1 == o.refinement_rounds) break;
      for (size_t i = 0; i < p.nl.size(); ++i)
        inlier[i] =
            Distances(nominal, p.nl[i], p.nr[i], refined.right_from_left).cwiseAbs().maxCoeff() <=
            o.ransac_threshold_px;
      if (std::count(inlier.begin(), inlier.end(), true) < o.min_inliers) break;
    }
  }
  r.num_inliers = static_cast<int>(std::count(inlier.begin(), inlier.end(), true));
  const Rigid3d calibrated(refined.right_from_left.rotation(),
                           refined.right_from_left.translation() * baseline_m);
  r.right_from_left = calibrated;
  // Residuals of every correspondence, before and after, and the per-pair inliers.
  r.inlier_mask.resize(pairs.size());
  r.residual_nominal_px.resize(pairs.size());
  r.residual_calibrated_px.resize(pairs.size());
  std::vector<double> before, after;
  for (size_t i = 0; i < p.nl.size(); ++i) {
    const int k = p.pair[i];
    const Eigen::Vector2d b = Distances(nominal, p.nl[i], p.nr[i], nominal.right_from_left);
    const Eigen::Vector2d a = Distances(nominal, p.nl[i], p.nr[i], calibrated);
    r.inlier_mask[k].push_back(inlier[i]);
    r.residual_nominal_px[k].push_back(std::copysign(std::sqrt(0.5 * b.squaredNorm()), b.x()));
    r.residual_calibrated_px[k].push_back(std::copysign(std::sqrt(0.5 * a.squaredNorm()), a.x()));
    if (!inlier[i]) continue;
    ++r.inliers_per_pair[k];
    before.push_back(b.x());
    before.push_back(b.y());
    after.push_back(a.x());
    after.push_back(a.y());
  }
  r.rms_epipolar_nominal_px = Rms(before);
  r.rms_epipolar_calibrated_px = Rms(after);
  if (r.num_inliers < o.min_inliers) {
    std::ostringstream s;
    s << "too few inliers after refinement: " << r.num_inliers << ", need " << o.min_inliers;
    return Fail(r, s.str());
  }
  if (!refined.covariance_ok) return Fail(r, "the refinement's covariance could not be computed");
  r.covariance = refined.covariance;
  for (int i = 0; i < 3; ++i) r.rotation_sigma_rad[i] = std::sqrt(r.covariance(i, i));
  for (int i = 0; i < 2; ++i)
    r.translation_direction_sigma_rad[i] = std::sqrt(r.covariance(3 + i, 3 + i));
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 5, 5>> eig(r.covariance);
  const double lo = eig.eigenvalues().minCoeff(), hi = eig.eigenvalues().maxCoeff();
  r.condition_number = lo > 0 ? hi / lo : std::numeric_limits<double>::infinity();
  // The sign of the translation comes from the cheirality check alone; a calibrated direction
  // more than 45 degrees from the design's is a wrong decomposition, not a recalibration.
  const double cos_t =
      calibrated.translation().normalized().dot(nominal.right_from_left.translation().normalized());
  if (cos_t < std::cos(M_PI / 4)) {
    std::ostringstream s;
    s << "the calibrated translation direction is "
      << std::acos(std::clamp(cos_t, -1.0, 1.0)) * 180 / M_PI
      << " deg from the nominal one (more than 45 deg: a wrong decomposition)";
    return Fail(r, s.str());
  }
  const double worst_sigma = r.rotation_sigma_rad.maxCoeff();
  if (!(worst_sigma <= o.max_rotation_sigma_rad)) {
    std::ostringstream s;
    s << "ill-conditioned: the rotation's largest standard deviation is "
      << worst_sigma * 180 / M_PI << " deg (limit " << o.max_rotation_sigma_rad * 180 / M_PI
      << " deg; one pair of a planar scene, or too few or badly spread correspondences)";
    return Fail(r, s.str());
  }
  r.success = true;
  return r;
}

PairCorrespondences MatchPair(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                              const StereoRig& nominal_rig, const PairMatchOptions& o,
                              TimingReport* timing) {
  TimingReport local;
  TimingReport& t = timing ? *timing : local;
  std::vector<Eigen::Vector2d> lc, rc;
  {
    ScopedStageTimer timer(t, "features");
    lc = features::DetectHarrisCorners(left, o.corners);
    rc = features::DetectHarrisCorners(right, o.corners);
  }
  PairCorrespondences out;
  ScopedStageTimer timer(t, "matching");
  for (const features::Correspondence& c :
       features::MatchEpipolarNcc(left, right, lc, rc, nominal_rig, o.matching)) {
    out.left_px.push_back(c.left_px);
    out.right_px.push_back(c.right_px);
  }
  return out;
}

}  // namespace terranav::calib

namespace terranav::calib {

Image<uint8_t> DrawEpipolarResiduals(const RelativeCalibrationResult& r,
                                     const std::vector<PairCorrespondences>& pairs,
                                     int left_width_px, int width_px) {
  TN_CHECK(width_px >= 64 && left_width_px > 0, InvalidArgument,
           "DrawEpipolarResiduals: width_px=" << width_px << " must be >= 64, left_width_px="
                                              << left_width_px << " > 0");
  if (r.residual_nominal_px.size() != pairs.size() || r.num_inliers == 0) return {};
  const int panel_h = width_px / 3;
  Image<uint8_t> img(width_px, 2 * panel_h + 4);
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) img(x, y) = 255;
  const double range_px = std::max(3 * r.rms_epipolar_nominal_px, 1.0);
  auto row_of = [&](double residual_px, int panel) {
    const double v = std::clamp(residual_px / range_px, -1.0, 1.0);
    return panel * (panel_h + 4) + static_cast<int>(std::lround((0.5 - 0.5 * v) * (panel_h - 1)));
  };
  for (int panel = 0; panel < 2; ++panel) {
    for (double level : {0.0, 1.0, -1.0}) {
      if (std::abs(level) > range_px) continue;
      const int y = row_of(level, panel);
      for (int x = 0; x < width_px; ++x) img(x, y) = level == 0 ? 128 : 200;
    }
  }
  for (int panel = panel_h; panel < panel_h + 4; ++panel)
    for (int x = 0; x < width_px; ++x) img(x, panel) = 0;  // the separator
  for (size_t k = 0; k < pairs.size(); ++k) {
    for (size_t i = 0; i < pairs[k].left_px.size(); ++i) {
      if (!r.inlier_mask[k][i]) continue;
      const int x = std::clamp(
          static_cast<int>(std::lround(pairs[k].left_px[i].x() / left_width_px * (width_px - 1))),
          0, width_px - 1);
      img(x, row_of(r.residual_nominal_px[k][i], 0)) = 0;
      img(x, row_of(r.residual_calibrated_px[k][i], 1)) = 0;
    }
  }
  return img;
}

}  // namespace terranav::calib
