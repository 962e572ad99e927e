// Stage 2 and the whole planner on synthetic terrains made here (a tilted plain with boulders
// dropped by a seeded generator, analytic planes): the hierarchical search never leaves its
// corridor, never crosses an impassable cell, respects the tether and costs within 5 % of the
// single-stage search over the whole map; its path, driven with the contact-plane model over the
// same terrain, neither tips over nor collides. The planner's defaults were set from the rovers'
// figures (README.md, "Path planning"), not on these terrains.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "terranav/plan/cost_map.h"
#include "terranav/plan/drive.h"
#include "terranav/plan/planner.h"
#include "terranav/plan/rover.h"
#include "testing/tolerances.h"

namespace terranav::plan {
namespace {

// side_m square centred on the origin, posting_m, a plane rising tilt_x towards the east, and
// `boulders` hemispheres of radius [0.1, 0.4] m from a fixed seed.
ElevationGrid BoulderField(double side_m, double posting_m, double tilt_x, int boulders,
                           uint32_t seed) {
  ElevationGrid g;
  const int n = static_cast<int>(std::lround(side_m / posting_m)) + 1;
  g.posting_m = posting_m;
  g.x0_m = -0.5 * side_m;
  g.y0_m = 0.5 * side_m;
  g.height_m = Image<double>(n, n);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> pos(-0.5 * side_m, 0.5 * side_m), rad(0.1, 0.4);
  std::vector<Eigen::Vector3d> rocks;
  for (int i = 0; i < boulders; ++i) {
    Eigen::Vector3d r(pos(rng), pos(rng), rad(rng));
    // Keep the test's start and goal areas clear.
    if (std::hypot(r.x() + 0.3 * side_m, r.y() + 0.3 * side_m) < 1.0 ||
        std::hypot(r.x() - 0.3 * side_m, r.y() - 0.3 * side_m) < 1.0) {
      continue;
    }
    rocks.push_back(r);
  }
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double px = g.X(x), py = g.Y(y);
      double z = tilt_x * px;
      for (const auto& r : rocks) {
        const double d2 = (px - r.x()) * (px - r.x()) + (py - r.y()) * (py - r.y());
        if (d2 < r.z() * r.z()) z = std::max(z, tilt_x * px + std::sqrt(r.z() * r.z() - d2));
      }
      g.height_m(x, y) = z;
    }
  }
  return g;
}

RoverModel SimRover() {
  RoverModel r;  // the simulator's rover (tools/rovers/sim_rover.json)
  r.length_m = 0.9, r.width_m = 0.8, r.wheelbase_m = 0.8, r.track_m = 0.7;
  r.clearance_m = 0.2, r.max_step_m = 0.15, r.max_slope_rad = 25 * M_PI / 180;
  r.cg_height_m = 0.4;
  return r;
}

void ExpectPathValid(const PlanResult& r, const TravelCostMap& map, bool check_corridor) {
  ASSERT_TRUE(r.success) << r.reason;
  for (size_t i = 1; i < r.poses.size(); ++i) {
    const RoverPose2d& a = r.poses[i - 1];
    const RoverPose2d& b = r.poses[i];
    const double d = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    if (d > 0) {  // a straight translation along the heading, forward or backward
      const double along =
          (b.x_m - a.x_m) * std::sin(b.heading_rad) + (b.y_m - a.y_m) * std::cos(b.heading_rad);
      EXPECT_NEAR(std::abs(along), d, 1e-9 * std::max(1.0, d)) << "pose " << i;
    }
    const int n = static_cast<int>(std::ceil(d / (0.25 * map.posting_m))) + 1;
    for (int k = 0; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      const int cx = static_cast<int>(std::lround(map.Col(a.x_m + t * (b.x_m - a.x_m))));
      const int cy = static_cast<int>(std::lround(map.Row(a.y_m + t * (b.y_m - a.y_m))));
      ASSERT_TRUE(cx >= 0 && cy >= 0 && cx < map.width() && cy < map.height());
      ASSERT_FALSE(map.impassable(cx, cy)) << "pose " << i << " crosses an impassable cell";
      if (check_corridor) {
        ASSERT_TRUE(r.corridor(cx, cy)) << "pose " << i << " leaves the corridor";
      }
    }
  }
}

