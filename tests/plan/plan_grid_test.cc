// Stage 1 of the planner (plan/internal/grid_astar.h) against two independent oracles on coarse
// grids built from real DEMs in ../shared/data: a plain Dijkstra written here, and scikit-image's
// route_through_array (tests/plan/skimage_route.py) with the same edge-cost model. Nothing here
// is tuned: the costs are the planner's defaults on each DEM; the start/goal pairs are drawn
// with a fixed seed.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <queue>
#include <random>
#include <sstream>

#include "plan/internal/grid_astar.h"
#include "terranav/plan/cost_map.h"
#include "terranav/plan/rover.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::plan {
namespace {

using testing::DataDir;

// Plain Dijkstra, no heuristic, std::priority_queue with lazy deletion.
double Dijkstra(const Image<float>& cost, const Image<uint8_t>& blocked, Eigen::Vector2i s,
                Eigen::Vector2i t, bool eight) {
  const int w = cost.width(), h = cost.height();
  std::vector<double> d(static_cast<size_t>(w) * h, std::numeric_limits<double>::infinity());
  using E = std::pair<double, int>;
  std::priority_queue<E, std::vector<E>, std::greater<E>> q;
  if (blocked(s.x(), s.y()) || blocked(t.x(), t.y())) return d[0] = INFINITY;
  d[s.y() * w + s.x()] = 0;
  q.emplace(0, s.y() * w + s.x());
  while (!q.empty()) {
    const auto [du, u] = q.top();
    q.pop();
    if (du > d[u]) continue;
    const int ux = u % w, uy = u / w;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if ((dx == 0 && dy == 0) || (!eight && dx != 0 && dy != 0)) continue;
        const int vx = ux + dx, vy = uy + dy;
        if (vx < 0 || vy < 0 || vx >= w || vy >= h || blocked(vx, vy)) continue;
        const double len = (dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0;
        const double dv =
            du +
            len * 0.5 * (static_cast<double>(cost(ux, uy)) + static_cast<double>(cost(vx, vy)));
        if (dv < d[vy * w + vx]) {
          d[vy * w + vx] = dv;
          q.emplace(dv, vy * w + vx);
        }
      }
    }
  }
  return d[t.y() * w + t.x()];
}

struct Grid {
  Image<float> cost;
  Image<uint8_t> blocked;
};

// The planner's coarse grid of a DEM (PlanPath's rule: blocks of 1.25 x the rover, block-mean
// cost, blocked when more than half impassable), for the simulator's rover.
Grid CoarseOf(const std::string& dem_path, int max_side) {
  const ElevationGrid dem = ReadElevationGrid(dem_path);
  RoverModel rover;  // the simulator's 0.8 x 0.7 m rover (the defaults)
  rover.length_m = 0.9, rover.width_m = 0.8;
  TravelCostOptions o;
  o.mast_xy_m = {dem.X(0.5 * (dem.width() - 1)), dem.Y(0.5 * (dem.height() - 1))};  // a lander
  const TravelCostMap map = ComputeTravelCostMap(dem, rover, o);
  const int k = std::max(1, (std::max(map.width(), map.height()) + max_side - 1) / max_side);
  Grid g{Image<float>((map.width() + k - 1) / k, (map.height() + k - 1) / k),
         Image<uint8_t>((map.width() + k - 1) / k, (map.height() + k - 1) / k)};
  for (int cy = 0; cy < g.cost.height(); ++cy) {
    for (int cx = 0; cx < g.cost.width(); ++cx) {
      double sum = 0;
      int n = 0, nb = 0;
      for (int y = cy * k; y < std::min(map.height(), (cy + 1) * k); ++y) {
        for (int x = cx * k; x < std::min(map.width(), (cx + 1) * k); ++x) {
          if (map.impassable(x, y)) {
            ++nb;
          } else {
            sum += map.cost(x, y), ++n;
          }
        }
      }
      g.blocked(cx, cy) = (n == 0 || nb > 0.5 * (n + nb)) ? 1 : 0;
      g.cost(cx, cy) = n ? static_cast<float>(sum / n) : 1.0f;
    }
  }
  return g;
}

std::vector<std::pair<Eigen::Vector2i, Eigen::Vector2i>> Pairs(const Grid& g, int count) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(0, g.cost.width() - 1), uy(0, g.cost.height() - 1);
  std::vector<std::pair<Eigen::Vector2i, Eigen::Vector2i>> out;
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < 100000; ++tries) {
    const Eigen::Vector2i s(ux(rng), uy(rng)), t(ux(rng), uy(rng));
    if (g.blocked(s.x(), s.y()) || g.blocked(t.x(), t.y()) || s == t) continue;
    out.emplace_back(s, t);
  }
  return out;
}

