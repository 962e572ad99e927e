// Horizon rendering, CPU side: the skipping path equals the reference bit for bit on rough
// multi-level terrain (with and without curvature, awkward azimuth steps and tile sizes), batch
// equals one-by-one, level seams against the whole DEM at its finest level, the level-of-detail
// bound, and bad input.
#include "terranav/horizon/render.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "horizon/internal/render_stages.h"
#include "terrain/synthetic_dem.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

using testing::CentredGrid;
using testing::PostGrid;
constexpr double kDeg = M_PI / 180.0;

// Rough terrain: sum of random sines plus hash noise, metres.
double Rough(double x, double y) {
  double h = 30 * std::sin(x / 97.0 + 1.3) * std::cos(y / 61.0) +
             18 * std::sin((x + 2 * y) / 37.0) +
             40 * std::exp(-((x - 300) * (x - 300) + (y + 200) * (y + 200)) / 20000.0);
  const uint32_t k = static_cast<uint32_t>(std::lround(x * 7.0)) * 73856093u ^
                     static_cast<uint32_t>(std::lround(y * 7.0)) * 19349663u;
  h += static_cast<double>(k % 1000) / 1000.0 * 2.0;
  return h;
}

// A built multi-level pyramid: 2 m inner DEM with a hole, 16 m outer DEM (cached per process).
std::string RoughPyramidDir() {
  static std::string dir;
  if (!dir.empty()) return dir;
  dir = testing::TempDir();
  PostGrid gf = CentredGrid(500, 2), gc = CentredGrid(4000, 16);
  Image<float> hf = testing::SampleHeights(gf, Rough);
  for (int j = 300; j < 330; ++j)
    for (int i = 60; i < 90; ++i) hf(i, j) = std::nanf("");
  testing::WriteDemTiff(dir + "/fine.tif", gf, hf, 32610, 560000, 5120000);
  testing::WriteDemTiff(dir + "/coarse.tif", gc, testing::SampleHeights(gc, Rough), 32610, 560000,
                        5120000);
  terrain::TilePyramidBuildOptions o;
  o.dem_paths = {dir + "/fine.tif", dir + "/coarse.tif"};
  o.has_origin = true;
  o.origin_e = 560000;
  o.origin_n = 5120000;
  o.tile_size = 64;
  terrain::BuildTilePyramid(o, dir + "/pyr");
  return dir;
}

void ExpectProfilesEqual(const HorizonProfile& a, const HorizonProfile& b,
                         const std::string& what) {
  ASSERT_EQ(a.size(), b.size());
  int mismatches = 0;
  size_t first = 0;
  for (size_t k = 0; k < a.size(); ++k) {
    const bool same = (a.elevation_rad[k] == b.elevation_rad[k] ||
                       (std::isnan(a.elevation_rad[k]) && std::isnan(b.elevation_rad[k]))) &&
                      (a.distance_m[k] == b.distance_m[k] ||
                       (std::isnan(a.distance_m[k]) && std::isnan(b.distance_m[k])));
    if (!same && mismatches++ == 0) first = k;
  }
  EXPECT_EQ(mismatches, 0) << what << ": " << mismatches << " azimuths differ, first " << first
                           << ": " << a.elevation_rad[first] << " / " << a.distance_m[first]
                           << " vs " << b.elevation_rad[first] << " / " << b.distance_m[first];
}

TEST(HorizonRenderTest, SkippingEqualsReferenceBitForBit) {
  auto pyr = terrain::TilePyramid::Open(RoughPyramidDir() + "/pyr");
  ASSERT_GE(pyr->num_levels(), 4);
  std::vector<Observer> obs = {{0, 0, 1.5},
                               {-381.3, 212.7, 2.0},
                               {455.5, -470.1, 0.0},
                               {-2100, 1500, 10.0},
                               {-375, -122, 1.5}};  // the last one next to the hole
  for (double radius : {0.0, kMarsRadiusM}) {
    for (double step : {0.37, 1.0}) {
      HorizonRenderOptions o;
      o.body_radius_m = radius;
      o.azimuth_step_rad = step * M_PI / 180.0;
      o.max_range_m = 3500;
      auto ref = HorizonRenderer::Create(pyr, o, Backend::kCpuReference);
      auto fast = HorizonRenderer::Create(pyr, o, Backend::kCpu);
      const std::vector<HorizonProfile> a = ref->Profiles(obs);
      const std::vector<HorizonProfile> b = fast->Profiles(obs);
      for (size_t i = 0; i < obs.size(); ++i) {
        ExpectProfilesEqual(a[i], b[i],
                            "observer " + std::to_string(i) + " R " + std::to_string(radius));
      }
      // A batch equals one-by-one calls.
      ExpectProfilesEqual(fast->Profile(obs[1]), b[1], "single vs batch");
    }
  }
}

