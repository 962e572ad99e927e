// Unit tests of the visual odometry: the Kabsch fit and its RANSAC on synthetic points with a
// known motion; the whole odometry on rendered views of a textured plane (known motion, covariance
// sanity); lost frames (black, blurred, a single frame, wrong sizes) never throw for content and
// never make the track jump.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "terranav/core/error.h"
#include "terranav/core/opencv.h"
#include "terranav/nav/track.h"
#include "terranav/nav/visual_odometry.h"
#include "testing/tolerances.h"

namespace terranav::nav {
namespace {

Rigid3d Motion(double yaw_rad, const Eigen::Vector3d& t) {
  return Rigid3d(
      Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d(0.2, 1, 0.1).normalized())), t);
}

TEST(Kabsch, RecoversAKnownMotion) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-5, 5);
  const Rigid3d truth = Motion(0.3, {0.4, -0.2, 1.1});
  std::vector<Eigen::Vector3d> a, b;
  for (int i = 0; i < 20; ++i) {
    a.emplace_back(u(rng), u(rng), u(rng) + 10);
    b.push_back(truth * a.back());
  }
  Rigid3d est;
  ASSERT_TRUE(EstimateRigidKabsch(a, b, &est));
  EXPECT_LT(est.rotation().angularDistance(truth.rotation()), testing::kKabschExact);
  EXPECT_LT((est.translation() - truth.translation()).norm(), testing::kKabschExact);
}

TEST(Kabsch, RefusesCollinearAndTooFewPoints) {
  std::vector<Eigen::Vector3d> a = {{0, 0, 1}, {0, 0, 2}, {0, 0, 3}, {0, 0, 4}};
  Rigid3d est;
  EXPECT_FALSE(EstimateRigidKabsch(a, a, &est));
  a.resize(2);
  EXPECT_FALSE(EstimateRigidKabsch(a, a, &est));
  std::vector<Eigen::Vector3d> b(3);
  EXPECT_THROW(EstimateRigidKabsch(a, b, &est), InvalidArgument);
}

TEST(RansacRigid, FindsTheInliersAmongThirtyPercentOutliers) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-5, 5);
  std::normal_distribution<double> noise(0, 0.005);
  const Rigid3d truth = Motion(-0.1, {0.05, 0.02, 0.9});
  std::vector<Eigen::Vector3d> a, b;
  std::vector<bool> outlier;
  for (int i = 0; i < 100; ++i) {
    a.emplace_back(u(rng), u(rng), u(rng) + 10);
    const bool out = i % 10 < 3;
    outlier.push_back(out);
    b.push_back(out ? Eigen::Vector3d(u(rng), u(rng), u(rng) + 10)
                    : Eigen::Vector3d(truth * a.back() +
                                      Eigen::Vector3d(noise(rng), noise(rng), noise(rng))));
  }
  RigidRansacOptions o;
  o.threshold = 0.05;  // 10 sigma of the inliers' noise; the outliers lie metres away
  const RigidRansacResult r = RansacRigid(a, b, o);
  ASSERT_TRUE(r.success);
  std::vector<int> expected;
  for (int i = 0; i < 100; ++i) {
    if (!outlier[i]) expected.push_back(i);
  }
  EXPECT_EQ(r.inliers, expected);
  EXPECT_LT((r.b_from_a.translation() - truth.translation()).norm(), testing::kRansacNoisyM);
}

// ---- the whole odometry on a textured plane ----
constexpr int kW = 320, kH = 240;

// The rendered pairs come without a disparity map: depth by left-right keypoint matching.
VisualOdometryOptions MatchOptions() {
  VisualOdometryOptions o;
  o.depth = DepthSource::kStereoMatch;
  return o;
}

StereoRig TestRig() {
  StereoRig rig;
  rig.left = PinholeCamera{kW, kH, 270, 270, 159.5, 119.5, {}};
  rig.right = rig.left;
  rig.right_from_left = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.3, 0, 0));
  return rig;
}

cv::Mat Texture() {
  cv::Mat t(1024, 1024, CV_8U);
  cv::RNG rng(7);
  rng.fill(t, cv::RNG::UNIFORM, 0, 256);
  cv::GaussianBlur(t, t, cv::Size(0, 0), 2.0);
  cv::normalize(t, t, 0, 255, cv::NORM_MINMAX);
  return t;
}