// Each DEM's coarse grid holds passable cells enough to draw the pairs (checked: a grid all
// blocked would test nothing).
const char* kDems[] = {
    "geotiff-test-data-dems/dom1_32_356_5699_1_nw_2020.tif",  // 1 m surface model, buildings
    "geotiff-test-data-dems/vestfold.tif",                    // 32 m, rocky hills, nodata
    "usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem",         // 30 m, a volcano
};

TEST(PlanGridTest, AStarEqualsPlainDijkstraOnRealDems) {
  TN_REQUIRE_DATA_DIR();
  internal::GridAStar astar;
  for (const char* rel : kDems) {
    const Grid g = CoarseOf(DataDir() + "/" + rel, 200);
    ASSERT_EQ(Pairs(g, 60).size(), 60u) << rel << ": too few passable cells";
    for (const Connectivity conn : {Connectivity::k8, Connectivity::k4}) {
      int reached = 0;
      for (const auto& [s, t] : Pairs(g, 60)) {
        if (reached >= 10) break;
        const auto r = astar.Search(g.cost, g.blocked, s, t, conn);
        const double oracle = Dijkstra(g.cost, g.blocked, s, t, conn == Connectivity::k8);
        ASSERT_EQ(r.success, std::isfinite(oracle)) << rel;
        if (!r.success) {
          continue;
        }
        ++reached;
        EXPECT_NEAR(r.cost, oracle, testing::kPathCostRel * oracle) << rel;
        // The path is connected and its edge costs add up to the reported cost.
        double sum = 0;
        for (size_t i = 1; i < r.cells.size(); ++i) {
          const Eigen::Vector2i d = r.cells[i] - r.cells[i - 1];
          ASSERT_LE(d.cwiseAbs().maxCoeff(), 1);
          if (conn == Connectivity::k4) {
            ASSERT_EQ(d.cwiseAbs().sum(), 1);
          }
          ASSERT_FALSE(g.blocked(r.cells[i].x(), r.cells[i].y()));
          sum += d.cast<double>().norm() * 0.5 *
                 (static_cast<double>(g.cost(r.cells[i - 1].x(), r.cells[i - 1].y())) +
                  static_cast<double>(g.cost(r.cells[i].x(), r.cells[i].y())));
        }
        EXPECT_NEAR(sum, r.cost, testing::kPathCostRel * oracle);
      }
      EXPECT_GE(reached, 5) << rel << ": too few pairs connected to test anything";
    }
  }
}

TEST(PlanGridTest, AStarEqualsScikitImageRouteThroughArray) {
  TN_REQUIRE_DATA_DIR();
  const std::string py = TERRANAV_PYTHON3;
  if (testing::RunCommand(py + " -c 'import skimage.graph'").code != 0) {
    GTEST_SKIP() << "scikit-image not importable by " << py
                 << " (Debian python3-skimage; tools/install-deps.sh installs it)";
  }
  internal::GridAStar astar;
  for (const char* rel : kDems) {
    const Grid g = CoarseOf(DataDir() + "/" + rel, 120);
    const std::string raw = testing::TempDir() + "/grid.f64";
    {
      std::vector<double> v;
      for (int y = 0; y < g.cost.height(); ++y) {
        for (int x = 0; x < g.cost.width(); ++x) {
          v.push_back(g.blocked(x, y) ? INFINITY : static_cast<double>(g.cost(x, y)));
        }
      }
      std::ofstream(raw, std::ios::binary)
          .write(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(double));
    }
    for (const Connectivity conn : {Connectivity::k8, Connectivity::k4}) {
      const auto pairs = Pairs(g, 40);
      std::ostringstream cmd;
      cmd << py << " " << TERRANAV_SOURCE_DIR_TESTS << "/plan/skimage_route.py " << raw << " "
          << g.cost.width() << " " << g.cost.height() << " " << (conn == Connectivity::k8 ? 8 : 4);
      for (const auto& [s, t] : pairs)
        cmd << " " << s.x() << "," << s.y() << "," << t.x() << "," << t.y();
      const auto out = testing::RunCommand(cmd.str());
      ASSERT_EQ(out.code, 0) << out.out;
      std::istringstream lines(out.out);
      int reached = 0;
      for (const auto& [s, t] : pairs) {
        std::string line;
        ASSERT_TRUE(std::getline(lines, line)) << out.out;
        const double sk = std::stod(line);  // inf when unreachable
        const auto r = astar.Search(g.cost, g.blocked, s, t, conn);
        ASSERT_EQ(r.success, std::isfinite(sk)) << rel << " " << line;
        if (r.success) {
          ++reached;
          EXPECT_NEAR(r.cost, sk, testing::kPathCostRel * sk) << rel;
        }
      }
      EXPECT_GE(reached, 2) << rel << ": too few pairs connected to test anything";
    }
  }
}

}  // namespace
}  // namespace terranav::plan