// The fast CPU path splits the rays among NumThreads() threads: 1 and 2 threads give identical
// profiles.
TEST(HorizonRenderTest, SameProfilesWithOneAndTwoThreads) {
  auto pyr = terrain::TilePyramid::Open(RoughPyramidDir() + "/pyr");
  const std::vector<Observer> obs = {{0, 0, 1.5}, {-381.3, 212.7, 2.0}, {-375, -122, 1.5}};
  HorizonRenderOptions o;
  o.body_radius_m = kMarsRadiusM;
  o.azimuth_step_rad = 0.37 * M_PI / 180.0;
  o.max_range_m = 3500;
  auto fast = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  SetNumThreads(1);
  const std::vector<HorizonProfile> one = fast->Profiles(obs);
  SetNumThreads(2);
  const std::vector<HorizonProfile> two = fast->Profiles(obs);
  SetNumThreads(0);
  for (size_t i = 0; i < obs.size(); ++i)
    ExpectProfilesEqual(one[i], two[i], "observer " + std::to_string(i));
}

TEST(HorizonRenderTest, LevelsAreChosenByDistanceWithinTheStatedBound) {
  auto pyr = terrain::TilePyramid::Open(RoughPyramidDir() + "/pyr");
  HorizonRenderOptions o;
  o.body_radius_m = 0;
  o.max_range_m = 3500;
  o.lod_error_rad =
      2.0 * M_PI / 180.0;  // the rough terrain's bounds are metres: coarse levels only this way
  const internal::MarchTable t = internal::BuildMarchTable(pyr->index(), o);
  ASSERT_GE(t.bands.size(), 2u);
  const double tan_lod = std::tan(o.lod_error_rad);
  for (const internal::MarchBand& b : t.bands) {
    // A band of level L starts no nearer than E_L / tan(lod).
    EXPECT_GE(b.start_m + 1e-9, pyr->level(b.level).max_height_error_m / tan_lod)
        << "level " << b.level;
    EXPECT_DOUBLE_EQ(b.step_m, 0.5 * pyr->level(b.level).spacing_m);
  }
  for (size_t k = 1; k < t.size(); ++k) ASSERT_GT(t.t_m[k], t.t_m[k - 1]);
}

// Seam test: an observer near a tile and level boundary, against the whole DEM held
// in memory at its finest level, with the same sample positions (fixed step): every sample
// differs by at most lod_error_rad, so the horizon does too.
TEST(HorizonRenderTest, SeamObserverMatchesWholeFinestDemWithinLodBound) {
  if (testing::DataDir().empty())
    GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data";
  const std::string dem = testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem";
  const std::string dir = testing::TempDir();
  terrain::TilePyramidBuildOptions bo;
  bo.dem_paths = {dem};
  bo.tile_size = 64;
  const terrain::PyramidIndex ix = terrain::BuildTilePyramid(bo, dir + "/pyr");
  auto pyr = terrain::TilePyramid::Open(dir + "/pyr");
  ASSERT_GE(pyr->num_levels(), 3);
  for (int l = 0; l < pyr->num_levels(); ++l) {
    std::printf("[ seam ] level %d: %.0f m, height error bound %.2f m\n", l, ix.levels[l].spacing_m,
                ix.levels[l].max_height_error_m);
  }
  const Image<float> level0 = pyr->ReadLevel(0);
  auto whole =
      terrain::TilePyramid::FromImage(level0, ix.levels[0].spacing_m, ix.x0_m, ix.y0_m, 1024);
  const double s = ix.levels[0].spacing_m;
  // Next to the corner of four level-0 tiles (posts 128, 192).
  const double ox = ix.x0_m + 128 * s + 0.3 * s, oy = ix.y0_m - 192 * s - 0.2 * s;
  for (double lod_deg : {0.01, 0.5, 2.0}) {
    HorizonRenderOptions o;
    o.body_radius_m = 0;
    o.max_range_m = 6000;
    o.azimuth_step_rad = 0.5 * M_PI / 180.0;
    o.fixed_step_m = 0.5 * s;
    o.lod_error_rad = lod_deg * M_PI / 180.0;
    auto tiled = HorizonRenderer::Create(pyr, o, Backend::kCpu);
    const internal::MarchTable table = internal::BuildMarchTable(pyr->index(), o);
    EXPECT_GE(table.bands.size(), lod_deg < 0.1 ? 1u : 2u);
    HorizonRenderOptions fo = o;
    auto flat = HorizonRenderer::Create(whole, fo, Backend::kCpu);
    const HorizonProfile a = tiled->Profile({ox, oy, 1.5});
    const HorizonProfile b = flat->Profile({ox, oy, 1.5});
    ASSERT_EQ(a.eye_z_m, b.eye_z_m);
    double worst = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_FALSE(std::isnan(a.elevation_rad[k]));
      worst = std::max(worst, std::abs(double(a.elevation_rad[k]) - b.elevation_rad[k]));
    }
    // float storage of the angles adds ~1e-7 rad.
    EXPECT_LE(worst, lod_deg * kDeg + 2e-7)
        << "lod " << lod_deg << " deg, " << table.bands.size() << " bands";
    std::printf("[ seam ] lod %.3f deg: %zu bands, max |tiled - whole finest| = %.5f deg\n",
                lod_deg, table.bands.size(), worst / kDeg);
  }
  // With every level beyond range the tiles alone must reproduce the whole DEM exactly.
  HorizonRenderOptions o;
  o.body_radius_m = kMarsRadiusM;
  o.max_range_m = 6000;
  o.lod_error_rad = 1e-6 * M_PI / 180.0;
  auto tiled = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  auto flat = HorizonRenderer::Create(whole, o, Backend::kCpu);
  ExpectProfilesEqual(tiled->Profile({ox, oy, 1.5}), flat->Profile({ox, oy, 1.5}),
                      "finest tiles vs whole DEM");
}