// The view of camera `first_from_camera` onto the plane z = 4 m of the first camera's frame,
// textured over x, y in [-4, 4] m; `offset_x_m` shifts the camera along its x axis (the right
// camera at +0.3 m).
Image<uint8_t> Render(const cv::Mat& texture, const Rigid3d& first_from_camera, double offset_x_m) {
  const StereoRig rig = TestRig();
  cv::Mat map_x(kH, kW, CV_32F), map_y(kH, kW, CV_32F);
  const Rigid3d cam = first_from_camera *
                      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(offset_x_m, 0, 0));
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u) {
      const Eigen::Vector3d ray((u - rig.left.cx) / rig.left.fx, (v - rig.left.cy) / rig.left.fy,
                                1);
      const Eigen::Vector3d dir = cam.rotation() * ray;
      const Eigen::Vector3d c = cam.translation();
      const double s = (4.0 - c.z()) / dir.z();
      const Eigen::Vector3d x = c + s * dir;
      map_x.at<float>(v, u) = static_cast<float>((x.x() + 4) / 8 * 1023);
      map_y.at<float>(v, u) = static_cast<float>((x.y() + 4) / 8 * 1023);
    }
  }
  cv::Mat out;
  cv::remap(texture, out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, 0);
  return Image<uint8_t>::FromView(FromCvMat<const uint8_t>(out));
}

struct Views {
  Image<uint8_t> left, right;
};
Views RenderPair(const cv::Mat& texture, const Rigid3d& first_from_camera) {
  return {Render(texture, first_from_camera, 0), Render(texture, first_from_camera, 0.3)};
}

VisualOdometryResult Feed(VisualOdometry& vo, const Views& v, double t) {
  StereoFrameInput in;
  in.time_s = t;
  in.left = v.left;
  in.right = v.right;
  return vo.Process(in);
}

Rigid3d Step(int k) {  // the k-th pose: forward 0.15 m a frame, turning 1 degree a frame
  return Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(k * M_PI / 180, Eigen::Vector3d::UnitY())),
                 Eigen::Vector3d(0.02 * k, 0, 0.15 * k));
}

TEST(VisualOdometry, TracksAKnownMotionWithASaneCovariance) {
  const cv::Mat tex = Texture();
  VisualOdometry vo(TestRig(), MatchOptions());
  const VisualOdometryResult r0 = Feed(vo, RenderPair(tex, Step(0)), 0);
  EXPECT_EQ(r0.status, FrameStatus::kFirst);
  for (int k = 1; k <= 2; ++k) {
    const VisualOdometryResult r = Feed(vo, RenderPair(tex, Step(k)), 0.5 * k);
    ASSERT_EQ(r.status, FrameStatus::kTracked) << r.reason;
    const Rigid3d truth = Step(k - 1).Inverse() * Step(k);
    const double err_m = (r.reference_from_current.translation() - truth.translation()).norm();
    const double err_rad = r.reference_from_current.rotation().angularDistance(truth.rotation());
    EXPECT_LT(err_m, testing::kVoPlaneTranslationM) << "frame " << k;
    EXPECT_LT(err_rad, testing::kVoPlaneRotationRad) << "frame " << k;
    // Covariance: symmetric, positive definite, and its translation sigma of the order of the
    // error actually made (neither zero nor metres).
    const Eigen::Matrix<double, 6, 6>& c = r.covariance;
    EXPECT_LT((c - c.transpose()).norm(), 1e-12 * c.norm());
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(c);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0);
    const double sigma_t = std::sqrt(c.block<3, 3>(3, 3).trace());
    EXPECT_GT(sigma_t, 1e-5);
    EXPECT_LT(sigma_t, 0.05);
    // The accumulated covariance grows.
    EXPECT_GE(r.accumulated_covariance.trace(), c.trace() * (1 - 1e-9));
    EXPECT_GT(r.diagnostics.final_inliers, 30);
  }
}

TEST(VisualOdometry, NoisierImagesGiveALargerCovariance) {
  const cv::Mat tex = Texture();
  double trace[2] = {0, 0};
  for (int noisy = 0; noisy < 2; ++noisy) {
    VisualOdometry vo(TestRig(), MatchOptions());
    for (int k = 0; k <= 1; ++k) {
      Views v = RenderPair(tex, Step(k));
      if (noisy) {
        cv::RNG rng(11 + k);
        for (Image<uint8_t>* img : {&v.left, &v.right}) {
          cv::Mat m = ToCvMat(img->view()), n(m.size(), CV_16S);
          rng.fill(n, cv::RNG::NORMAL, 0, 12);
          cv::Mat sum;
          m.convertTo(sum, CV_16S);
          sum += n;
          sum.convertTo(m, CV_8U);  // saturates into [0, 255]
        }
      }
      const VisualOdometryResult r = Feed(vo, v, 0.5 * k);
      if (k == 1) {
        ASSERT_EQ(r.status, FrameStatus::kTracked) << r.reason;
        trace[noisy] = r.covariance.block<3, 3>(3, 3).trace();
      }
    }
  }
  EXPECT_GT(trace[1], trace[0]);
}

