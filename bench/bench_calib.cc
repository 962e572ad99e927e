// Relative calibration, seconds per stage (features, matching, RANSAC, refinement) on a small
// simulated lander acquisition: two rings at 320 px (38 pairs, as calib_lander_test) and at 512 px,
// rendered once before the loops. Not a test (README.md "Benchmarks"):
//   build/ci/bench/bench_calib
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include "terranav/calib/relative.h"
#include "terranav/core/dataset.h"
#include "terranav/core/image_io.h"
#include "terranav/render/egl_context.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"

namespace terranav::calib {
namespace {

struct Acquisition {
  StereoRig nominal;
  std::vector<Image<uint8_t>> left, right;
};

// One acquisition per image size, rendered on first use (null without EGL).
const Acquisition* Get(int size_px) {
  static std::map<int, Acquisition> cache;
  auto it = cache.find(size_px);
  if (it != cache.end()) return &it->second;
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  if (!ctx) return nullptr;
  sim::TerrainGenOptions to;
  to.extent_m = 16;
  to.posting_m = 0.02;
  to.albedo_oversample = 2;
  const sim::Terrain terrain = sim::GenerateTerrain(to);
  sim::Scene scene(ctx, terrain);
  sim::LanderOptions lo;
  lo.image_size_px = size_px;
  lo.max_rings = 2;
  lo.stereo.render.shadow_map_size = 1024;
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("bench_calib_" + std::to_string(size_px)))
          .string();
  std::filesystem::remove_all(dir);
  sim::RunLanderScenario(scene, lo, dir);
  const DatasetManifest m = ReadDatasetManifest(dir);
  Acquisition a;
  a.nominal = m.head.rig;
  for (const DatasetLanderPair& p : m.pairs) {
    a.left.push_back(ReadGray8(p.left_image));
    a.right.push_back(ReadGray8(p.right_image));
  }
  std::filesystem::remove_all(dir);
  return &cache.emplace(size_px, std::move(a)).first->second;
}

// The four stages of one whole calibration, each as a counter in seconds per iteration.
void BM_CalibrateStages(benchmark::State& state) {
  const Acquisition* a = Get(static_cast<int>(state.range(0)));
  if (!a) {
    state.SkipWithError("no EGL context: the acquisition cannot be rendered");
    return;
  }
  TimingReport total;
  for (auto _ : state) {
    TimingReport t;
    std::vector<PairCorrespondences> pairs;
    for (size_t i = 0; i < a->left.size(); ++i)
      pairs.push_back(MatchPair(a->left[i].view(), a->right[i].view(), a->nominal, {}, &t));
    const RelativeCalibrationResult r = CalibrateRelative(a->nominal, pairs);
    benchmark::DoNotOptimize(r.right_from_left);
    for (const auto& s : t.stages()) total.Add(s.stage, s.ms);
    for (const auto& s : r.timing.stages()) total.Add(s.stage, s.ms);
    state.counters["inliers"] = r.num_inliers;
  }
  for (const char* stage : {"features", "matching", "ransac", "refinement"})
    state.counters[std::string(stage) + "_s"] =
        benchmark::Counter(total.Get(stage) / 1e3, benchmark::Counter::kAvgIterations);
  state.counters["pairs"] = static_cast<double>(a->left.size());
}
BENCHMARK(BM_CalibrateStages)->Arg(320)->Arg(512)->Unit(benchmark::kSecond)->Iterations(2);

}  // namespace
}  // namespace terranav::calib

BENCHMARK_MAIN();