TEST(HorizonRenderTest, BadInput) {
  PostGrid g = CentredGrid(100, 1);
  auto pyr = testing::MemoryPyramid(g, [](double x, double) { return 0.1 * x; });
  HorizonRenderOptions o;
  auto r = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  // Outside the DEM.
  try {
    r->Profile({500, 0, 1.5});
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("outside"), std::string::npos) << e.what();
  }
  // Under the terrain (absolute height below the ground of 5 m at x = 50).
  try {
    r->Profile({50, 0, 2.0, /*height_above_ground=*/false});
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("under the terrain"), std::string::npos) << e.what();
  }
  EXPECT_THROW(r->Profile({0, 0, -1.0}), InvalidArgument);
  EXPECT_THROW(r->Profile({std::nan(""), 0, 1.0}), InvalidArgument);
  // Over no data.
  Image<float> holes = testing::SampleHeights(g, [](double, double) { return 1.0; });
  holes(100, 100) = holes(101, 100) = holes(100, 101) = holes(101, 101) = std::nanf("");
  auto pyr2 = terrain::TilePyramid::FromImage(holes, 1, -100, 100);
  auto r2 = HorizonRenderer::Create(pyr2, o, Backend::kCpu);
  EXPECT_THROW(r2->Profile({0.5, -0.5, 1.5}), InvalidArgument);
  Image<float> none(10, 10, 1, std::nanf(""));
  EXPECT_THROW(terrain::TilePyramid::FromImage(none, 1, 0, 0), InvalidArgument);
  // Options.
  HorizonRenderOptions bad = o;
  bad.azimuth_step_rad = 0;
  EXPECT_THROW(HorizonRenderer::Create(pyr, bad, Backend::kCpu), InvalidArgument);
  bad = o;
  bad.max_range_m = -1;
  EXPECT_THROW(HorizonRenderer::Create(pyr, bad, Backend::kCpu), InvalidArgument);
  bad = o;
  bad.body_radius_m = 5;
  EXPECT_THROW(HorizonRenderer::Create(pyr, bad, Backend::kCpu), InvalidArgument);
  EXPECT_THROW(ParseBodyRadius("pluto"), InvalidArgument);
  EXPECT_EQ(ParseBodyRadius("moon"), kMoonRadiusM);
  EXPECT_EQ(ParseBodyRadius("none"), 0.0);
  EXPECT_EQ(ParseBodyRadius("3396190"), 3396190.0);
  // A memory budget smaller than one tile.
  terrain::TileCacheOptions tiny;
  tiny.host_budget_bytes = 100;
  EXPECT_THROW(terrain::TilePyramid::FromImage(holes, 1, -100, 100, 256, tiny), InvalidArgument);
}

// A non-finite camera pose is refused by name (it used to index the profile with NaN and crash in
// CurveFromProfile), on the CPU paths; and a camera whose focal length overflows the fan is
// refused by PinholeCamera::Validate.
TEST(HorizonRenderTest, NonFinitePoseOrAbsurdCameraIsAnError) {
  PostGrid g = CentredGrid(100, 1);
  auto pyr = testing::MemoryPyramid(g, [](double x, double) { return 0.1 * x; });
  const PinholeCamera cam = PinholeCamera::FromFov(32, 24, 60 * kDeg);
  for (Backend b : {Backend::kCpu, Backend::kCpuReference}) {
    auto r = HorizonRenderer::Create(pyr, HorizonRenderOptions{}, b);
    CameraPose ok;
    EXPECT_EQ(r->CameraCurve(cam, ok).row_px.size(), 32u);  // the control: a finite pose works
    for (double CameraPose::*field :
         {&CameraPose::pitch_rad, &CameraPose::roll_rad, &CameraPose::heading_rad}) {
      for (double bad : {std::nan(""), HUGE_VAL}) {
        CameraPose p;
        p.*field = bad;
        try {
          r->CameraCurve(cam, p);
          ADD_FAILURE() << "expected InvalidArgument for " << bad;
        } catch (const InvalidArgument& e) {
          EXPECT_NE(std::string(e.what()).find("must be finite"), std::string::npos) << e.what();
        }
      }
    }
    PinholeCamera huge = cam;
    huge.fx = huge.fy = 1e20;
    EXPECT_THROW(r->CameraCurve(huge, ok), InvalidArgument);
  }
}

}  // namespace
}  // namespace terranav::horizon
