// Parity: raster horizon camera curves (render_raster.h: EGL rasterisation of the tile mesh, sky
// mask boundary) against the CPU reference ray march (render.h) on the same level, within
// kHorizonRasterPx per column: a synthetic hilly DEM (curvature on and off, yaw, pitch, roll, a
// batch at one position and at several) and the Mt St Helens DEM. Bad input. Skips visibly
// without an EGL/OpenGL 4.5 context.
#include "terranav/horizon/render_raster.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "terrain/synthetic_dem.h"
#include "terranav/core/error.h"
#include "terranav/horizon/render.h"
#include "terranav/render/egl_context.h"
#include "testing/data.h"
#include "testing/egl_test.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

using testing::CentredGrid;

std::shared_ptr<render::EglContext> Context() {
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  return ctx;
}
// Skips visibly without EGL; fails under TERRANAV_REQUIRE_EGL=1 (testing/egl_test.h).
#define TN_REQUIRE_EGL() TN_SKIP_WITHOUT_EGL(Context())

double Hills(double x, double y) {
  return 25 * std::sin(x / 83.0 + 0.4) * std::cos(y / 57.0) + 12 * std::sin((x - 2 * y) / 41.0) +
         60 * std::exp(-((x + 700) * (x + 700) + (y - 900) * (y - 900)) / 90000.0);
}

std::shared_ptr<terrain::TilePyramid> HillsPyramid() {
  static std::shared_ptr<terrain::TilePyramid> pyr =
      testing::MemoryPyramid(CentredGrid(2000, 5), Hills, 128);
  return pyr;
}

// A row within the continuous range of the convention: -1 (row <= 0) -> 0, H (row > H-1) -> H-1.
double Clamp(float row, int h) { return std::clamp(static_cast<double>(row), 0.0, h - 1.0); }

struct Diff {
  double max_px = 0, sum_px = 0;
  long n = 0;
  void Add(double d) {
    max_px = std::max(max_px, d);
    sum_px += d;
    ++n;
  }
};

// Compares raster and ray-cast curves column by column; returns the statistics.
Diff CompareCurves(const char* what, const std::vector<HorizonCurve>& ray,
                   const std::vector<HorizonCurve>& ras, const PinholeCamera& cam) {
  Diff d;
  EXPECT_EQ(ray.size(), ras.size());
  long interior = 0;
  for (size_t k = 0; k < ray.size() && k < ras.size(); ++k) {
    EXPECT_EQ(ras[k].row_px.size(), static_cast<size_t>(cam.width));
    if (ras[k].row_px.size() != static_cast<size_t>(cam.width)) continue;
    EXPECT_DOUBLE_EQ(ray[k].eye_z_m, ras[k].eye_z_m);
    for (int u = 0; u < cam.width; ++u) {
      const float a = ray[k].row_px[static_cast<size_t>(u)],
                  b = ras[k].row_px[static_cast<size_t>(u)];
      if (a > 0 && a < cam.height) ++interior;
      const double e = std::abs(Clamp(a, cam.height) - Clamp(b, cam.height));
      d.Add(e);
      EXPECT_LE(e, testing::kHorizonRasterPx)
          << what << " pose " << k << " column " << u << ": ray cast " << a << ", raster " << b;
    }
  }
  // The scenes are chosen so that the horizon crosses most columns (the test would be vacuous
  // on all-sky or all-ground views).
  EXPECT_GT(interior, static_cast<long>(ray.size()) * cam.width / 2) << what;
  std::printf("[ raster ] %-28s %zu curves x %d columns: max %.3f px, mean %.3f px\n", what,
              ray.size(), cam.width, d.max_px, d.n ? d.sum_px / d.n : 0.0);
  return d;
}

std::vector<CameraPose> HillPoses() {
  std::vector<CameraPose> poses;
  for (int k = 0; k < 4; ++k) {
    CameraPose p;
    p.position = {-100.0 + 60 * k, 40.0 * k - 30, 1.5 + 2.0 * k};
    p.heading_rad = 0.3 + 1.6 * k;
    p.pitch_rad = 0.04 * (k - 1);
    p.roll_rad = -0.05 * (k - 2);
    poses.push_back(p);
  }
  return poses;
}

TEST(HorizonRaster, HillsMatchRayCastFlat) {
  TN_REQUIRE_EGL();
  HorizonRenderOptions o;
  o.max_range_m = 1800;
  o.body_radius_m = 0;
  const PinholeCamera cam = PinholeCamera::FromFov(161, 97, 1.2);
  const std::vector<CameraPose> poses = HillPoses();
  auto ray = HorizonRenderer::Create(HillsPyramid(), o, Backend::kCpuReference);
  auto ras = RasterHorizonRenderer::Create(HillsPyramid(), o, {}, Context());
  CompareCurves("hills, flat", ray->CameraCurves(cam, poses), ras->CameraCurves(cam, poses), cam);
}

