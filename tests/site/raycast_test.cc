// Vertical-line ray casting (terranav/site/raycast.h) on analytic scenes rendered exactly into
// disparity maps (analytic_scene.h): heights, occlusions, invalid disparity, the combination of
// pairs, determinism and the sigma's calibration. Every scene here is made up in the test (no
// dataset, no seed shared with development runs: the noise seeds are named where used).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "analytic_scene.h"
#include "site/internal/raycast_stages.h"
#include "terranav/core/error.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

using testing::AnalyticRock;
using testing::AnalyticScene;

constexpr double kDeg = std::numbers::pi / 180;

terrain::DemGrid Grid(double xmin, double ymax, double posting, int w, int h) {
  terrain::DemGrid g;
  g.x0_m = xmin;
  g.y0_m = ymax;
  g.posting_m = posting;
  g.width = w;
  g.height = h;
  return g;
}

// A pair on a 1.5 m mast looking north and 35 degrees down: 96 px, f = 80 px (62 degrees), the
// lander head's 0.5 m baseline.
RayCastPair MastPair(const AnalyticScene& scene, double heading_deg = 0, bool with_right = true) {
  const stereo::RectifiedRig rig = testing::MakeRectifiedRig(96, 96, 80, 0.5);
  const Rigid3d site_from_rect_left =
      WorldFromCamera(heading_deg * kDeg, -35 * kDeg, 0, Eigen::Vector3d(0, -0.5, 1.5));
  return testing::RenderAnalyticPair(scene, rig, site_from_rect_left, with_right);
}

TEST(RayCast, TiltedPlaneHeightsExact) {
  AnalyticScene scene;
  scene.slope_x = 0.05;
  scene.slope_y = -0.08;
  scene.z0_m = 0.1;
  const std::vector<RayCastPair> pairs = {MastPair(scene)};
  const terrain::DemGrid grid = Grid(-1.5, 5.0, 0.1, 31, 46);
  for (Backend backend : {Backend::kCpuReference, Backend::kCpu}) {
    const terrain::SiteDem dem = RayCastDem(pairs, grid, {}, backend);
    long long seen = 0;
    double max_err = 0;
    for (int r = 0; r < grid.height; ++r) {
      for (int c = 0; c < grid.width; ++c) {
        if (!std::isfinite(dem.height_m(c, r))) continue;
        ++seen;
        max_err = std::max(max_err, std::abs(dem.height_m(c, r) -
                                             scene.PlaneZ(grid.X(c), grid.Y(r))));
        EXPECT_EQ(dem.count(c, r), 1);
        EXPECT_EQ(dem.pair(c, r), 0);
        EXPECT_GT(dem.sigma_m(c, r), 0);
      }
    }
    std::printf("%s: %lld cells seen, max height error %.3g m\n", BackendName(backend).data(), seen,
                max_err);
    // The candidate footprint at height 0 covers most of the grid's 1426 cells.
    EXPECT_GT(seen, 600) << BackendName(backend);
    EXPECT_LE(max_err, testing::kRayCastPlaneHeightAbsM) << BackendName(backend);
  }
}

}  // namespace
}  // namespace terranav::site
