// Self-tests of the stereo kernels.
#include <chrono>

#include "gpu/recorder.h"
#include "selftest.h"
#include "stereo/internal/stages.h"
#include "terranav/stereo/census.h"

namespace terranav::cli {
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

SelftestOutcome CensusCase(stereo::CensusWindow window, Backend backend, const std::shared_ptr<gpu::Context>& ctx) {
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
  out.detail = std::to_string(diff) + " of " + std::to_string(static_cast<long long>(w) * h) + " codes differ";
  return out;
}

}  // namespace

std::vector<SelftestCase> StereoSelftests() {
  std::vector<SelftestCase> cases;
  for (stereo::CensusWindow window : {stereo::CensusWindow::k5x5, stereo::CensusWindow::k7x7, stereo::CensusWindow::k9x7}) {
    cases.push_back({"census" + std::string(stereo::CensusWindowName(window)),
                     [window](Backend b, const std::shared_ptr<gpu::Context>& ctx) { return CensusCase(window, b, ctx); }});
  }
  return cases;
}

}  // namespace terranav::cli
