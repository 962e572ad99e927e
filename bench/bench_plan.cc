// Planner benchmarks: hierarchical A* against the single-stage pose search in one run, on a
// 20 m x 20 m map at 2 cm (1000 x 1000 cells, the Nanokhod-class rover) and on the real 1 km map
// at 1 m of ../shared/data (dom1_32_356_5699_1_nw_2020.tif, the simulator's rover); stage 1's
// expanded nodes per second on that map's million cells. Counters: cost (path cost), expanded.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "plan/internal/grid_astar.h"
#include "terranav/plan/cost_map.h"
#include "terranav/plan/planner.h"
#include "terranav/plan/rover.h"

namespace terranav::plan {
namespace {

std::string DataDir() {
  const char* d = std::getenv("TERRANAV_DATA_DIR");
  return d ? d : std::string(TERRANAV_SOURCE_DIR) + "/../shared/data";
}

RoverModel Nanokhod() {
  return ReadRoverJson(std::string(TERRANAV_SOURCE_DIR) + "/tools/rovers/nanokhod.json");
}
RoverModel SimRover() {
  return ReadRoverJson(std::string(TERRANAV_SOURCE_DIR) + "/tools/rovers/sim_rover.json");
}

// 20 m x 20 m at 2 cm: gentle undulation and 300 seeded boulders (up to 15 cm high).
const ElevationGrid& SiteMap() {
  static const ElevationGrid g = [] {
    ElevationGrid e;
    e.posting_m = 0.02;
    e.x0_m = -10, e.y0_m = 10;
    e.height_m = Image<double>(1000, 1000);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> pos(-10, 10), rad(0.03, 0.15);
    std::vector<Eigen::Vector3d> rocks;
    for (int i = 0; i < 300; ++i) {
      const Eigen::Vector3d r(pos(rng), pos(rng), rad(rng));
      if (std::abs(std::abs(r.x()) - 8) < 1 && std::abs(std::abs(r.y()) - 8) < 1) continue;
      rocks.push_back(r);  // the start and goal areas stay clear
    }
    for (int y = 0; y < 1000; ++y) {
      for (int x = 0; x < 1000; ++x) {
        const double px = e.X(x), py = e.Y(y);
        e.height_m(x, y) = 0.3 * std::sin(px / 3) * std::cos(py / 4);
      }
    }
    for (const auto& r : rocks) {
      const int c0 = static_cast<int>(e.Col(r.x())), r0 = static_cast<int>(e.Row(r.y()));
      const int k = static_cast<int>(r.z() / 0.02) + 1;
      for (int y = std::max(0, r0 - k); y <= std::min(999, r0 + k); ++y) {
        for (int x = std::max(0, c0 - k); x <= std::min(999, c0 + k); ++x) {
          const double d2 = std::pow(e.X(x) - r.x(), 2) + std::pow(e.Y(y) - r.y(), 2);
          if (d2 < r.z() * r.z()) e.height_m(x, y) += std::sqrt(r.z() * r.z() - d2);
        }
      }
    }
    return e;
  }();
  return g;
}

Eigen::Vector2i NearestPassable(const TravelCostMap& map, int cx, int cy) {
  for (int r = 0; r < std::max(map.width(), map.height()); ++r) {
    for (int y = std::max(0, cy - r); y <= std::min(map.height() - 1, cy + r); ++y) {
      for (int x = std::max(0, cx - r); x <= std::min(map.width() - 1, cx + r); ++x) {
        if (!map.impassable(x, y)) return {x, y};
      }
    }
  }
  return {cx, cy};
}

void RunPlan(benchmark::State& state, const ElevationGrid& dem, const RoverModel& rover,
             RoverPose2d start, RoverPose2d goal, bool single) {
  TravelCostOptions tco;
  tco.mast_xy_m = {dem.X(0.5 * dem.width()), dem.Y(0.5 * dem.height())};
  const TravelCostMap map = ComputeTravelCostMap(dem, rover, tco);
  PlannerOptions o;
  o.single_stage = single;
  o.lander_xy_m = {start.x_m, start.y_m};
  o.tether_max_length_m = 1e6;  // the bench compares searches, not tethers
  // Start and goal on the nearest passable cells of the map.
  for (RoverPose2d* p : {&start, &goal}) {
    const Eigen::Vector2i c = NearestPassable(map, static_cast<int>(std::lround(map.Col(p->x_m))),
                                              static_cast<int>(std::lround(map.Row(p->y_m))));
    p->x_m = map.X(c.x()), p->y_m = map.Y(c.y());
  }
  PlanResult r;
  for (auto _ : state) {
    r = PlanPath(dem, map, rover, start, goal, o);
    benchmark::DoNotOptimize(r.cost);
  }
  if (!r.success) {
    state.SkipWithError(r.reason.c_str());
    return;
  }
  state.counters["cost"] = r.cost.Total();
  state.counters["stage1_expanded"] = static_cast<double>(r.stats.stage1_expanded);
  state.counters["stage2_expanded"] = static_cast<double>(r.stats.stage2_expanded);
  state.counters["stage1_ms"] = r.stats.stage1_ms;
  state.SetLabel("CPU, one thread");
}

void BM_Site_Hierarchical(benchmark::State& s) {
  RunPlan(s, SiteMap(), Nanokhod(), {-8, -8, 0}, {8, 8, 0}, false);
}
void BM_Site_SingleStage(benchmark::State& s) {
  RunPlan(s, SiteMap(), Nanokhod(), {-8, -8, 0}, {8, 8, 0}, true);
}

const ElevationGrid* KmMap() {
  static const ElevationGrid* g = []() -> const ElevationGrid* {
    const std::string p = DataDir() + "/geotiff-test-data-dems/dom1_32_356_5699_1_nw_2020.tif";
    if (!std::filesystem::exists(p)) return nullptr;
    return new ElevationGrid(ReadElevationGrid(p));
  }();
  return g;
}
// The surface model is cut up by buildings and trees: the start near the south-west corner and
// the goal the farthest cell towards the north-east that the map grid connects to it.
std::pair<RoverPose2d, RoverPose2d> KmPair() {
  static const std::pair<RoverPose2d, RoverPose2d> pair = [] {
    const ElevationGrid& g = *KmMap();
    TravelCostOptions tco;
    tco.mast_xy_m = {g.X(0.5 * g.width()), g.Y(0.5 * g.height())};
    const TravelCostMap map = ComputeTravelCostMap(g, SimRover(), tco);
    const Eigen::Vector2i s = NearestPassable(map, g.width() / 10, g.height() * 9 / 10);
    internal::GridAStar astar;
    Eigen::Vector2i t = s;
    for (int d = g.width() * 8 / 10; d > g.width() / 10; d -= 10) {
      const Eigen::Vector2i c = NearestPassable(map, d, g.height() - 1 - d);
      if (astar.Search(map.cost, map.impassable, s, c, Connectivity::k8).success) {
        t = c;
        break;
      }
    }
    return std::make_pair(RoverPose2d{map.X(s.x()), map.Y(s.y()), 0},
                          RoverPose2d{map.X(t.x()), map.Y(t.y()), 0});
  }();
  return pair;
}
void BM_Km_Hierarchical(benchmark::State& s) {
  if (!KmMap()) return s.SkipWithError("no ../shared/data");
  RunPlan(s, *KmMap(), SimRover(), KmPair().first, KmPair().second, false);
  s.counters["straight_m"] = std::hypot(KmPair().second.x_m - KmPair().first.x_m,
                                        KmPair().second.y_m - KmPair().first.y_m);
}
void BM_Km_SingleStage(benchmark::State& s) {
  if (!KmMap()) return s.SkipWithError("no ../shared/data");
  RunPlan(s, *KmMap(), SimRover(), KmPair().first, KmPair().second, true);
}

// Stage 1 alone on the 1 km map's million cells (coarse cell = one map cell): nodes per second.
// Impassable cells cost 100 instead of being blocked, so that the search crosses the whole
// million-cell grid corner to corner (blocked, the surface model falls apart in pieces).
void BM_Km_Stage1(benchmark::State& state) {
  if (!KmMap()) return state.SkipWithError("no ../shared/data");
  const RoverModel rover = SimRover();
  TravelCostOptions tco;
  tco.range_sigma_coefficient = 0;
  const TravelCostMap map = ComputeTravelCostMap(*KmMap(), rover, tco);
  internal::GridAStar astar;
  // Impassable cells cost 100 instead of being blocked, so that the search crosses the whole
  // million-cell grid corner to corner (blocked, the surface model falls apart in pieces).
  Image<float> cost = map.cost;
  const Image<uint8_t> open(map.width(), map.height(), 1, 0);
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      if (map.impassable(x, y)) cost(x, y) = 100;
    }
  }
  const Eigen::Vector2i start(0, 0), goal(map.width() - 1, map.height() - 1);
  size_t expanded = 0;
  internal::GridPathResult r;
  for (auto _ : state) {
    r = astar.Search(cost, open, start, goal, Connectivity::k8);
    expanded += r.expanded;
    benchmark::DoNotOptimize(r.cost);
  }
  state.counters["expanded_per_s"] =
      benchmark::Counter(static_cast<double>(expanded), benchmark::Counter::kIsRate);
  state.counters["expanded"] = static_cast<double>(r.expanded);
  state.counters["cost"] = r.cost;
  state.SetLabel("CPU, one thread");
}

BENCHMARK(BM_Site_Hierarchical)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Site_SingleStage)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Km_Stage1)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK(BM_Km_Hierarchical)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Km_SingleStage)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace terranav::plan

BENCHMARK_MAIN();
