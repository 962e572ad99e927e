// Vertical-line ray casting and the gridding baseline on a simulated lander acquisition with its
// TRUE disparities and TRUE poses (lander_truth.h): height errors against truth/terrain.tif by
// range band from the mast, completeness away from visibility boundaries, occlusion correctness,
// and the sigma's calibration against the errors that remain (interpolation of the disparity maps
// over the terrain's relief, a different error source from the one sigma models: reported, not
// held to 63-73 %). The acquisition is rendered here with the test seed kTestSeed; development runs
// used seed 3 (TERRANAV_SITE_DEV_DATASET=DIR runs the same checks on such a dataset instead).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "lander_truth.h"
#include "terranav/render/egl_context.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"
#include "testing/data.h"
#include "testing/egl_test.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

constexpr uint64_t kTestSeed = 11;  // never used in development (those runs used seed 3)

std::shared_ptr<render::EglContext> Context() {
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  return ctx;
}

// The test's acquisition: 2 rings to 10 m at 256 px over a 24 m terrain with 4 cm posts.
std::string MakeDataset() {
  const std::shared_ptr<render::EglContext> ctx = Context();
  sim::TerrainGenOptions t;
  t.extent_m = 24;
  t.posting_m = 0.04;
  t.seed = kTestSeed;
  t.albedo_oversample = 1;  // the images' texture plays no part: the true disparities are used
  const sim::Terrain terrain = sim::GenerateTerrain(t);
  sim::Scene scene(ctx, terrain);
  sim::LanderOptions o;
  o.image_size_px = 256;
  o.max_range_m = 10;
  o.max_rings = 2;
  o.seed = kTestSeed;
  o.stereo.render.shadow_map_size = 512;  // shading plays no part either
  static const std::string dir = testing::TempDir();
  sim::RunLanderScenario(scene, o, dir);
  return dir;
}

struct BandStats {
  std::vector<double> errors;
  long long complete_total = 0, complete_seen = 0, hidden_total = 0, hidden_unseen = 0;
  long long raw_total = 0, raw_seen = 0;  // completeness against the raw views' visibility
  long long within_sigma = 0;
  double Rms() const {
    double s = 0;
    for (double e : errors) s += e * e;
    return errors.empty() ? NAN : std::sqrt(s / errors.size());
  }
  double Quantile(double q) const {
    if (errors.empty()) return NAN;
    std::vector<double> a(errors.size());
    for (size_t i = 0; i < a.size(); ++i) a[i] = std::abs(errors[i]);
    std::sort(a.begin(), a.end());
    return a[std::min(a.size() - 1, static_cast<size_t>(q * a.size()))];
  }
};

// Whether any truth cell within radius_m of (col, row) has visibility == value.
bool AnyWithin(const testing::TruthRaster& vis, int col, int row, double radius_m, double value) {
  const int r = static_cast<int>(std::floor(radius_m / vis.grid.posting_m));
  for (int dr = -r; dr <= r; ++dr) {
    for (int dc = -r; dc <= r; ++dc) {
      if ((dr * dr + dc * dc) * vis.grid.posting_m * vis.grid.posting_m > radius_m * radius_m)
        continue;
      const int c = col + dc, rr = row + dr;
      if (c < 0 || rr < 0 || c >= vis.grid.width || rr >= vis.grid.height) continue;
      if (vis.values(c, rr) == value) return true;
    }
  }
  return false;
}

// Band 0: 0-5 m, band 1: 5-10 m from the mast.
// Completeness on rect_vis (seen in both rectified views, RectifiedVisibility) at least 8 cm from
// any cell not so seen, and also on truth/visibility.tif's visible cells at least 8 cm from hidden
// ones (the figure, which counts what the rectified crops lose); occlusion correctness on
// visibility.tif's hidden cells at least 12 cm from any visible one.
std::vector<BandStats> Evaluate(const terrain::SiteDem& dem, const testing::LanderTruth& truth,
                                const testing::TruthRaster& rect_vis) {
  std::vector<BandStats> bands(2);
  const terrain::DemGrid& g = dem.grid;
  const testing::TruthRaster& vis = truth.visibility;
  for (int row = 0; row < g.height; ++row) {
    for (int col = 0; col < g.width; ++col) {
      const double x = g.X(col), y = g.Y(row), range = std::hypot(x, y);
      if (range >= 10) continue;
      BandStats& b = bands[range < 5 ? 0 : 1];
      const int tc = static_cast<int>(std::lround(vis.grid.Col(x)));
      const int tr = static_cast<int>(std::lround(vis.grid.Row(y)));
      const bool visible = vis.values(tc, tr) == 1;
      const float h = dem.height_m(col, row);
      if (visible && !AnyWithin(vis, tc, tr, 0.08, 0)) {
        ++b.raw_total;
        b.raw_seen += std::isfinite(h) ? 1 : 0;
      }
      if (rect_vis.values(col, row) == 1 && !AnyWithin(rect_vis, col, row, 0.08, 0)) {
        ++b.complete_total;
        b.complete_seen += std::isfinite(h) ? 1 : 0;
      }
      if (!visible && !AnyWithin(vis, tc, tr, 0.12, 1)) {
        ++b.hidden_total;
        b.hidden_unseen += std::isfinite(h) ? 0 : 1;
      }
      if (std::isfinite(h) && visible) {
        const double err = h - truth.terrain.Bilinear(x, y);
        b.errors.push_back(err);
        b.within_sigma += std::abs(err) <= dem.sigma_m(col, row) ? 1 : 0;
      }
    }
  }
  return bands;
}

