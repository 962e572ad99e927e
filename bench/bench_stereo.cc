// Dense stereo: terranav's CPU reference, fast CPU path and Vulkan matcher against OpenCV's
// StereoBM, StereoSGBM MODE_SGBM_3WAY and MODE_SGBM, in one process on the same synthetic pair,
// at 640x480x64, 1024x1024x128 (lander camera) and 1388x1038x128 (rover camera), and the lander
// camera at 320 disparities (its innermost ring spans about 280 px at 1024 px). Prints ms per
// frame, the ratio to SGBM_3WAY measured in the same run, and the peak resident memory each case
// added (VmHWM reset through /proc/self/clear_refs before the case). terranav runs census 9x7,
// 4 paths (the target configuration) with its default filters; a second case 8 paths.
// Run: build/release/bench/bench_stereo [--benchmark_filter=...]
#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "bench_common.h"
#include "stereo/internal/stages_vk.h"
#include "terranav/core/error.h"
#include "terranav/core/opencv.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::bench {
namespace {

struct Pair {
  Image<uint8_t> left, right;
};

// Smooth random texture; the right view is the left one seen through a slanted plane (d from
// 0.3 * range to 0.7 * range) so that the matchers do real work across the range.
const Pair& GetPair(int w, int h, int range) {
  static std::map<long long, Pair> cache;
  const long long key = (static_cast<long long>(w) * 100000 + h) * 1000 + range;
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  Pair p{Image<uint8_t>(w, h), Image<uint8_t>(w, h)};
  auto tex = [](double u, double v) {
    auto hash = [](long long i, long long j) {
      unsigned long long x = static_cast<unsigned long long>(i * 73856093LL ^ j * 19349663LL);
      x ^= x >> 13;
      x *= 0x5bd1e995ull;
      x ^= x >> 15;
      return static_cast<double>(x % 1000) / 999.0;
    };
    const double fu = u / 2.0, fv = v / 2.0;
    const long long iu = static_cast<long long>(std::floor(fu)),
                    iv = static_cast<long long>(std::floor(fv));
    const double a = fu - iu, b = fv - iv;
    return 40 + 170 * ((1 - a) * (1 - b) * hash(iu, iv) + a * (1 - b) * hash(iu + 1, iv) +
                       (1 - a) * b * hash(iu, iv + 1) + a * b * hash(iu + 1, iv + 1));
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      p.left(x, y) = static_cast<uint8_t>(tex(x, y));
      const double d = range * (0.3 + 0.4 * x / w);
      p.right(x, y) = static_cast<uint8_t>(tex(x + d, y));
    }
  return cache.emplace(key, std::move(p)).first->second;
}

double RssMiB(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(field, 0) == 0) {
      std::istringstream ss(line.substr(std::string(field).size()));
      double kb = 0;
      ss >> kb;
      return kb / 1024.0;
    }
  }
  return 0;
}

// Resets VmHWM to the current RSS; returns the RSS [MiB].
double ResetPeak() {
  malloc_trim(0);  // hand freed heap back so that RSS counts only live memory
  std::ofstream("/proc/self/clear_refs") << "5";
  return RssMiB("VmRSS:");
}

void Finish(benchmark::State& state, double rss0, int w, int h, const std::string& label) {
  state.counters["peak_MiB"] = RssMiB("VmHWM:") - rss0;
  state.counters["Mpx_per_s"] = benchmark::Counter(
      static_cast<double>(w) * h / 1e6 * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(label);
}

void RunTerranav(benchmark::State& state, Backend backend, int paths) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1)),
            nd = static_cast<int>(state.range(2));
  const Pair& p = GetPair(w, h, nd);
  stereo::StereoMatcherOptions o;
  o.num_disparities = nd;
  o.paths = paths;
  std::unique_ptr<stereo::StereoMatcher> m;
  try {
    m = stereo::StereoMatcher::Create(o, backend,
                                      backend == Backend::kVulkan ? BenchContext() : nullptr);
  } catch (const Error& e) {
    state.SkipWithError(e.what());
    return;
  }
  Image<int16_t> disp(w, h);
  const double rss0 = ResetPeak();
  m->Compute(p.left, p.right, disp);  // warm-up (pipeline JIT on lavapipe)
  for (auto _ : state) m->Compute(p.left, p.right, disp);
  Finish(state, rss0, w, h,
         backend == Backend::kVulkan ? m->device_name()
                                     : DeviceLabel(false) + ", " + m->device_name());
  state.counters["density"] = stereo::DisparityDensity(disp);
}

void BM_TerranavReference(benchmark::State& s) { RunTerranav(s, Backend::kCpuReference, 4); }
void BM_TerranavFast4(benchmark::State& s) { RunTerranav(s, Backend::kCpu, 4); }
void BM_TerranavFast8(benchmark::State& s) { RunTerranav(s, Backend::kCpu, 8); }
// Vulkan, wall time of Compute() (upload, submit, wait, download, CPU speckle filter).
void BM_TerranavVulkan4(benchmark::State& s) { RunTerranav(s, Backend::kVulkan, 4); }

