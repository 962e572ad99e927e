// Horizon detection per 1388x1038 image (the rover camera of the localisation paper): the whole
// detector on the CPU and on Vulkan (wall time; the per-stage times go to the counters), the
// Vulkan dense stages alone from GPU timestamps, and the two baselines of the accuracy tests as
// peers on the same image. Run: build/release/bench/bench_horizon_detect
#include <cmath>
#include <random>

#include "bench_common.h"
#include "gpu/recorder.h"
#include "horizon/internal/detect_stages.h"
#include "horizon/internal/detect_stages_vk.h"
#include "terranav/core/thread_pool.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/detect_baselines.h"

namespace terranav::bench {
namespace {

constexpr int kW = 1388, kH = 1038;

// A rover-like frame: sky brightening towards a wavy ridge, textured ground with shading.
const Image<uint8_t>& Frame() {
  static const Image<uint8_t> img = [] {
    Image<uint8_t> im(kW, kH);
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0, 2.0);
    std::uniform_real_distribution<double> tex(-25, 25);
    for (int x = 0; x < kW; ++x) {
      const double row = 380 + 60 * std::sin(x / 150.0) + 15 * std::sin(x / 23.0) + 0.05 * x;
      for (int y = 0; y < kH; ++y) {
        double v;
        if (y < row) {
          v = 120 + 60 * std::exp(-(row - y) / 200.0) + noise(rng);
        } else {
          v = 90 + 30 * std::sin(x / 40.0 + y / 25.0) + tex(rng);
        }
        im(x, y) = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
      }
    }
    return im;
  }();
  return img;
}

void ReportStages(benchmark::State& state, const TimingReport& t) {
  for (const StageTiming& s : t.stages()) state.counters[s.stage + "_ms"] = s.ms;
}

// Arg: threads of the detector's pool (0: every core). The em_ms counter of Arg(1) is the model
// fit run serially (as before it was parallel), of Arg(0) the parallel one; the results are the
// same (detect_test.cc, ModelFitDoesNotDependOnTheThreadCount).
void BM_HorizonDetectCpu(benchmark::State& state) {
  SetNumThreads(static_cast<int>(state.range(0)));
  auto det = horizon::HorizonDetector::Create({}, Backend::kCpu);
  SetNumThreads(0);
  det->Detect(Frame().view());  // warm-up
  for (auto _ : state) benchmark::DoNotOptimize(det->Detect(Frame().view()));
  ReportStages(state, det->last_timing());
  state.SetLabel(DeviceLabel(false));
}

void BM_HorizonDetectVulkan(benchmark::State& state) {
  auto ctx = BenchContext();
  if (!ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  auto det = horizon::HorizonDetector::Create({}, Backend::kVulkan, ctx);
  det->Detect(Frame().view());  // warm-up: pipelines are JIT-compiled on first use
  for (auto _ : state) benchmark::DoNotOptimize(det->Detect(Frame().view()));
  ReportStages(state, det->last_timing());
  state.SetLabel(DeviceLabel(true));
}

// The dense stages on the device, GPU time from timestamps (no transfers).
void BM_HorizonDenseStagesVulkanGpu(benchmark::State& state) {
  auto ctx = BenchContext();
  if (!ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  horizon::vk::DetectStages stages(ctx);
  const std::ptrdiff_t s8 = (kW + 3) / 4 * 4;
  gpu::DeviceImage<uint8_t> d_grey(ctx, kW, kH, 1, s8), d_counts(ctx, kW, kH, 1, s8);
  gpu::DeviceImage<uint32_t> d_a(ctx, kW, kH), d_b(ctx, kW, kH);
  gpu::DeviceImage<float> d_llr(ctx, kW, kH), d_prefix(ctx, kW, kH + 1);
  std::vector<float> table(horizon::kLlrTableSize, 0.5f);
  std::vector<int32_t> base(kH, 128);
  gpu::Buffer d_table(ctx, table.size() * sizeof(float)),
      d_base(ctx, base.size() * sizeof(int32_t));
  {
    gpu::Recorder rec(ctx);
    rec.Upload(d_grey, Frame().view());
    rec.UploadBytes(d_table, table.data(), table.size() * sizeof(float));
    rec.UploadBytes(d_base, base.data(), base.size() * sizeof(int32_t));
    rec.SubmitAndWait();
  }
  for (auto _ : state) {
    gpu::Recorder rec(ctx);
    {
      auto t = rec.Time("dense");
      stages.RecordEdgeCount(rec, d_grey, horizon::kDefaultEdgeThreshold, d_a, d_b, d_counts);
      stages.RecordPixelLlr(rec, d_grey, d_counts, d_table, d_base, 0, d_llr);
      stages.RecordColumnPrefix(rec, d_llr, d_prefix);
    }
    rec.SubmitAndWait();
    state.SetIterationTime(rec.timing().Get("dense") / 1000.0);
  }
  state.SetLabel(DeviceLabel(true));
}

// The CPU dense stages alone, for the same comparison: the fast ones, as Backend::kCpu runs them
// (fast::EdgeCount, then fast::LlrPrefix fused), and the reference ones (Backend::kCpuReference).
void BM_HorizonDenseStagesCpu(benchmark::State& state) {
  Image<uint8_t> counts(kW, kH);
  Image<float> prefix(kW, kH + 1);
  std::vector<float> table(horizon::kLlrTableSize, 0.5f);
  for (auto _ : state) {
    horizon::fast::EdgeCount(Frame().view(), horizon::kDefaultEdgeThreshold, counts.view());
    horizon::fast::LlrPrefix(Frame().view(), counts.view(), table, {}, prefix.view());
  }
  state.SetLabel(DeviceLabel(false));
}

void BM_HorizonDenseStagesCpuReference(benchmark::State& state) {
  Image<uint8_t> counts(kW, kH);
  Image<float> llr(kW, kH), prefix(kW, kH + 1);
  std::vector<float> table(horizon::kLlrTableSize, 0.5f);
  for (auto _ : state) {
    horizon::ref::EdgeCount(Frame().view(), horizon::kDefaultEdgeThreshold, counts.view());
    horizon::ref::PixelLlr(Frame().view(), counts.view(), table, {}, llr.view());
    horizon::ref::ColumnPrefix(llr.view(), prefix.view());
  }
  state.SetLabel(DeviceLabel(false));
}

void BM_HorizonBaselineGradient(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(horizon::GradientBaselineHorizon(Frame().view()));
  state.SetLabel(DeviceLabel(false));
}

void BM_HorizonBaselineOtsu(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(horizon::OtsuBaselineHorizon(Frame().view()));
  state.SetLabel(DeviceLabel(false));
}

BENCHMARK(BM_HorizonDetectCpu)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonDetectVulkan)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonDenseStagesCpu)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonDenseStagesCpuReference)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonDenseStagesVulkanGpu)->UseManualTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonBaselineGradient)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_HorizonBaselineOtsu)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace terranav::bench

BENCHMARK_MAIN();
