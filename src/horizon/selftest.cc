// Self-tests of the horizon kernels: detection (Vulkan dense stages) and rendering (ray casting).
#include "terranav/horizon/selftest.h"

#include <chrono>
#include <cmath>

#include "terranav/horizon/detect.h"
#include "terranav/horizon/render.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::horizon {
using gpu::SelftestCase;
using gpu::SelftestOutcome;
namespace {

double MsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// A bright smooth sky over textured ground below a wavy skyline.
Image<uint8_t> SkylineImage(int w, int h) {
  Image<uint8_t> img(w, h);
  uint32_t s = 5;
  for (int x = 0; x < w; ++x) {
    const double horizon = h * (0.45 + 0.1 * std::sin(x * 0.031) + 0.04 * std::sin(x * 0.17));
    for (int y = 0; y < h; ++y) {
      s = s * 1664525u + 1013904223u;
      const int noise = static_cast<int>(s >> 27) - 16;
      img(x, y) =
          static_cast<uint8_t>(y < horizon ? 200 - y / 8 : std::clamp(90 + 2 * noise, 0, 255));
    }
  }
  return img;
}

SelftestOutcome DetectCase(Backend backend, const std::shared_ptr<gpu::Context>& ctx) {
  const Image<uint8_t> img = SkylineImage(347, 211);
  auto reference = horizon::HorizonDetector::Create({}, Backend::kCpuReference);
  auto tested = horizon::HorizonDetector::Create({}, backend, ctx);
  auto t0 = std::chrono::steady_clock::now();
  const horizon::HorizonDetectionResult expected = reference->Detect(img);
  SelftestOutcome out;
  out.reference_ms = MsSince(t0);
  tested->Detect(img);  // warm-up (JIT on lavapipe)
  t0 = std::chrono::steady_clock::now();
  const horizon::HorizonDetectionResult actual = tested->Detect(img);
  out.tested_ms = MsSince(t0);
  const std::vector<float>& want = expected.curve.row_px;
  const std::vector<float>& got = actual.curve.row_px;
  int diff = 0;
  for (size_t i = 0; i < want.size() && i < got.size(); ++i) diff += want[i] != got[i];
  out.pass = expected.success && actual.success && want.size() == got.size() && diff == 0;
  out.detail = std::to_string(diff) + " of " + std::to_string(want.size()) +
               " horizon rows differ (" + horizon::HorizonTerminationName(actual.termination) + ")";
  return out;
}

SelftestOutcome RenderCase(Backend backend, const std::shared_ptr<gpu::Context>& ctx) {
  // Hills on a 10 m grid, 2.56 km square: a profile from the centre at 0.5 degree steps.
  const int n = 257;
  const double spacing = 10.0;
  Image<float> heights(n, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = (i - n / 2) * spacing, y = (n / 2 - j) * spacing;
      heights(i, j) = static_cast<float>(60 * std::sin(x / 300.0) * std::cos(y / 410.0) +
                                         0.02 * std::hypot(x, y));
    }
  }
  auto pyramid =
      terrain::TilePyramid::FromImage(heights, spacing, -(n / 2) * spacing, (n / 2) * spacing, 64);
  horizon::HorizonRenderOptions options;
  options.azimuth_step_rad = 0.5 * M_PI / 180.0;
  options.max_range_m = 1200;
  auto reference = horizon::HorizonRenderer::Create(pyramid, options, Backend::kCpuReference);
  auto tested = horizon::HorizonRenderer::Create(pyramid, options, backend, ctx);
  horizon::Observer observer;
  observer.x_m = 15;
  observer.y_m = -25;
  auto t0 = std::chrono::steady_clock::now();
  const horizon::HorizonProfile expected = reference->Profile(observer);
  SelftestOutcome out;
  out.reference_ms = MsSince(t0);
  tested->Profile(observer);  // warm-up
  t0 = std::chrono::steady_clock::now();
  const horizon::HorizonProfile actual = tested->Profile(observer);
  out.tested_ms = MsSince(t0);
  // Parity bound of the ray caster (tests/testing/tolerances.h): 1e-5 rad; exact on the CPU path.
  const double bound = backend == Backend::kVulkan ? 1e-5 : 0.0;
  double worst = 0;
  int bad = 0;
  for (size_t i = 0; i < expected.size() && i < actual.size(); ++i) {
    const double e = expected.elevation_rad[i], a = actual.elevation_rad[i];
    if (std::isnan(e) != std::isnan(a)) {
      ++bad;
      continue;
    }
    if (std::isnan(e)) continue;
    worst = std::max(worst, std::abs(e - a));
    bad += std::abs(e - a) > bound;
  }
  out.pass = expected.size() == actual.size() && expected.size() > 0 && bad == 0;
  char detail[160];
  std::snprintf(detail, sizeof(detail), "%d of %zu azimuths beyond %.0e rad (largest %.2e rad)",
                bad, expected.size(), bound, worst);
  out.detail = detail;
  return out;
}

}  // namespace

std::vector<SelftestCase> Selftests() {
  std::vector<SelftestCase> cases;
  SelftestCase detect{"horizon-detect", DetectCase, true};
  cases.push_back(detect);
  SelftestCase render{"horizon-raycast", RenderCase, false};
  cases.push_back(render);
  return cases;
}

}  // namespace terranav::horizon