void Print(const char* method, const std::vector<BandStats>& bands, double ms, long long cells) {
  const char* names[] = {"0-5 m", "5-10 m"};
  for (int i = 0; i < 2; ++i) {
    const BandStats& b = bands[i];
    std::printf(
        "%-10s %-6s rms %.4f m  p95 %.4f m  max %.4f m  complete %.1f %% (raw views %.1f "
        "%%)  occluded %.1f %%  within sigma %.1f %%  (%zu heights)\n",
        method, names[i], b.Rms(), b.Quantile(0.95), b.Quantile(1.0),
        100.0 * b.complete_seen / std::max(1ll, b.complete_total),
        100.0 * b.raw_seen / std::max(1ll, b.raw_total),
        100.0 * b.hidden_unseen / std::max(1ll, b.hidden_total),
        100.0 * b.within_sigma / std::max<size_t>(1, b.errors.size()), b.errors.size());
  }
  std::printf("%-10s %.0f ms for %lld cells (%.2f Mcells/s)\n", method, ms, cells,
              cells / ms / 1e3);
}

TEST(RayCastLanderAccuracy, TrueDisparitiesBeatTheTargetsByRangeBand) {
  const char* dev = std::getenv("TERRANAV_SITE_DEV_DATASET");
  if (!dev) TN_SKIP_WITHOUT_EGL(Context());
  const std::string dir = dev ? std::string(dev) : MakeDataset();
  const testing::LanderTruth truth = testing::ReadLanderTruth(dir);
  ASSERT_GE(truth.pairs.size(), 20u);
  // The truth posts within 10 m of the mast: the DEM is scored at the posts themselves.
  terrain::DemGrid grid;
  grid.posting_m = truth.terrain.grid.posting_m;
  const int n = static_cast<int>(std::ceil(10 / grid.posting_m));
  const double c0 = std::round(truth.terrain.grid.Col(0)),
               r0 = std::round(truth.terrain.grid.Row(0));
  grid.x0_m = truth.terrain.grid.X(c0 - n);
  grid.y0_m = truth.terrain.grid.Y(r0 - n);
  grid.width = grid.height = 2 * n + 1;

  auto time = [](auto&& fn) {
    const auto t0 = std::chrono::steady_clock::now();
    fn();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  terrain::SiteDem ray, grd;
  const double ray_ms = time([&] { ray = RayCastDem(truth.pairs, grid, {}, Backend::kCpu); });
  const double grd_ms = time([&] { grd = GridPointsDem(truth.pairs, grid); });
  testing::TruthRaster rect_vis;
  rect_vis.grid = grid;
  const Image<uint8_t> rv = testing::RectifiedVisibility(truth, grid);
  rect_vis.values = Image<double>(grid.width, grid.height);
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) rect_vis.values(c, r) = rv(c, r);
  }
  const std::vector<BandStats> rb = Evaluate(ray, truth, rect_vis),
                               gb = Evaluate(grd, truth, rect_vis);
  Print("raycast", rb, ray_ms, grid.cells());
  Print("gridding", gb, grd_ms, grid.cells());
  for (int i = 0; i < 2; ++i) {
    EXPECT_LE(rb[i].Rms(), testing::kLanderTrueDisparityRmsM) << "band " << i;
    EXPECT_GE(rb[i].complete_seen, 0.9 * rb[i].complete_total) << "band " << i;
    EXPECT_GE(rb[i].hidden_unseen, 0.9 * rb[i].hidden_total) << "band " << i;
    EXPECT_GT(rb[i].complete_total, 1000);
    EXPECT_GT(rb[i].hidden_total, 100);
  }
}

}  // namespace
}  // namespace terranav::site