TEST(PlanPlannerTest, HierarchicalStaysInCorridorAndCostsWithinFivePercentOfSingleStage) {
  const ElevationGrid dem = BoulderField(10, 0.05, 0.05, 60, 11);
  const RoverModel rover = SimRover();
  const TravelCostMap map = ComputeTravelCostMap(dem, rover);
  const RoverPose2d start{-3, -3, 0}, goal{3, 3, M_PI / 2};
  for (const Connectivity conn : {Connectivity::k8, Connectivity::k4}) {
    PlannerOptions o;
    o.connectivity = conn;
    const PlanResult h = PlanPath(dem, map, rover, start, goal, o);
    ExpectPathValid(h, map, true);
    o.single_stage = true;
    const PlanResult s = PlanPath(dem, map, rover, start, goal, o);
    ExpectPathValid(s, map, false);
    EXPECT_LE(h.cost.Total(), (1 + testing::kHierarchicalCostRel) * s.cost.Total());
    EXPECT_LT(h.stats.corridor_cells, static_cast<size_t>(map.width()) * map.height());
    EXPECT_NEAR(h.poses.front().x_m, start.x_m, 1e-12);
    EXPECT_NEAR(h.poses.back().y_m, goal.y_m, 1e-12);
    EXPECT_NEAR(h.poses.back().heading_rad, goal.heading_rad, 1e-12);
    // Driven over the same terrain with the contact-plane model: no tip-over, no collision,
    // margin at least the planner's unused share of the limit.
    const DriveReport drive =
        EvaluateDrive([&](double x, double y) { return dem.HeightAt(x, y); }, h.poses, rover);
    EXPECT_TRUE(drive.success) << drive.ToJson();
    EXPECT_EQ(drive.tipovers, 0);
    EXPECT_EQ(drive.collisions, 0) << drive.ToJson();
    EXPECT_GE(drive.min_tipover_margin, 0.5) << drive.ToJson();
  }
}

// The failure of the 1 km dom1 surface model (README.md, "Path planning"), small: a wall two
// cells thick fills 40 % of the 5-cell stage-1 blocks it crosses, so they stay open and stage 1
// goes straight through it; the only gap is 24 m away at the far end of the wall, beyond any
// corridor a fixed number of widenings gives. The hierarchical planner must still find the path
// the single-stage search finds (it widens its corridor until the path is found or the corridor
// holds the whole map). A hand-made cost map on flat ground: the wall is impassable, everything
// else costs 1.
TEST(PlanPlannerTest, CorridorThroughAThinWallWidensUntilItFindsTheFarGap) {
  ElevationGrid dem;
  const int w = 80, h = 120;  // 20 m x 30 m at 25 cm
  dem.posting_m = 0.25;
  dem.x0_m = -10;
  dem.y0_m = 15;
  dem.height_m = Image<double>(w, h, 1, 0.0);
  TravelCostMap map;
  map.x0_m = dem.x0_m, map.y0_m = dem.y0_m, map.posting_m = dem.posting_m;
  map.cost = Image<float>(w, h, 1, 1.0f);
  map.point_cost = Image<float>(w, h, 1, 1.0f);
  map.impassable = Image<uint8_t>(w, h, 1, 0);
  map.obstacle = Image<uint8_t>(w, h, 1, 0);
  for (int y = 8; y < h; ++y) {     // rows 0-7 (the northern 2 m) are the gap
    for (const int x : {41, 42}) {  // block column 8 holds columns 40-44
      map.cost(x, y) = map.point_cost(x, y) = std::numeric_limits<float>::infinity();
      map.impassable(x, y) = map.obstacle(x, y) = 1;
    }
  }
  const RoverModel rover = SimRover();
  const RoverPose2d start{-3, -12, 0}, goal{3, -12, M_PI};
  PlannerOptions o;
  o.single_stage = true;
  const PlanResult s = PlanPath(dem, map, rover, start, goal, o);
  ExpectPathValid(s, map, false);
  o.single_stage = false;
  const PlanResult hp = PlanPath(dem, map, rover, start, goal, o);
  ExpectPathValid(hp, map, true);
  EXPECT_LE(hp.cost.Total(), (1 + testing::kHierarchicalCostRel) * s.cost.Total());
  EXPECT_GT(hp.stats.corridor_margin_used, 2);  // more than the one widening that used to fail
}

