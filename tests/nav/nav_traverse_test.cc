// A simulated traverse (a minute of driving at 0.8 m/s, 320x240 at 2 Hz: 120 frames) through
// `terranav simulate traverse` and `terranav odometry`: drift, the RMS position error after a
// rigid alignment as a share of the distance driven, of the visual odometry against the truth,
// and against the wheel odometry's drift (README.md, "Visual odometry"). The corner is rounded in
// 22.5 degree steps: the simulator turns the rover on the spot at a waypoint, and a 90 degree turn
// between two frames leaves no view in common (every frame then is lost). The traverse carries the
// simulator's default odometry model (dataset schema 3: wheel slip mean 5 %, sigma 3 %, gyro bias
// 0.01 deg/s), which the visual odometry never reads (it reads images, rig and start pose).
//
// Seeds: seed 5 is the development traverse, on which the module was built and its figures first
// measured (visual odometry 0.40 %, 0.26 % with one refinement round; wheel odometry 1.47 % of
// 47.6 m); seed 11 is the held-out traverse asserted here, chosen before it was ever run (0.15 %,
// 0.27 % with one round, against 1.72 %). The terrain,
// the rocks and the sensor noise all come from the seed. About 14 s of CPU to simulate and 5 s for
// the odometry on 2 cores (a minute of wall time on a loaded machine): the slow label. The 300 m
// runs are documented commands (README.md, "Visual odometry").
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "terranav/nav/track.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace {

using terranav::nav::ReadTrackCsv;
using terranav::nav::TrackRow;

constexpr int kHeldOutSeed = 11;  // the test traverse (seed 5 was the development one, above)

terranav::testing::CommandResult Exec(const std::string& args) {
  return terranav::testing::RunCommand(std::string(TERRANAV_CLI) + " " + args);
}

std::vector<Eigen::Vector3d> Xy(const std::vector<TrackRow>& rows) {
  std::vector<Eigen::Vector3d> out;
  for (const TrackRow& r : rows) out.emplace_back(r.x_m, r.y_m, 0);
  return out;
}

TEST(SimulatedTraverse, VisualOdometryDriftsLessThanWheelOdometry) {
  const std::string base = terranav::testing::TempDir();
  const std::string dir = base + "/traverse";
  const auto sim =
      Exec("simulate traverse --seed " + std::to_string(kHeldOutSeed) +
           " --width-px 320 --height-px 240 --duration-s 59.5 "
           "--path-xy-m '-14,-14;8,-14;10.3,-13.54;12.24,-12.24;13.54,-10.3;14,-8;14,14' -o " +
           dir);
  const char* require = std::getenv("TERRANAV_REQUIRE_EGL");
  if (sim.code == 4 && !(require && std::string(require) == "1")) {
    GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 makes this a failure)";
  }
  ASSERT_EQ(sim.code, 0) << sim.out;
  const auto vo = Exec("odometry " + dir + " -o " + base + "/vo.csv --png " + base + "/vo.png");
  ASSERT_EQ(vo.code, 0) << vo.out;
  std::printf("%s", vo.out.c_str());
  const std::vector<TrackRow> est = ReadTrackCsv(base + "/vo.csv");
  const std::vector<TrackRow> truth = ReadTrackCsv(dir + "/truth/track.csv");
  const std::vector<TrackRow> wheel = ReadTrackCsv(dir + "/odometry.csv");
  ASSERT_EQ(est.size(), 120u);
  ASSERT_EQ(truth.size(), est.size());
  ASSERT_EQ(wheel.size(), est.size());
  int lost = 0;
  for (const TrackRow& r : est) lost += r.status == "vo_lost";
  const double distance_m = terranav::nav::PathLengthM(Xy(truth));
  const double vo_pct = 100 * terranav::nav::RigidAlignedRmsM(Xy(est), Xy(truth)) / distance_m;
  const double wheel_pct = 100 * terranav::nav::RigidAlignedRmsM(Xy(wheel), Xy(truth)) / distance_m;
  std::printf(
      "simulated traverse: %.1f m, %d lost frames; drift (aligned RMS / distance): visual "
      "odometry %.3f %%, wheel odometry %.3f %%\n",
      distance_m, lost, vo_pct, wheel_pct);
  EXPECT_EQ(lost, 0);
  EXPECT_LT(vo_pct, terranav::testing::kTraverseDriftPct);
  EXPECT_LT(vo_pct, terranav::testing::kTraverseDriftShareOfWheel * wheel_pct);
}

}  // namespace
