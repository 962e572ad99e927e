// The simulator's odometry model (terranav/sim/scenario.h RoverOptions, README.md "Simulated
// dataset") against its statement, without rendering (PlanTraverse computes every observation
// but the images): the gyro's heading error grows as bias x time with an angle random walk, the
// wheels' slip has the stated mean and sigma and grows uphill, the accelerometer's gravity has
// the stated roll and pitch noise, and the dead-reckoning drift of a 300 m traverse with the
// defaults is a few percent of its distance (the figure visual odometry must beat).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"
#include "testing/tolerances.h"

namespace terranav::sim {
namespace {

using testing::kSamplingStandardErrors;

// A plane rising at slope_deg towards +x, width_m x 20 m at 1 m posting, centred on the origin.
Terrain Ramp(double width_m, double slope_deg) {
  Terrain t;
  t.posting_m = 1;
  const int w = static_cast<int>(width_m) + 1;
  t.origin_x_m = -0.5 * width_m;
  t.origin_y_m = 10;
  t.height_m = Image<float>(w, 21);
  const double rise = std::tan(slope_deg * M_PI / 180);
  for (int r = 0; r < 21; ++r) {
    for (int c = 0; c < w; ++c)
      t.height_m(c, r) = static_cast<float>(rise * (t.origin_x_m + c * t.posting_m));
  }
  return t;
}

RoverOptions StraightDrive(double from_x_m, double to_x_m, uint64_t seed) {
  RoverOptions o;
  o.path_xy_m = {Eigen::Vector2d(from_x_m, 0), Eigen::Vector2d(to_x_m, 0)};
  o.max_frames = 4000;
  o.seed = seed;
  return o;
}

double Yaw(const Rigid3d& site_from_rover) {
  const Eigen::Vector3d fx = site_from_rover.RotationMatrix().col(0);
  return std::atan2(fx.y(), fx.x());
}

// The slip of every step, as the rover's observations and the truth give it:
// 1 - (true 3D step) / (the wheels' step).
std::vector<double> StepSlips(const std::vector<RoverFrame>& frames) {
  std::vector<double> s;
  for (size_t k = 1; k < frames.size(); ++k) {
    const double ds =
        (frames[k].site_from_rover.translation() - frames[k - 1].site_from_rover.translation())
            .norm();
    s.push_back(1 - ds / (frames[k].wheel_distance_m - frames[k - 1].wheel_distance_m));
  }
  return s;
}

void MeanSigma(const std::vector<double>& v, double* mean, double* sigma) {
  double m = 0, q = 0;
  for (double x : v) m += x;
  m /= v.size();
  for (double x : v) q += (x - m) * (x - m);
  *mean = m;
  *sigma = std::sqrt(q / (v.size() - 1));
}

// Mean and sigma of max(0, X), X ~ N(mu, s): the model clamps the slip at 0 (a wheel does not
// under-read on level ground); the upper clamp at 0.9 is 28 sigma away and left out.
void ClampedNormal(double mu, double s, double* mean, double* sigma) {
  const double a = mu / s;
  const double phi = std::exp(-0.5 * a * a) / std::sqrt(2 * M_PI);
  const double cdf = 0.5 * std::erfc(-a / std::sqrt(2.0));
  *mean = mu * cdf + s * phi;
  const double second = (mu * mu + s * s) * cdf + mu * s * phi;
  *sigma = std::sqrt(second - *mean * *mean);
}

TEST(SimOdometry, GyroHeadingErrorGrowsAsBiasTimesTime) {
  const Terrain t = Ramp(400, 0);
  RoverOptions o = StraightDrive(-190, 190, 11);  // 380 m, 475 s, 951 frames
  const std::vector<RoverFrame> f = PlanTraverse(t, o);
  ASSERT_EQ(f.size(), 951u);
  const double bias = TraverseGyroBias(o);
  EXPECT_DOUBLE_EQ(std::abs(bias), o.gyro_bias_deg_per_s * M_PI / 180);
  // The heading error's increments: bias dt plus white noise of sigma ARW sqrt(dt).
  const double dt = 1 / o.frame_rate_hz;
  std::vector<double> increments;
  double previous = 0;
  for (const RoverFrame& fr : f) {
    const double e = std::remainder(fr.odometry.z() - Yaw(fr.site_from_rover), 2 * M_PI);
    if (fr.index > 0) increments.push_back(e - previous);
    previous = e;
  }
  EXPECT_EQ(std::remainder(f[0].odometry.z() - Yaw(f[0].site_from_rover), 2 * M_PI), 0.0)
      << "the gyro starts from the known start heading";
  const double arw_rad_per_sqrt_s = o.gyro_noise_deg_per_sqrt_s * M_PI / 180;
  const double step_sigma = arw_rad_per_sqrt_s * std::sqrt(dt);
  double mean = 0, sigma = 0;
  MeanSigma(increments, &mean, &sigma);
  const double n = increments.size();
  EXPECT_NEAR(mean, bias * dt, kSamplingStandardErrors * step_sigma / std::sqrt(n));
  EXPECT_NEAR(sigma, step_sigma, kSamplingStandardErrors * step_sigma / std::sqrt(2 * n));
  // After the whole drive: bias x time (4.75 deg), within the random walk's spread.
  const double total_s = f.back().time_s;
  const double final_error =
      std::remainder(f.back().odometry.z() - Yaw(f.back().site_from_rover), 2 * M_PI);
  EXPECT_NEAR(final_error, bias * total_s,
              kSamplingStandardErrors * arw_rad_per_sqrt_s * std::sqrt(total_s));
  std::printf("gyro: heading error after %.0f s %.3f deg (bias x time %.3f deg)\n", total_s,
              final_error * 180 / M_PI, bias * total_s * 180 / M_PI);
  // The sign of the bias is the seed's: some seed among a few has the other one.
  bool other_sign = false;
  for (uint64_t seed = 1; seed <= 8; ++seed) {
    o.seed = seed;
    other_sign |= TraverseGyroBias(o) == -bias;
  }
  EXPECT_TRUE(other_sign);
}

TEST(SimOdometry, SlipOverReadsWithTheStatedMeanAndSigma) {
  const Terrain t = Ramp(400, 0);
  const RoverOptions o = StraightDrive(-190, 190, 12);
  const std::vector<double> s = StepSlips(PlanTraverse(t, o));
  double mean = 0, sigma = 0, want_mean = 0, want_sigma = 0;
  MeanSigma(s, &mean, &sigma);
  ClampedNormal(o.slip_mean, o.slip_sigma, &want_mean, &want_sigma);
  const double n = s.size();
  EXPECT_NEAR(mean, want_mean, kSamplingStandardErrors * want_sigma / std::sqrt(n));
  EXPECT_NEAR(sigma, want_sigma, kSamplingStandardErrors * want_sigma / std::sqrt(2 * n));
  std::printf("slip on level ground: mean %.4f sigma %.4f (model %.4f, %.4f)\n", mean, sigma,
              want_mean, want_sigma);
}

TEST(SimOdometry, MoreSlipUphillThanOnTheLevelOrDownhill) {
  const double slope_deg = 10;
  const Terrain t = Ramp(120, slope_deg);
  RoverOptions up = StraightDrive(-55, 55, 13), down = StraightDrive(55, -55, 13);
  double up_mean = 0, up_sigma = 0, down_mean = 0, down_sigma = 0;
  const std::vector<double> su = StepSlips(PlanTraverse(t, up));
  const std::vector<double> sd = StepSlips(PlanTraverse(t, down));
  MeanSigma(su, &up_mean, &up_sigma);
  MeanSigma(sd, &down_mean, &down_sigma);
  double want_up = 0, want_up_sigma = 0, want_down = 0, want_down_sigma = 0;
  ClampedNormal(up.slip_mean + up.slip_slope_gain_per_deg * slope_deg, up.slip_sigma, &want_up,
                &want_up_sigma);
  ClampedNormal(down.slip_mean, down.slip_sigma, &want_down, &want_down_sigma);
  EXPECT_NEAR(up_mean, want_up, kSamplingStandardErrors * want_up_sigma / std::sqrt(su.size()));
  EXPECT_NEAR(down_mean, want_down,
              kSamplingStandardErrors * want_down_sigma / std::sqrt(sd.size()));
  EXPECT_GT(up_mean, down_mean + 0.05);
  std::printf("slip at %.0f deg: uphill %.4f (model %.4f), downhill %.4f (model %.4f)\n", slope_deg,
              up_mean, want_up, down_mean, want_down);
}

TEST(SimOdometry, GravityHasTheStatedRollAndPitchNoise) {
  const Terrain t = Ramp(400, 0);
  const RoverOptions o = StraightDrive(-190, 190, 14);
  const std::vector<RoverFrame> f = PlanTraverse(t, o);
  std::vector<double> roll, pitch;
  for (const RoverFrame& fr : f) {
    const Eigen::Vector3d truth =
        fr.site_from_rover.rotation().conjugate() * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d g = fr.gravity_direction_rover;
    EXPECT_NEAR(g.norm(), 1, 1e-12);
    // On level ground the true direction is (0, 0, -1): a roll about x moves it along y, a
    // pitch about y along x.
    EXPECT_LT((truth - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9);
    roll.push_back(std::atan2(-g.y(), -g.z()));
    pitch.push_back(std::asin(-g.x()));
  }
  for (const std::vector<double>* v : {&roll, &pitch}) {
    double mean = 0, sigma = 0;
    MeanSigma(*v, &mean, &sigma);
    const double n = v->size(), s = o.gravity_noise_deg * M_PI / 180;
    EXPECT_NEAR(mean, 0, kSamplingStandardErrors * s / std::sqrt(n));
    EXPECT_NEAR(sigma, s, kSamplingStandardErrors * s / std::sqrt(2 * n));
  }
}

// RMS of the position error after the rigid (rotation about z and translation) alignment of the
// odometry's track onto the truth's, as a share of the distance driven: issue 15's drift measure.
double AlignedRmsShare(const std::vector<RoverFrame>& f, double distance_m) {
  Eigen::Vector2d mo = Eigen::Vector2d::Zero(), mt = Eigen::Vector2d::Zero();
  for (const RoverFrame& fr : f) {
    mo += fr.odometry.head<2>();
    mt += fr.site_from_rover.translation().head<2>();
  }
  mo /= f.size();
  mt /= f.size();
  double sxx = 0, sxy = 0;  // the 2D Procrustes rotation: atan2(sum cross, sum dot)
  for (const RoverFrame& fr : f) {
    const Eigen::Vector2d a = fr.odometry.head<2>() - mo;
    const Eigen::Vector2d b = fr.site_from_rover.translation().head<2>() - mt;
    sxx += a.dot(b);
    sxy += a.x() * b.y() - a.y() * b.x();
  }
  const Eigen::Rotation2Dd r(std::atan2(sxy, sxx));
  double sq = 0;
  for (const RoverFrame& fr : f) {
    const Eigen::Vector2d a = r * (fr.odometry.head<2>() - mo);
    sq += (a - (fr.site_from_rover.translation().head<2>() - mt)).squaredNorm();
  }
  return std::sqrt(sq / f.size()) / distance_m;
}

TEST(SimOdometry, DeadReckoningDriftOf300MetresIsAFewPercent) {
  const auto start = std::chrono::steady_clock::now();
  TerrainGenOptions g;
  g.extent_m = 320;
  g.posting_m = 0.5;
  g.seed = 15;
  g.rock_k = 0;  // rocks up to 2 m would tilt the rover past max_tilt on a 300 m path
  g.albedo_oversample = 1;
  const Terrain t = GenerateTerrain(g);
  RoverOptions o;
  o.path_xy_m = {Eigen::Vector2d(-150, -50), Eigen::Vector2d(0, -10), Eigen::Vector2d(150, -40)};
  o.max_frames = 2000;
  o.seed = 15;
  const std::vector<RoverFrame> f = PlanTraverse(t, o);
  double distance_m = 0;
  for (size_t k = 1; k < f.size(); ++k)
    distance_m +=
        (f[k].site_from_rover.translation() - f[k - 1].site_from_rover.translation()).norm();
  ASSERT_GT(distance_m, 290);
  const double end_share =
      (f.back().odometry.head<2>() - f.back().site_from_rover.translation().head<2>()).norm() /
      distance_m;
  const double rms_share = AlignedRmsShare(f, distance_m);
  std::printf(
      "dead reckoning over %.1f m with the defaults: end error %.2f %% of distance, RMS after "
      "rigid alignment %.2f %% (visual odometry must beat a third: %.2f %%)\n",
      distance_m, 100 * end_share, 100 * rms_share, 100 * rms_share / 3);
  // A few percent: worth beating (issue 15: the old 0.3 deg/m curled into a circle), not more
  // than the 5 % slip and 4.7 deg of gyro drift can make.
  EXPECT_GT(end_share, 0.01);
  EXPECT_LT(end_share, 0.10);
  EXPECT_GT(rms_share, 0.002);
  EXPECT_LT(rms_share, 0.05);
  // Same seed, same odometry; another seed, another.
  const std::vector<RoverFrame> again = PlanTraverse(t, o);
  ASSERT_EQ(again.size(), f.size());
  for (size_t k = 0; k < f.size(); ++k) {
    ASSERT_EQ(again[k].odometry, f[k].odometry);
    ASSERT_EQ(again[k].gravity_direction_rover, f[k].gravity_direction_rover);
  }
  o.seed = 16;
  EXPECT_NE(PlanTraverse(t, o).back().odometry, f.back().odometry);
  std::printf("(%.1f s)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
}

}  // namespace
}  // namespace terranav::sim