// Vulkan, GPU time: the sum of the stage timestamps of each frame (UseManualTime); speckle
// removal runs on the CPU and is left out. Also reports the device memory of the matcher (the
// cost volume and S are processed in strips, so it stays bounded) and the rows per strip.
void RunTerranavVulkanGpu(benchmark::State& state, int paths) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1)),
            nd = static_cast<int>(state.range(2));
  const Pair& p = GetPair(w, h, nd);
  stereo::StereoMatcherOptions o;
  o.num_disparities = nd;
  o.paths = paths;
  std::unique_ptr<stereo::StereoMatcher> m;
  try {
    m = stereo::StereoMatcher::Create(o, Backend::kVulkan, BenchContext());
  } catch (const Error& e) {
    state.SkipWithError(e.what());
    return;
  }
  Image<int16_t> disp(w, h);
  const double rss0 = ResetPeak();
  m->Compute(p.left, p.right, disp);  // warm-up (pipeline JIT on lavapipe)
  if (m->last_timing().TotalMs() <= m->last_timing().Get("speckle")) {
    state.SkipWithError("the device has no compute timestamps");
    return;
  }
  for (auto _ : state) {
    m->Compute(p.left, p.right, disp);
    const TimingReport& t = m->last_timing();
    state.SetIterationTime((t.TotalMs() - t.Get("speckle")) / 1e3);
  }
  Finish(state, rss0, w, h, m->device_name() + " (GPU timestamps)");
  state.counters["device_MiB"] =
      static_cast<double>(stereo::vk::MatcherDeviceBytes(*m)) / (1 << 20);
  state.counters["strip_rows"] = stereo::vk::MatcherStripRows(*m);
  state.counters["density"] = stereo::DisparityDensity(disp);
}
void BM_TerranavVulkan4Gpu(benchmark::State& s) { RunTerranavVulkanGpu(s, 4); }
void BM_TerranavVulkan8Gpu(benchmark::State& s) { RunTerranavVulkanGpu(s, 8); }

void RunOpenCv(benchmark::State& state, int which) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1)),
            nd = static_cast<int>(state.range(2));
  const Pair& p = GetPair(w, h, nd);
  cv::Ptr<cv::StereoMatcher> m;
  if (which == 0) {
    m = cv::StereoBM::create(nd, 15);
  } else {
    auto sgbm = cv::StereoSGBM::create(0, nd, 5, 8 * 5 * 5, 32 * 5 * 5);
    sgbm->setUniquenessRatio(10);
    sgbm->setSpeckleWindowSize(100);
    sgbm->setSpeckleRange(2);
    sgbm->setMode(which == 1 ? cv::StereoSGBM::MODE_SGBM_3WAY : cv::StereoSGBM::MODE_SGBM);
    m = sgbm;
  }
  cv::Mat l = ToCvMat(p.left.view()), r = ToCvMat(p.right.view()), disp;
  const double rss0 = ResetPeak();
  m->compute(l, r, disp);
  for (auto _ : state) m->compute(l, r, disp);
  Finish(state, rss0, w, h,
         DeviceLabel(false) + ", opencv threads " + std::to_string(cv::getNumThreads()));
}

void BM_OpenCvBM(benchmark::State& s) { RunOpenCv(s, 0); }
void BM_OpenCvSGBM3Way(benchmark::State& s) { RunOpenCv(s, 1); }
void BM_OpenCvSGBM(benchmark::State& s) { RunOpenCv(s, 2); }

#define TN_SMALL ->Args({640, 480, 64})
#define TN_ALL \
  ->Args({640, 480, 64})->Args({1024, 1024, 128})->Args({1388, 1038, 128})->Args({1024, 1024, 320})
BENCHMARK(BM_TerranavReference)
TN_SMALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->Iterations(1);
BENCHMARK(BM_TerranavFast4)
TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_TerranavFast8)
TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_TerranavVulkan4)
TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_TerranavVulkan4Gpu)
TN_ALL->UseManualTime()->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_TerranavVulkan8Gpu)
TN_ALL->UseManualTime()->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_OpenCvBM) TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_OpenCvSGBM3Way)
TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);
BENCHMARK(BM_OpenCvSGBM)
TN_ALL->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime()->MinTime(1.0);

// Console output plus, at the end, each case's ratio to SGBM_3WAY at the same size.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& r : runs) {
      if (r.error_occurred) continue;
      const std::string name = r.benchmark_name();
      size_t slash = name.find('/');
      const size_t tail = name.find("/min_time");
      rows_.push_back({name.substr(0, slash),
                       slash == std::string::npos
                           ? ""
                           : name.substr(slash + 1, tail == std::string::npos ? std::string::npos
                                                                              : tail - slash - 1),
                       r.GetAdjustedRealTime(), r.GetAdjustedCPUTime(),
                       r.counters.count("peak_MiB") ? r.counters.at("peak_MiB").value : 0});
    }
  }
  void Finalize() override {
    ConsoleReporter::Finalize();
    std::map<std::string, const Row*> base;
    for (const Row& r : rows_)
      if (r.name == "BM_OpenCvSGBM3Way") base[r.size] = &r;
    std::printf(
        "\nratio to OpenCV SGBM_3WAY in this run (< 1: faster). wall: ms per frame; cpu: process\n"
        "CPU ms per frame over all threads (the better measure on a loaded machine)\n");
    std::printf("%-22s %-14s %10s %8s %10s %8s %9s\n", "case", "size", "wall ms", "ratio", "cpu ms",
                "ratio", "peak MiB");
    for (const Row& r : rows_) {
      const auto b = base.find(r.size);
      std::printf("%-22s %-14s %10.2f %8.3f %10.2f %8.3f %9.1f\n", r.name.c_str(), r.size.c_str(),
                  r.ms, b != base.end() ? r.ms / b->second->ms : NAN, r.cpu_ms,
                  b != base.end() ? r.cpu_ms / b->second->cpu_ms : NAN, r.peak);
    }
  }

 private:
  struct Row {
    std::string name, size;
    double ms, cpu_ms, peak;
  };
  std::vector<Row> rows_;
};

}  // namespace
}  // namespace terranav::bench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  terranav::bench::RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  return 0;
}