// An obstacle's halo is counted once: a 0.5 m wall across a 6 m map at 5 cm with a 1.3 m gap
// for the 0.8 m wide simulator's rover. The cost map's footprint plane blocks the centre within
// about half the footprint (0.45 m) of the wall, leaving 0.4 m of the gap for the centre; when
// the footprint's evaluation points were also held to that halo, the rover needed 0.9 m + its
// width + 2 safety margins (1.74 m) and the gap was closed. Now the points are held to the wall's
// own cells (steps) and the belly to the clearance, and the rover drives through.
TEST(PlanPlannerTest, ANarrowGapStaysOpen) {
  ElevationGrid dem;
  const int n = 121;  // 6 m at 5 cm
  dem.posting_m = 0.05;
  dem.x0_m = -3;
  dem.y0_m = 3;
  dem.height_m = Image<double>(n, n, 1, 0.0);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double px = dem.X(x), py = dem.Y(y);
      if (std::abs(py) <= 0.15 && std::abs(px) > 0.65) dem.height_m(x, y) = 0.5;
    }
  }
  const RoverModel rover = SimRover();
  const TravelCostMap map = ComputeTravelCostMap(dem, rover);
  const RoverPose2d start{0, -2, 0}, goal{0, 2, 0};
  for (const bool single : {true, false}) {
    PlannerOptions o;
    o.single_stage = single;
    const PlanResult r = PlanPath(dem, map, rover, start, goal, o);
    ExpectPathValid(r, map, !single);
    const DriveReport drive =
        EvaluateDrive([&](double x, double y) { return dem.HeightAt(x, y); }, r.poses, rover);
    EXPECT_TRUE(drive.success) << drive.ToJson();
    EXPECT_EQ(drive.collisions, 0) << drive.ToJson();
  }
}

TEST(PlanPlannerTest, TetherLimitsThePath) {
  const ElevationGrid dem = BoulderField(10, 0.05, 0.0, 60, 11);
  RoverModel rover = SimRover();
  const TravelCostMap map = ComputeTravelCostMap(dem, rover);
  const RoverPose2d start{-3, -3, 0}, goal{3, 3, 0};
  PlannerOptions o;
  o.lander_xy_m = {-3, -4};  // 1 m behind the start
  const double straight = 1 + std::hypot(6, 6);
  o.tether_max_length_m = 0.9 * straight;
  const PlanResult short_tether = PlanPath(dem, map, rover, start, goal, o);
  EXPECT_FALSE(short_tether.success);
  EXPECT_EQ(short_tether.termination, PlanTermination::kTetherTooShort);
  o.tether_max_length_m = 1.08 * straight;
  const PlanResult r = PlanPath(dem, map, rover, start, goal, o);
  if (r.success) {
    EXPECT_LE(r.tether_m, o.tether_max_length_m + 1e-9);
    EXPECT_NEAR(r.tether_m, 1 + r.length_m, 1e-9);
  } else {
    EXPECT_EQ(r.termination, PlanTermination::kNoPath);
  }
  o.tether_max_length_m = 3 * straight;
  const PlanResult free = PlanPath(dem, map, rover, start, goal, o);
  ASSERT_TRUE(free.success) << free.reason;
  EXPECT_LE(free.tether_m, o.tether_max_length_m);
}

