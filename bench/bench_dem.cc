// The lander DEM from disparity (SPEC.md 1.4): vertical-line ray casting (the CPU reference, the
// fast CPU path and Vulkan) side by side with the baseline it must beat, point gridding as Ames
// Stereo Pipeline's point2dem does it (site::GridPointsDem), in one process on the same pairs and
// the same grid. The pairs are a lander acquisition at the paper's 1024 px (23-degree cameras,
// 0.5 m baseline, mast 1.5 m: the simulator's LanderOptions defaults, terranav/sim/scenario.h):
// three rings of three segments over a tilted plane strewn with hemisphere and box rocks,
// rendered exactly into left and right disparity maps (tests/site/analytic_scene.h); the grid is
// 2 cm over the sector they see, 1.5 to 9.5 m from the mast. Ray casting runs with its default
// options (raycast.h). Cells per second (and points per second for gridding) are reported for
// each case, and the ratios to the gridding baseline at the end: absolute times on shared
// machines are noise, ratios measured side by side are not (STYLE.md 7).
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "analytic_scene.h"
#include "bench_common.h"
#include "terranav/core/log.h"
#include "terranav/core/thread_pool.h"
#include "terranav/site/raycast.h"

namespace terranav {
namespace {

using testing::AnalyticRock;
using testing::AnalyticScene;

constexpr double kDeg = M_PI / 180.0;

struct DemCase {
  std::vector<site::RayCastPair> pairs;
  terrain::DemGrid grid;
  long long points = 0;  // valid left-map pixels (what gridding triangulates)
};

const DemCase& Case() {
  static DemCase c = [] {
    DemCase out;
    AnalyticScene scene;
    scene.slope_x = 0.03;
    scene.slope_y = -0.02;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> x(-4.5, 4.5), y(1.5, 9.5), r(0.05, 0.3);
    for (int i = 0; i < 24; ++i) {
      AnalyticRock rock;
      rock.kind = i % 3 == 0 ? AnalyticRock::Kind::kBox : AnalyticRock::Kind::kHemisphere;
      rock.x_m = x(rng);
      rock.y_m = y(rng);
      rock.radius_m = r(rng);
      rock.height_m = rock.kind == AnalyticRock::Kind::kBox ? 0.8 * rock.radius_m : rock.radius_m;
      scene.rocks.push_back(rock);
    }
    const int size = 1024;
    const double f = 0.5 * size / std::tan(0.5 * 23.0 * kDeg);
    const stereo::RectifiedRig rig = testing::MakeRectifiedRig(size, size, f, 0.5);
    // Ring pitches: the lowest ring's lower edge 1.3 m from the mast, 2 degrees of overlap.
    const double pitches[] = {-37.5, -16.5, -4.0};
    const double headings[] = {-19.0, 0.0, 19.0};  // 23-degree segments, 4 degrees of overlap
    for (int ring = 0; ring < 3; ++ring)
      for (int seg = 0; seg < 3; ++seg) {
        const Eigen::Matrix3d rot =
            WorldFromCameraRotation(headings[seg] * kDeg, pitches[ring] * kDeg, 0.0);
        const Eigen::Vector3d centre = Eigen::Vector3d(0, 0, 1.5) + rot.col(0) * -0.25;
        site::RayCastPair p = testing::RenderAnalyticPair(scene, rig, Rigid3d(rot, centre), true);
        p.ring = ring;
        p.segment = seg;
        for (int v = 0; v < size; ++v)
          for (int u = 0; u < size; ++u) out.points += p.disparity_left_px(u, v) > 0;
        out.pairs.push_back(std::move(p));
      }
    out.grid.x0_m = -3.0;  // cell centres from (-3, 9.5) to (3, 1.5) m
    out.grid.y0_m = 9.5;
    out.grid.posting_m = 0.02;
    out.grid.width = 301;
    out.grid.height = 401;
    return out;
  }();
  return c;
}

std::map<std::string, double>& CellsPerSecond() {
  static std::map<std::string, double> r;
  return r;
}

void Report(benchmark::State& state, const std::string& key, double seconds_per_run) {
  const double cells_per_s = static_cast<double>(Case().grid.cells()) / seconds_per_run;
  state.counters["cells_per_s"] = benchmark::Counter(cells_per_s);
  CellsPerSecond()[key] = cells_per_s;
}

// Ray casting through the public entry point. Vulkan: the iteration time is the dispatches' GPU
// timestamps ("raycast"); the wall time of the whole call (uploads, waits, downloads) is its own
// case, vulkan_wall.
void BM_RayCast(benchmark::State& state, Backend backend, bool gpu_time) {
  const DemCase& c = Case();
  std::shared_ptr<gpu::Context> ctx = backend == Backend::kVulkan ? bench::BenchContext() : nullptr;
  if (backend == Backend::kVulkan && !ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const site::RayCastOptions options;
  site::RayCastDem(c.pairs, c.grid, options, backend, ctx);  // warm-up: pipeline JIT, pages
  double total = 0;
  int n = 0;
  long long seen = 0;
  for (auto _ : state) {
    TimingReport timing;
    const auto t0 = std::chrono::steady_clock::now();
    const terrain::SiteDem dem = site::RayCastDem(c.pairs, c.grid, options, backend, ctx, &timing);
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double s = gpu_time && timing.Get("raycast") > 0 ? timing.Get("raycast") / 1000.0 : wall;
    state.SetIterationTime(s);
    total += s;
    ++n;
    seen = 0;
    for (int r = 0; r < dem.height_m.height(); ++r)
      for (int col = 0; col < dem.height_m.width(); ++col)
        seen += std::isfinite(dem.height_m(col, r));
  }
  const std::string key = std::string(BackendName(backend)) + (gpu_time ? "" : "/wall");
  Report(state, key, total / std::max(n, 1));
  state.counters["seen_fraction"] = static_cast<double>(seen) / c.grid.cells();
  state.SetLabel(bench::DeviceLabel(backend == Backend::kVulkan) +
                 (backend == Backend::kVulkan ? (gpu_time ? " (GPU timestamps)" : ", wall") : "") +
                 ", " + std::to_string(NumThreads()) + " threads");
}

void BM_Gridding(benchmark::State& state) {
  const DemCase& c = Case();
  site::GridPointsDem(c.pairs, c.grid);  // warm-up
  double total = 0;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(site::GridPointsDem(c.pairs, c.grid));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    total += s;
    ++n;
  }
  Report(state, "gridding", total / std::max(n, 1));
  state.counters["points_per_s"] =
      benchmark::Counter(static_cast<double>(c.points) / (total / std::max(n, 1)));
  state.SetLabel(bench::DeviceLabel(false) + ", " + std::to_string(NumThreads()) + " threads");
}

BENCHMARK(BM_Gridding)
    ->Name("BM_Dem/gridding")
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RayCast, raycast_cpu_reference, Backend::kCpuReference, false)
    ->UseManualTime()
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RayCast, raycast_cpu, Backend::kCpu, false)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RayCast, raycast_vulkan, Backend::kVulkan, true)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_RayCast, raycast_vulkan_wall, Backend::kVulkan, false)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace terranav

int main(int argc, char** argv) {
  terranav::SetLogLevel(terranav::LogLevel::kWarning);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  auto& r = terranav::CellsPerSecond();
  auto get = [&](const std::string& k) { return r.count(k) ? r[k] : NAN; };
  const terranav::DemCase& c = terranav::Case();
  std::printf("\nDEM from disparity: %zu pairs of 1024 px, grid %dx%d at %.2f m (%lld cells)\n",
              c.pairs.size(), c.grid.width, c.grid.height, c.grid.posting_m, c.grid.cells());
  std::printf("  %-28s %14s %12s\n", "case", "cells/s", "/ gridding");
  for (const char* k : {"gridding", "cpu-reference/wall", "cpu/wall", "vulkan", "vulkan/wall"}) {
    std::printf("  %-28s %14.0f %12.2f\n", k, get(k), get(k) / get("gridding"));
  }
  return 0;
}