TEST(VisualOdometry, BlackFrameIsLostAndTheNextFrameRestartsFromTheLastGoodOne) {
  const cv::Mat tex = Texture();
  VisualOdometry vo(TestRig(), MatchOptions());
  ASSERT_EQ(Feed(vo, RenderPair(tex, Step(0)), 0).status, FrameStatus::kFirst);
  const VisualOdometryResult good = Feed(vo, RenderPair(tex, Step(1)), 0.5);
  ASSERT_EQ(good.status, FrameStatus::kTracked);
  const Views black{Image<uint8_t>(kW, kH, 1, 0), Image<uint8_t>(kW, kH, 1, 0)};
  const VisualOdometryResult lost = Feed(vo, black, 1.0);
  EXPECT_EQ(lost.status, FrameStatus::kLost);
  EXPECT_NE(lost.reason.find("textureless"), std::string::npos) << lost.reason;
  // The track holds the last good pose (no jump).
  const VisualOdometryResult next = Feed(vo, RenderPair(tex, Step(2)), 1.5);
  ASSERT_EQ(next.status, FrameStatus::kTracked) << next.reason;
  EXPECT_EQ(next.frames_since_reference, 2);
  EXPECT_LT((next.first_from_current.translation() - Step(2).translation()).norm(),
            2 * testing::kVoPlaneTranslationM);
  EXPECT_EQ((lost.first_from_current.translation() - good.first_from_current.translation()).norm(),
            0.0);
}

TEST(VisualOdometry, BlurredFrameIsLostOrTrackedNeverAJump) {
  const cv::Mat tex = Texture();
  VisualOdometry vo(TestRig(), MatchOptions());
  ASSERT_EQ(Feed(vo, RenderPair(tex, Step(0)), 0).status, FrameStatus::kFirst);
  Views v = RenderPair(tex, Step(1));
  for (Image<uint8_t>* img : {&v.left, &v.right}) {
    cv::Mat m = ToCvMat(img->view());
    cv::GaussianBlur(m, m, cv::Size(0, 0), 12.0);
  }
  const VisualOdometryResult r = Feed(vo, v, 0.5);
  if (r.status == FrameStatus::kTracked) {
    EXPECT_LT((r.reference_from_current.translation() - Step(1).translation()).norm(), 0.1);
  } else {
    EXPECT_EQ(r.status, FrameStatus::kLost);
    EXPECT_FALSE(r.reason.empty());
  }
}

TEST(VisualOdometry, OneFrameAndWrongSizes) {
  const cv::Mat tex = Texture();
  VisualOdometry vo(TestRig(), MatchOptions());
  const VisualOdometryResult r = Feed(vo, RenderPair(tex, Step(0)), 0);
  EXPECT_EQ(r.status, FrameStatus::kFirst);
  EXPECT_EQ(r.first_from_current.translation().norm(), 0.0);
  const Views small{Image<uint8_t>(kW / 2, kH / 2, 1, 0), Image<uint8_t>(kW / 2, kH / 2, 1, 0)};
  try {
    Feed(vo, small, 0.5);
    ADD_FAILURE() << "a frame of the wrong size was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("160x120"), std::string::npos) << e.what();
  }
  VisualOdometryOptions o;
  o.depth = DepthSource::kDisparityMap;
  VisualOdometry needs_map(TestRig(), o);
  EXPECT_THROW(Feed(needs_map, RenderPair(tex, Step(0)), 0), InvalidArgument);
  o = MatchOptions();
  o.per_bucket = 0;
  EXPECT_THROW(VisualOdometry(TestRig(), o), InvalidArgument);
  StereoRig verged = TestRig();
  verged.right_from_left =
      Rigid3d(Eigen::Quaterniond(Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitY())),
              Eigen::Vector3d(-0.3, 0, 0));
  EXPECT_THROW(VisualOdometry(verged, {}), InvalidArgument);
}

TEST(Evaluation, FramePairErrorsAndAlignedDrift) {
  std::vector<Rigid3d> truth, est;
  for (int k = 0; k < 5; ++k) {
    truth.push_back(Step(k));
    // 2 % too long a step, and a fixed rotation of the whole estimate.
    est.push_back(Rigid3d(Step(k).rotation(), 1.02 * Step(k).translation()));
  }
  const std::vector<FramePairError> e = FramePairErrors(est, truth);
  ASSERT_EQ(e.size(), 4u);
  for (const FramePairError& f : e) {
    EXPECT_NEAR(f.translation_pct, 2.0, 0.01);
    EXPECT_LT(f.rotation_deg_per_m, 1e-6);
  }
  std::vector<Eigen::Vector3d> a, b;
  const Rigid3d moved = Motion(0.5, {3, 2, 1});
  for (int k = 0; k < 5; ++k) {
    // A curving track (a straight one leaves the rotation about its line undetermined).
    const Eigen::Vector3d p = Step(k).translation() + Eigen::Vector3d(0, 0.1 * k * k, 0);
    a.push_back(moved * p);
    b.push_back(p);
  }
  EXPECT_LT(RigidAlignedRmsM(a, b), testing::kKabschExact);
}

}  // namespace
}  // namespace terranav::nav
