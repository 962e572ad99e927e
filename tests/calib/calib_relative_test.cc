// CalibrateRelative on synthetic correspondences (3D points projected through a known rig, with
// and without pixel noise and outliers): both routes recover the pose; the expected failures
// (too few correspondences, a zero nominal baseline) are results with a reason, not exceptions.
#include <gtest/gtest.h>

#include <random>

#include "terranav/calib/relative.h"
#include "testing/tolerances.h"

namespace terranav::calib {
namespace {

StereoRig NominalRig() {
  StereoRig rig;
  rig.left = PinholeCamera::FromFov(640, 640, 23.0 * M_PI / 180);
  rig.right = rig.left;
  // Verged by 3 deg about y, the right camera 0.5 m to the left camera's +x.
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(-3 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  rig.right_from_left = Rigid3d(r, -(r * Eigen::Vector3d(0.5, 0, 0)));
  return rig;
}

// Points 2-8 m in front of the left camera seen by both, with Gaussian pixel noise and a share of
// outliers (a right point moved anywhere within 30 px), in `pairs` pairs.
std::vector<PairCorrespondences> Synthetic(const StereoRig& truth, int n, double noise_px,
                                           double outliers, int pairs, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1), depth(2, 8), unit(0, 1);
  std::normal_distribution<double> g(0, noise_px);
  std::vector<PairCorrespondences> out(pairs);
  int made = 0;
  while (made < n) {
    const Eigen::Vector2d px(320 + 300 * u(rng), 320 + 300 * u(rng));
    const Eigen::Vector3d p = truth.left.Unproject(px) * depth(rng);
    const Eigen::Vector3d q = truth.right_from_left * p;
    if (q.z() <= 0) continue;
    Eigen::Vector2d rp = truth.right.Project(q);
    if (rp.x() < 0 || rp.y() < 0 || rp.x() > 639 || rp.y() > 639) continue;
    if (unit(rng) < outliers) rp += Eigen::Vector2d(30 * u(rng), 30 * u(rng));
    PairCorrespondences& c = out[made % pairs];
    c.left_px.push_back(px + Eigen::Vector2d(g(rng), g(rng)));
    c.right_px.push_back(rp + Eigen::Vector2d(g(rng), g(rng)));
    ++made;
  }
  return out;
}

double RotationErrorDeg(const Rigid3d& a, const Rigid3d& b) {
  return Eigen::AngleAxisd(a.rotation().conjugate() * b.rotation()).angle() * 180 / M_PI;
}

TEST(CalibrateRelative, BothRoutesRecoverAPerturbedRig) {
  const StereoRig nominal = NominalRig();
  StereoRig truth = nominal;
  truth.right_from_left =
      Rigid3d(Eigen::Quaterniond(
                  Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d(1, 2, 3).normalized())) *
                  nominal.right_from_left.rotation(),
              nominal.right_from_left.translation() + Eigen::Vector3d(0, 0.004, 0.003));
  const auto pairs = Synthetic(truth, 2000, 0.2, 0.2, 4, 7);
  for (RelativeRoute route : {RelativeRoute::kFundamental, RelativeRoute::kEssential5Point}) {
    RelativeCalibrationOptions o;
    o.route = route;
    const RelativeCalibrationResult r = CalibrateRelative(nominal, pairs, o);
    ASSERT_TRUE(r.success) << RelativeRouteName(route) << ": " << r.reason;
    const double err = RotationErrorDeg(r.right_from_left, truth.right_from_left);
    EXPECT_LE(err, testing::kCalibSyntheticSigmas * r.rotation_sigma_rad.maxCoeff() * 180 / M_PI)
        << RelativeRouteName(route);
    EXPECT_NEAR(r.right_from_left.translation().norm(), nominal.BaselineM(), 1e-12);
    EXPECT_EQ(r.num_correspondences, 2000);
    EXPECT_EQ(r.correspondences_per_pair.size(), 4u);
    // 20 % outliers: most of them are refused (a few land within 1 px of their line).
    EXPECT_LT(r.num_inliers, 0.85 * 2000);
    EXPECT_GT(r.num_inliers, 0.75 * 2000);
    EXPECT_LT(r.rms_epipolar_calibrated_px, testing::kCalibSyntheticRmsPx);
    EXPECT_GT(r.rms_epipolar_nominal_px, testing::kCalibSyntheticNominalRmsPx);
    EXPECT_TRUE(r.covariance.allFinite());
  }
}

TEST(CalibrateRelative, ExpectedFailuresAreResultsWithAReason) {
  const StereoRig nominal = NominalRig();
  const auto pairs = Synthetic(nominal, 10, 0.2, 0, 1, 3);
  RelativeCalibrationResult r = CalibrateRelative(nominal, pairs);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason.find("too few correspondences"), std::string::npos) << r.reason;
  StereoRig zero = nominal;
  zero.right_from_left = Rigid3d(nominal.right_from_left.rotation(), Eigen::Vector3d::Zero());
  r = CalibrateRelative(zero, Synthetic(nominal, 500, 0.2, 0, 1, 3));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.reason.find("baseline is zero"), std::string::npos) << r.reason;
  // No pair at all.
  r = CalibrateRelative(nominal, {});
  EXPECT_FALSE(r.success);
  // Bad options throw, naming the field.
  RelativeCalibrationOptions o;
  o.ransac_threshold_px = 0;
  EXPECT_THROW(CalibrateRelative(nominal, pairs, o), InvalidArgument);
  EXPECT_THROW(ParseRelativeRoute("8-point", "--route"), InvalidArgument);
}

}  // namespace
}  // namespace terranav::calib