TEST(HorizonRaster, HillsMatchRayCastCurvedDistortedBatch) {
  TN_REQUIRE_EGL();
  HorizonRenderOptions o;
  o.max_range_m = 1900;
  o.body_radius_m = 20000;  // a small body, so that curvature matters at this range
  PinholeCamera cam = PinholeCamera::FromFov(130, 90, 1.0);
  cam.distortion.k1 = -0.08;
  cam.distortion.k2 = 0.01;
  // A localizer-style batch: candidate orientations at one position (one terrain upload).
  std::vector<CameraPose> poses;
  for (int k = 0; k < 6; ++k) {
    CameraPose p;
    p.position = {35.0, -20.0, 2.0};
    p.heading_rad = k * 1.05;
    p.pitch_rad = -0.03 + 0.01 * k;
    p.roll_rad = 0.02 * (k - 3);
    poses.push_back(p);
  }
  auto ray = HorizonRenderer::Create(HillsPyramid(), o, Backend::kCpuReference);
  auto ras = RasterHorizonRenderer::Create(HillsPyramid(), o, {}, Context());
  CompareCurves("hills, curved, distorted", ray->CameraCurves(cam, poses),
                ras->CameraCurves(cam, poses), cam);
}

TEST(HorizonRaster, MtStHelensMatchesRayCast) {
  TN_REQUIRE_EGL();
  if (testing::DataDir().empty())
    GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data";
  auto pyr = terrain::TilePyramid::FromDem(testing::DataDir() +
                                           "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem");
  HorizonRenderOptions o;
  o.max_range_m = 5000;
  // The reference marches at 0.1 post (3 m) here: at its default half-post step (15 m) it misses
  // crests of this rough 30 m DEM by up to 1.8 px at this focal length (its own sampling error,
  // not a level difference); at 0.1 post raster and ray cast agree within 0.6 px.
  o.step_fraction = 0.1;
  o.body_radius_m = kEarthRadiusM;
  const PinholeCamera cam = PinholeCamera::FromFov(200, 120, 1.3);
  std::vector<CameraPose> poses;
  for (int k = 0; k < 3; ++k) {
    CameraPose p;
    p.position = {-600.0 + 500 * k, 300.0 - 250 * k, 1.7};
    p.heading_rad = 0.5 + 2.1 * k;
    p.pitch_rad = 0.05;
    poses.push_back(p);
  }
  auto ray = HorizonRenderer::Create(pyr, o, Backend::kCpuReference);
  auto ras = RasterHorizonRenderer::Create(pyr, o, {}, Context());
  CompareCurves("mt st helens", ray->CameraCurves(cam, poses), ras->CameraCurves(cam, poses), cam);
}

TEST(HorizonRaster, BadInput) {
  HorizonRenderOptions o;
  RasterHorizonOptions r;
  r.level = 3;  // the in-memory pyramid has one level
  EXPECT_THROW(RasterHorizonRenderer::Create(HillsPyramid(), o, r, Context()), InvalidArgument);
  r = {};
  r.row_supersampling = 0;
  EXPECT_THROW(RasterHorizonRenderer::Create(HillsPyramid(), o, r, Context()), InvalidArgument);
  EXPECT_THROW(RasterHorizonRenderer::Create(nullptr, o, {}, Context()), InvalidArgument);
  TN_REQUIRE_EGL();
  auto ras = RasterHorizonRenderer::Create(HillsPyramid(), o, {}, Context());
  const PinholeCamera cam = PinholeCamera::FromFov(64, 48, 1.0);
  CameraPose outside;
  outside.position = {5000, 0, 1.5};
  EXPECT_THROW(ras->CameraCurve(cam, outside), InvalidArgument);
  CameraPose under;
  under.position = {0, 0, -500, false};
  EXPECT_THROW(ras->CameraCurve(cam, under), InvalidArgument);
  RasterHorizonOptions small;
  small.max_window_posts = 100;  // 10 km at 5 m needs 4000 posts a side (clipped to the DEM: 801)
  auto tiny = RasterHorizonRenderer::Create(HillsPyramid(), o, small, Context());
  CameraPose p;
  EXPECT_THROW(tiny->CameraCurve(cam, p), InvalidArgument);
}

}  // namespace
}  // namespace terranav::horizon
