// Self-tests of the stereo kernels.
#include "terranav/stereo/selftest.h"

#include <chrono>

#include "gpu/recorder.h"
#include "stereo/internal/stages.h"
#include "terranav/stereo/census.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {
using gpu::SelftestCase;
using gpu::SelftestOutcome;
namespace {

Image<uint8_t> NoiseImage(int w, int h, uint32_t seed) {
  Image<uint8_t> img(w, h);
  uint32_t s = seed;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      s = s * 1664525u + 1013904223u;  // LCG: reproducible everywhere
      img(x, y) = static_cast<uint8_t>(s >> 24);
    }
  }
  return img;
}

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

SelftestOutcome CensusCase(stereo::CensusWindow window, Backend backend,
                           const std::shared_ptr<gpu::Context>& ctx) {
  const int w = 641, h = 481;  // not a multiple of any workgroup size
  const Image<uint8_t> image = NoiseImage(w, h, 7);
  Image<uint64_t> expected(w, h), actual(w, h);
  auto t0 = std::chrono::steady_clock::now();
  stereo::CensusTransformReference(image, window, expected);
  SelftestOutcome out;
  out.reference_ms = MsSince(t0);
  if (backend == Backend::kVulkan) {
    stereo::vk::CensusTransform kernel(ctx, window);
    gpu::DeviceImage<uint8_t> d_image(ctx, w, h);
    gpu::DeviceImage<uint64_t> d_codes(ctx, w, h);
    {  // warm-up: the first dispatch pays the JIT on lavapipe
      gpu::Recorder rec(ctx);
      rec.Upload(d_image, image.view());
      kernel.Record(rec, d_image, d_codes);
      rec.SubmitAndWait();
    }
    t0 = std::chrono::steady_clock::now();
    gpu::Recorder rec(ctx);
    rec.Upload(d_image, image.view());
    kernel.Record(rec, d_image, d_codes);
    rec.Download(d_codes, actual.view());
    rec.SubmitAndWait();
    out.tested_ms = MsSince(t0);
  } else {
    t0 = std::chrono::steady_clock::now();
    stereo::CensusTransformFast(image, window, actual);
    out.tested_ms = MsSince(t0);
  }
  long long diff = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) diff += expected(x, y) != actual(x, y);
  }
  out.pass = diff == 0;
  out.detail = std::to_string(diff) + " of " + std::to_string(static_cast<long long>(w) * h) +
               " codes differ";
  if (backend != Backend::kVulkan) {  // the matcher's census kernel, at its SIMD level
    out.detail += " (simd " +
                  std::string(stereo::fast::SimdLevelName(stereo::fast::DefaultSimdLevel())) + ")";
  }
  return out;
}

// A textured pair with a known shift: the right image is the left moved by `shift` px.
void ShiftedPair(int w, int h, int shift, Image<uint8_t>* left, Image<uint8_t>* right) {
  const Image<uint8_t> wide = NoiseImage(w + shift, h, 11);
  *left = Image<uint8_t>(w, h);
  *right = Image<uint8_t>(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      (*left)(x, y) = wide(x + shift, y);
      (*right)(x, y) = wide(x, y);
    }
  }
}

// The whole matcher (cost, SGM, WTA, sub-pixel, right map, median, LR check, speckles) against
// the reference matcher. Census: bit-exact; NCC: the integer stages after the float cost are
// exact, so a handful of disparities may differ where a cost sits on a rounding boundary.
SelftestOutcome StereoCase(stereo::MatchingCost cost, int paths, Backend backend,
                           const std::shared_ptr<gpu::Context>& ctx) {
  const int w = 161, h = 97;
  Image<uint8_t> left, right;
  ShiftedPair(w, h, 9, &left, &right);
  stereo::StereoMatcherOptions options;
  options.num_disparities = 32;
  options.cost = cost;
  options.paths = paths;
  Image<int16_t> expected(w, h), actual(w, h);
  auto reference = stereo::StereoMatcher::Create(options, Backend::kCpuReference);
  auto tested = stereo::StereoMatcher::Create(options, backend, ctx);
  auto t0 = std::chrono::steady_clock::now();
  reference->Compute(left, right, expected);
  SelftestOutcome out;
  out.reference_ms = MsSince(t0);
  if (backend == Backend::kVulkan) tested->Compute(left, right, actual);  // warm-up (JIT)
  t0 = std::chrono::steady_clock::now();
  tested->Compute(left, right, actual);
  out.tested_ms = MsSince(t0);
  long long diff = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) diff += expected(x, y) != actual(x, y);
  }
  const long long allowed =
      cost == stereo::MatchingCost::kNcc ? static_cast<long long>(w) * h / 1000 : 0;
  out.pass = diff <= allowed;
  out.detail = std::to_string(diff) + " of " + std::to_string(static_cast<long long>(w) * h) +
               " disparities differ (allowed " + std::to_string(allowed) + ")";
  return out;
}

}  // namespace

std::vector<SelftestCase> Selftests() {
  std::vector<SelftestCase> cases;
  for (stereo::CensusWindow window :
       {stereo::CensusWindow::k5x5, stereo::CensusWindow::k7x7, stereo::CensusWindow::k9x7}) {
    cases.push_back({"census" + std::string(stereo::CensusWindowName(window)),
                     [window](Backend b, const std::shared_ptr<gpu::Context>& ctx) {
                       return CensusCase(window, b, ctx);
                     }});
  }
  for (auto [cost, paths] : {std::pair{stereo::MatchingCost::kCensus9x7, 1},
                             {stereo::MatchingCost::kCensus9x7, 4},
                             {stereo::MatchingCost::kCensus5x5, 8},
                             {stereo::MatchingCost::kNcc, 4}}) {
    cases.push_back({"stereo-" + std::string(stereo::MatchingCostName(cost)) + "-" +
                         std::to_string(paths) + "path",
                     [cost, paths](Backend b, const std::shared_ptr<gpu::Context>& ctx) {
                       return StereoCase(cost, paths, b, ctx);
                     }});
  }
  return cases;
}

}  // namespace terranav::stereo