TEST(PlanPlannerTest, ImpassableStartOrGoalIsAResult) {
  ElevationGrid dem = BoulderField(6, 0.05, 0.0, 0, 1);
  // A 0.5 m high block, steeper than any limit, around (1, 1).
  for (int y = 0; y < dem.height(); ++y) {
    for (int x = 0; x < dem.width(); ++x) {
      if (std::abs(dem.X(x) - 1) < 0.3 && std::abs(dem.Y(y) - 1) < 0.3) dem.height_m(x, y) = 0.5;
    }
  }
  const RoverModel rover = SimRover();
  const TravelCostMap map = ComputeTravelCostMap(dem, rover);
  const PlanResult a = PlanPath(dem, map, rover, {1, 1, 0}, {-1.5, -1.5, 0});
  EXPECT_EQ(a.termination, PlanTermination::kStartImpassable);
  EXPECT_FALSE(a.reason.empty());
  const PlanResult b = PlanPath(dem, map, rover, {-1.5, -1.5, 0}, {1, 1, 0});
  EXPECT_EQ(b.termination, PlanTermination::kGoalImpassable);
  EXPECT_THROW(PlanPath(dem, map, rover, {-1.5, -1.5, NAN}, {1, 1, 0}), InvalidArgument);
  EXPECT_THROW(PlanPath(dem, map, rover, {-10, 0, 0}, {1, 1, 0}), InvalidArgument);
}

TEST(PlanCostMapTest, SlopeAndLimitsOnAnalyticPlanes) {
  const RoverModel rover = SimRover();
  for (const double deg : {5.0, 15.0, 30.0}) {
    ElevationGrid g = BoulderField(6, 0.05, std::tan(deg * M_PI / 180), 0, 1);
    const TravelCostMap m = ComputeTravelCostMap(g, rover);
    const int c = m.width() / 2;
    EXPECT_NEAR(m.slope_rad(c, c), deg * M_PI / 180, testing::kCostMapTermAbs);
    EXPECT_NEAR(m.roughness_m(c, c), 0, testing::kCostMapTermAbs);
    // A step is a jump beyond a ramp at the slope limit: none below it, some above it.
    if (deg < 25) {
      EXPECT_NEAR(m.step_m(c, c), 0, testing::kCostMapTermAbs);
    } else {
      // Largest between east-west neighbours (one posting apart, the whole rise).
      EXPECT_NEAR(m.step_m(c, c), 0.05 * (std::tan(deg * M_PI / 180) - std::tan(25 * M_PI / 180)),
                  testing::kCostMapTermAbs);
    }
    EXPECT_EQ(m.impassable(c, c), deg > 25 ? 1 : 0);
  }
  // Rover wider than the map: a clear error.
  ElevationGrid tiny = BoulderField(0.5, 0.05, 0, 0, 1);
  EXPECT_THROW(ComputeTravelCostMap(tiny, rover), InvalidArgument);
}

TEST(PlanDriveTest, TiltedPlaneMarginIsAnalyticAndABoulderUnderTheBellyCollides) {
  const RoverModel rover = SimRover();
  const double slope = 10 * M_PI / 180;
  auto plane = [&](double x, double) { return std::tan(slope) * x; };
  // Driving north across the slope: roll = the slope; margin = 1 - slope / roll limit.
  const std::vector<RoverPose2d> poses{{0, 0, 0}, {0, 1, 0}, {0, 1, M_PI / 2}};
  const DriveReport r = EvaluateDrive(plane, poses, rover);
  EXPECT_TRUE(r.success);
  EXPECT_NEAR(r.min_tipover_margin, 1 - slope / rover.RollLimitRad(), 1e-9);
  EXPECT_NEAR(r.length_m, 1, 1e-12);
  auto bump = [&](double x, double y) { return std::hypot(x, y - 0.5) < 0.1 ? 0.3 : 0.0; };
  const DriveReport c = EvaluateDrive(bump, {{0, 0, 0}, {0, 1, 0}}, rover);
  EXPECT_FALSE(c.success);
  EXPECT_GT(c.collisions, 0);
  EXPECT_NEAR(c.max_intrusion_m, 0.1, 1e-9);
}

}  // namespace
}  // namespace terranav::plan
