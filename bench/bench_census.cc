// Census transform: CPU reference, fast CPU, Vulkan (GPU timestamps and wall time), and OpenCV's
// nearest peer operation at the same size. Run: build/release/bench/bench_census
#include <chrono>
#include <string>

#include "bench_common.h"
#include "gpu/recorder.h"
#include "stereo/internal/stages.h"
#include "terranav/stereo/census.h"

namespace terranav::bench {
namespace {

Image<uint8_t> Noise(int w, int h) {
  Image<uint8_t> img(w, h);
  uint32_t s = 1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img(x, y) = static_cast<uint8_t>((s = s * 1664525u + 1013904223u) >> 24);
  return img;
}

void BM_CensusReference(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Image<uint8_t> img = Noise(w, h);
  Image<uint64_t> codes(w, h);
  for (auto _ : state) stereo::CensusTransformReference(img, stereo::CensusWindow::k9x7, codes);
  state.SetLabel(DeviceLabel(false));
  state.SetItemsProcessed(state.iterations() * w * h);
}

void BM_CensusFast(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Image<uint8_t> img = Noise(w, h);
  Image<uint64_t> codes(w, h);
  for (auto _ : state) stereo::CensusTransformFast(img, stereo::CensusWindow::k9x7, codes);
  state.SetLabel(DeviceLabel(false));
  state.SetItemsProcessed(state.iterations() * w * h);
}

// The same census at each SIMD level of the fast stereo path (stages_fast.h); CensusFast is the
// default level (TERRANAV_SIMD, else the widest available).
void CensusFastAt(benchmark::State& state, stereo::fast::SimdLevel level) {
  if (!stereo::fast::SimdLevelAvailable(level)) {
    state.SkipWithError("SIMD level not available on this build or CPU");
    return;
  }
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Image<uint8_t> img = Noise(w, h);
  Image<uint64_t> codes(w, h);
  for (auto _ : state) stereo::fast::CensusTransform(img, stereo::CensusWindow::k9x7, codes, level);
  state.SetLabel(DeviceLabel(false) + ", " + std::string(stereo::fast::SimdLevelName(level)));
  state.SetItemsProcessed(state.iterations() * w * h);
}
void BM_CensusFastScalar(benchmark::State& state) {
  CensusFastAt(state, stereo::fast::SimdLevel::kScalar);
}
void BM_CensusFastAvx2(benchmark::State& state) {
  CensusFastAt(state, stereo::fast::SimdLevel::kAvx2);
}
void BM_CensusFastAvx512(benchmark::State& state) {
  CensusFastAt(state, stereo::fast::SimdLevel::kAvx512);
}

// GPU time of the census dispatch alone, from timestamps.
void BM_CensusVulkanGpu(benchmark::State& state) {
  auto ctx = BenchContext();
  if (!ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Image<uint8_t> img = Noise(w, h);
  stereo::vk::CensusTransform kernel(ctx, stereo::CensusWindow::k9x7);
  gpu::DeviceImage<uint8_t> d_img(ctx, w, h);
  gpu::DeviceImage<uint64_t> d_codes(ctx, w, h);
  gpu::Recorder rec(ctx);
  rec.Upload(d_img, img.view());
  kernel.Record(rec, d_img, d_codes);
  rec.SubmitAndWait();  // warm-up (JIT on lavapipe)
  for (auto _ : state) {
    {
      auto t = rec.Time("census");
      kernel.Record(rec, d_img, d_codes);
    }
    rec.SubmitAndWait();
    state.SetIterationTime(rec.timing().Get("census") / 1000.0);
  }
  state.SetLabel(DeviceLabel(true));
  state.SetItemsProcessed(state.iterations() * w * h);
}

// Wall time including upload and download.
void BM_CensusVulkanWall(benchmark::State& state) {
  auto ctx = BenchContext();
  if (!ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const Image<uint8_t> img = Noise(w, h);
  Image<uint64_t> codes(w, h);
  stereo::vk::CensusTransform kernel(ctx, stereo::CensusWindow::k9x7);
  gpu::DeviceImage<uint8_t> d_img(ctx, w, h);
  gpu::DeviceImage<uint64_t> d_codes(ctx, w, h);
  gpu::Recorder rec(ctx);
  for (int i = 0; i < 2; ++i) {  // warm-up
    rec.Upload(d_img, img.view());
    kernel.Record(rec, d_img, d_codes);
    rec.Download(d_codes, codes.view());
    rec.SubmitAndWait();
  }
  for (auto _ : state) {
    rec.Upload(d_img, img.view());
    kernel.Record(rec, d_img, d_codes);
    rec.Download(d_codes, codes.view());
    rec.SubmitAndWait();
  }
  state.SetLabel(DeviceLabel(true));
  state.SetItemsProcessed(state.iterations() * w * h);
}

#define TN_SIZES ->Args({640, 480})->Args({1388, 1038})->Unit(benchmark::kMillisecond)
BENCHMARK(BM_CensusReference) TN_SIZES;
BENCHMARK(BM_CensusFast) TN_SIZES;
BENCHMARK(BM_CensusFastScalar) TN_SIZES;
BENCHMARK(BM_CensusFastAvx2) TN_SIZES;
BENCHMARK(BM_CensusFastAvx512) TN_SIZES;
BENCHMARK(BM_CensusVulkanGpu) TN_SIZES->UseManualTime();
BENCHMARK(BM_CensusVulkanWall) TN_SIZES;

}  // namespace
}  // namespace terranav::bench

BENCHMARK_MAIN();
