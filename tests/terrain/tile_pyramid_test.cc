// Tile pyramid: building from GeoTIFFs (finer wins, nodata fill, levels, error bound), the
// stored form as GDAL sees it, lazy loading and LRU eviction, max mips, and bad input.
#include "terranav/terrain/tile_pyramid.h"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>

#include "terrain/synthetic_dem.h"
#include "terranav/core/error.h"
#include "testing/data.h"

namespace terranav::terrain {
namespace {

using testing::CentredGrid;
using testing::PostGrid;

double Smooth(double x, double y) {
  return 100 + 20 * std::sin(x / 90.0) + 15 * std::cos(y / 70.0) + 0.01 * x;
}

// Fine source (2 m, +-300 m) = Smooth; coarse source (8 m, +-1500 m) = Smooth + 5, both UTM 32N
// around (500000, 5700000).
struct TwoSources {
  std::string fine, coarse, dir;
  TwoSources(bool fine_hole = false) {
    dir = testing::TempDir();
    fine = dir + "/fine.tif";
    coarse = dir + "/coarse.tif";
    PostGrid gf = CentredGrid(300, 2), gc = CentredGrid(1500, 8);
    Image<float> hf = testing::SampleHeights(gf, Smooth);
    if (fine_hole) {
      for (int j = 100; j < 120; ++j)
        for (int i = 140; i < 170; ++i) hf(i, j) = std::nanf("");
    }
    Image<float> hc =
        testing::SampleHeights(gc, [](double x, double y) { return Smooth(x, y) + 5; });
    testing::WriteDemTiff(fine, gf, hf, 32632, 500000, 5700000, -9999);
    testing::WriteDemTiff(coarse, gc, hc, 32632, 500000, 5700000);
  }
};

TEST(TilePyramidTest, BuildsLevelsWithFinerSourceWinning) {
  TwoSources src;
  TilePyramidBuildOptions o;
  o.dem_paths = {src.coarse, src.fine};
  o.has_origin = true;
  o.origin_e = 500000;
  o.origin_n = 5700000;
  o.tile_size = 64;
  const std::string out = src.dir + "/pyr";
  PyramidIndex ix = BuildTilePyramid(o, out);
  ASSERT_GE(ix.num_levels(), 4);
  EXPECT_DOUBLE_EQ(ix.levels[0].spacing_m, 2.0);
  EXPECT_DOUBLE_EQ(ix.levels[2].spacing_m, 8.0);
  EXPECT_EQ(ix.levels.back().tiles_x * ix.levels.back().tiles_y, 1);
  // Level 0 only where the fine source is: about (600 / 128)^2 tiles of the 47x47 grid.
  int present0 = 0;
  for (uint8_t p : ix.levels[0].present) present0 += p;
  EXPECT_GT(present0, 0);
  EXPECT_LE(present0, 36);
  EXPECT_LT(present0, ix.levels[0].tiles_x * ix.levels[0].tiles_y / 10);

  auto pyr = TilePyramid::Open(out);
  int level = -1;
  // Inside the fine source: its values (bilinear of a smooth function, 2 m posts).
  const double h_in = pyr->HeightAt(37.3, -81.1, &level);
  EXPECT_EQ(level, 0);
  EXPECT_NEAR(h_in, Smooth(37.3, -81.1), 0.02);
  // Outside: the coarse source (+5 m) from the first level it feeds (8 m).
  const double h_out = pyr->HeightAt(900.0, 700.0, &level);
  EXPECT_EQ(level, 2);
  EXPECT_NEAR(h_out, Smooth(900, 700) + 5, 0.1);
  // The error bound of coarser levels covers their deviation from level 0 where it has data.
  for (int l = 1; l < ix.num_levels(); ++l) {
    EXPECT_GE(ix.levels[l].max_height_error_m, ix.levels[l - 1].max_height_error_m);
  }
  for (double x = -250; x <= 250; x += 17.1) {
    for (double y = -250; y <= 250; y += 23.3) {
      const double h0 = pyr->HeightAt(x, y);
      for (int l = 1; l < ix.num_levels(); ++l) {
        const LevelInfo& li = ix.levels[l];
        const double fx = (x - ix.x0_m) / li.spacing_m, fy = (ix.y0_m - y) / li.spacing_m;
        const int i = static_cast<int>(fx), j = static_cast<int>(fy);
        auto tile = pyr->GetTile(l, i / ix.tile_size, j / ix.tile_size);
        ASSERT_NE(tile, nullptr);
        const int n = ix.tile_size + 1, ci = i % ix.tile_size, cj = j % ix.tile_size;
        const float* p = tile->heights.data() + cj * n + ci;
        const double ax = fx - i, ay = fy - j;
        const double hl =
            (1 - ay) * ((1 - ax) * p[0] + ax * p[1]) + ay * ((1 - ax) * p[n] + ax * p[n + 1]);
        // Bound holds at level-0 posts; between them add level 0's own interpolation error.
        EXPECT_LE(std::abs(hl - h0), li.max_height_error_m + 0.05)
            << "level " << l << " at " << x << "," << y;
      }
    }
  }
}

TEST(TilePyramidTest, StoredFormIsReadableByGdal) {
  TwoSources src;
  TilePyramidBuildOptions o;
  o.dem_paths = {src.fine, src.coarse};
  o.tile_size = 128;
  const std::string out = src.dir + "/pyr";
  PyramidIndex ix = BuildTilePyramid(o, out);
  GDALAllRegister();
  for (int l = 0; l < ix.num_levels(); ++l) {
    GDALDataset* ds = GDALDataset::Open((out + "/" + ix.levels[l].file).c_str(), GDAL_OF_RASTER);
    ASSERT_NE(ds, nullptr);
    EXPECT_EQ(ds->GetRasterXSize(), ix.levels[l].width);
    EXPECT_EQ(ds->GetRasterYSize(), ix.levels[l].height);
    int bx = 0, by = 0;
    ds->GetRasterBand(1)->GetBlockSize(&bx, &by);
    EXPECT_EQ(bx, 128);
    EXPECT_EQ(by, 128);
    double gt[6];
    ASSERT_EQ(ds->GetGeoTransform(gt), CE_None);
    EXPECT_NEAR(gt[1], ix.levels[l].spacing_m, 1e-9);
    ASSERT_NE(ds->GetSpatialRef(), nullptr);
    OGRSpatialReference utm;
    utm.importFromEPSG(32632);
    EXPECT_TRUE(ds->GetSpatialRef()->IsSame(&utm));
    GDALClose(ds);
  }
  // Origin defaults to the first DEM's centre, in its CRS.
  EXPECT_NEAR(ix.origin_e, 500000, 1.5);
  EXPECT_NEAR(ix.origin_n, 5700000, 1.5);
  // Round trip of index.json.
  PyramidIndex again = ReadPyramidIndex(out + "/index.json");
  EXPECT_EQ(again.levels.size(), ix.levels.size());
  EXPECT_EQ(again.levels[0].present, ix.levels[0].present);
}

// index.json version 2 names its quantities with units; a version-1 index of the previous
// release (keys "origin" and "tile_size") opens to the same pyramid.
TEST(TilePyramidTest, IndexKeysCarryUnitsAndVersionOneIsStillRead) {
  TwoSources src;
  TilePyramidBuildOptions o;
  o.dem_paths = {src.fine, src.coarse};
  o.tile_size = 64;
  o.has_origin = true;
  o.origin_e = 500010;
  o.origin_n = 5700020;
  const std::string out = src.dir + "/pyr";
  BuildTilePyramid(o, out);
  const auto read = [](const std::string& path) {
    std::ifstream in(path);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const std::string v2 = read(out + "/index.json");
  EXPECT_NE(v2.find("\"format_version\": 2"), std::string::npos) << v2.substr(0, 200);
  EXPECT_NE(v2.find("\"origin_en_m\""), std::string::npos);
  EXPECT_NE(v2.find("\"tile_size_posts\""), std::string::npos);
  std::string v1 = v2;
  const auto replace = [&](const std::string& from, const std::string& to) {
    const size_t at = v1.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    v1.replace(at, from.size(), to);
  };
  replace("\"format_version\": 2", "\"format_version\": 1");
  replace("\"origin_en_m\"", "\"origin\"");
  replace("\"tile_size_posts\"", "\"tile_size\"");
  auto now = TilePyramid::Open(out);
  const std::string old_dir = src.dir + "/pyr_v1";
  std::filesystem::create_directories(old_dir);
  for (const auto& e : std::filesystem::directory_iterator(out)) {
    if (e.path().filename() != "index.json")
      std::filesystem::copy(e.path(), old_dir / e.path().filename());
  }
  std::ofstream(old_dir + "/index.json") << v1;
  auto old = TilePyramid::Open(old_dir);
  EXPECT_EQ(old->index().origin_e, now->index().origin_e);
  EXPECT_EQ(old->index().origin_n, now->index().origin_n);
  EXPECT_EQ(old->index().tile_size, now->index().tile_size);
  for (double x : {-101.0, 0.0, 37.5}) {
    for (double y : {-44.0, 0.0, 12.25}) {
      EXPECT_EQ(old->HeightAt(x, y), now->HeightAt(x, y)) << x << ", " << y;
    }
  }
}

TEST(TilePyramidTest, NodataIsFilledFromCoarserLevelAndMarked) {
  TwoSources src(/*fine_hole=*/true);
  TilePyramidBuildOptions o;
  o.dem_paths = {src.fine, src.coarse};
  o.tile_size = 64;
  o.has_origin = true;
  o.origin_e = 500000;
  o.origin_n = 5700000;
  const std::string out = src.dir + "/pyr";
  PyramidIndex ix = BuildTilePyramid(o, out);
  auto pyr = TilePyramid::Open(out);
  // Hole: fine posts i in [140, 170), j in [100, 120) -> x = -300 + 2i, y = 300 - 2j.
  const double x = -300 + 2 * 155, y = 300 - 2 * 110;
  const int i = static_cast<int>(std::lround((x - ix.x0_m) / 2)),
            j = static_cast<int>(std::lround((ix.y0_m - y) / 2));
  auto tile = pyr->GetTile(0, i / 64, j / 64);
  ASSERT_NE(tile, nullptr);
  const size_t q = static_cast<size_t>(j % 64) * 65 + i % 64;
  EXPECT_EQ(tile->fill[q], kFillCoarser);
  // Filled from the coarse source (Smooth + 5), not the fine one (Smooth): level 1 (4 m) is
  // averaged from the fine source alone (the coarse one is not used below 8 / 1.5 m), so deep in
  // the hole it is itself filled from level 2 (8 m), where the fine source's 8 m footprints hold
  // only hole and the coarse source is sampled bilinearly. Posts of every level sit on multiples
  // of their spacing, the coarse pixels' centres 4 m off them, so the post (10, 80) is the
  // convex combination of coarse samples 0.375 at x = 4, 0.5 at x = 12, 0.125 at x = 20 (level 2
  // bilinear at x = 8 and 16, level 1 at x = 8 and 12, level 0 between them) and 0.5 each at
  // y = 76 and 84. Each linear step reproduces linear functions, so the combination's error is
  // at most 1/2 (max |f_xx| sum w dx^2 + max |f_yy| sum w dy^2) = 1/2 (20 / 90^2 * 28 + 15 / 70^2
  // * 16) = 0.059 m for the separable Smooth, plus float32 rounding (1e-5 m at 100 m).
  EXPECT_FALSE(std::isnan(tile->heights[q]));
  EXPECT_NEAR(tile->heights[q], Smooth(x, y) + 5, 0.06);
  // Outside the hole: source data.
  const size_t q2 = static_cast<size_t>((j + 20) % 64) * 65 + (i + 1) % 64;
  auto tile2 = pyr->GetTile(0, (i + 1) / 64, (j + 20) / 64);
  ASSERT_NE(tile2, nullptr);
  EXPECT_EQ(tile2->fill[q2], kFillSource);
}

TEST(TilePyramidTest, LazyLoadingAndLruEviction) {
  TwoSources src;
  TilePyramidBuildOptions o;
  o.dem_paths = {src.fine};
  o.tile_size = 32;
  const std::string out = src.dir + "/pyr";
  PyramidIndex ix = BuildTilePyramid(o, out);
  Tile probe;
  probe.size = 32;
  probe.heights.resize(33 * 33);
  probe.fill.resize(33 * 33);
  probe.BuildMaxMips();
  TileCacheOptions c;
  c.host_budget_bytes = 3 * probe.bytes();
  auto pyr = TilePyramid::Open(out, c);
  EXPECT_EQ(pyr->cache_stats().loads, 0u);  // lazy: nothing read at open
  int got = 0;
  for (int ty = 0; ty < ix.levels[0].tiles_y && got < 6; ++ty)
    for (int tx = 0; tx < ix.levels[0].tiles_x && got < 6; ++tx)
      if (pyr->GetTile(0, tx, ty)) ++got;
  ASSERT_EQ(got, 6);
  TileCacheStats s = pyr->cache_stats();
  EXPECT_EQ(s.loads, 6u);
  EXPECT_EQ(s.evictions, 3u);
  EXPECT_LE(s.resident_bytes, c.host_budget_bytes);
  EXPECT_EQ(s.resident_tiles, 3u);
  // The most recent tile is a hit; the first one was evicted and loads again.
  pyr->GetTile(0, 0, 0);
  EXPECT_EQ(pyr->cache_stats().loads, 7u);
}

TEST(TilePyramidTest, MaxMipsBoundTheBilinearSurface) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-50, 50);
  Tile t;
  t.size = 16;
  t.heights.resize(17 * 17);
  for (float& h : t.heights) h = u(rng);
  t.heights[5 * 17 + 7] = std::nanf("");
  t.BuildMaxMips();
  ASSERT_EQ(t.max_mips.size(), 5u);
  for (int m = 0; m < 5; ++m) {
    const int cells = 16 >> m, b = 1 << m;
    for (int bj = 0; bj < cells; ++bj) {
      for (int bi = 0; bi < cells; ++bi) {
        float truth = -INFINITY;
        for (int j = bj * b; j <= (bj + 1) * b; ++j)
          for (int i = bi * b; i <= (bi + 1) * b; ++i) {
            const float h = t.heights[j * 17 + i];
            truth = std::isnan(h) ? INFINITY : std::max(truth, h);
          }
        EXPECT_EQ(t.max_mips[m][bj * cells + bi], truth)
            << "mip " << m << " block " << bi << "," << bj;
      }
    }
  }
}

TEST(TilePyramidTest, BadInput) {
  TwoSources src;
  const std::string dir = src.dir;
  TilePyramidBuildOptions o;
  o.dem_paths = {src.fine};
  o.tile_size = 100;
  EXPECT_THROW(BuildTilePyramid(o, dir + "/a"), InvalidArgument);
  o.tile_size = 64;
  o.dem_paths = {dir + "/missing.tif"};
  EXPECT_THROW(BuildTilePyramid(o, dir + "/a"), IoError);
  // Different CRSs without overlap: UTM 32N near Cologne vs UTM 10N (Mt St Helens).
  PostGrid g = CentredGrid(100, 10);
  Image<float> flat = testing::SampleHeights(g, [](double, double) { return 1.0; });
  testing::WriteDemTiff(dir + "/far.tif", g, flat, 32610, 560000, 5120000);
  o.dem_paths = {src.fine, dir + "/far.tif"};
  try {
    BuildTilePyramid(o, dir + "/b");
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("far.tif"), std::string::npos) << e.what();
  }
  // Nodata everywhere.
  Image<float> none(g.width, g.height, 1, std::nanf(""));
  testing::WriteDemTiff(dir + "/none.tif", g, none, 32632, 500000, 5700000);
  o.dem_paths = {dir + "/none.tif"};
  EXPECT_THROW(BuildTilePyramid(o, dir + "/c"), InvalidArgument);
  // A memory budget smaller than one tile.
  o.dem_paths = {src.fine};
  BuildTilePyramid(o, dir + "/d");
  TileCacheOptions tiny;
  tiny.host_budget_bytes = 1000;
  EXPECT_THROW(TilePyramid::Open(dir + "/d", tiny), InvalidArgument);
  // A damaged index names the field.
  std::filesystem::create_directories(dir + "/e");
  {
    FILE* f = std::fopen((dir + "/e/index.json").c_str(), "w");
    std::fputs("{\"format_version\": 1}", f);
    std::fclose(f);
  }
  try {
    TilePyramid::Open(dir + "/e");
    ADD_FAILURE() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("crs_wkt"), std::string::npos) << e.what();
  }
}

TEST(TilePyramidTest, GeographicSourceGoesToLocalAzimuthalEquidistantFrame) {
  if (testing::DataDir().empty())
    GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data";
  const std::string lbl = testing::DataDir() + "/lro-lola-ldem4-moon/LDEM_4.LBL";
  TilePyramidBuildOptions o;
  o.dem_paths = {lbl};
  o.has_origin = true;
  // In the source's simple cylindrical CRS (metres on the 1737.4 km sphere, longitude origin 180):
  // 170 W, 20 N.
  o.origin_e = 10.0 * M_PI / 180 * 1737400;
  o.origin_n = 20.0 * M_PI / 180 * 1737400;
  o.resolution_m = 30000;
  o.tile_size = 64;
  const std::string out = testing::TempDir() + "/moon";
  PyramidIndex ix = BuildTilePyramid(o, out);
  EXPECT_EQ(ix.origin_e, 0);
  EXPECT_NE(ix.crs_wkt.find("Azimuthal"), std::string::npos);
  auto pyr = TilePyramid::Open(out);
  const double h = pyr->HeightAt(0, 0);  // post (0, 0) of level 0: no interpolation
  // Oracle: GDAL's own warper, set up independently of the build's tiling: one 30 km pixel
  // centred on the origin in the pyramid's CRS, the resampling the build documents for posts
  // more than 1.5 times coarser than the source ("average": 30 km posts over 7.6 km pixels),
  // the exact transformer (-et 0) instead of the build's approximate one, and the LBL's scale
  // (0.5 m per DN) with its offset (the 1737.4 km radius) read as heights above the sphere.
  GDALAllRegister();
  GDALDataset* src = GDALDataset::Open(lbl.c_str(), GDAL_OF_RASTER);
  ASSERT_NE(src, nullptr);
  int has_scale = 0;
  double scale = src->GetRasterBand(1)->GetScale(&has_scale);
  if (!has_scale) scale = 1;
  EXPECT_NEAR(src->GetRasterBand(1)->GetOffset(), 1737400, 1e-6);
  std::unique_ptr<GDALDataset, void (*)(GDALDataset*)> dst(
      GetGDALDriverManager()->GetDriverByName("MEM")->Create("", 1, 1, 1, GDT_Float32, nullptr),
      [](GDALDataset* d) { GDALClose(d); });
  const double s = o.resolution_m;
  double gt[6] = {-s / 2, s, 0, s / 2, 0, -s};
  dst->SetGeoTransform(gt);
  dst->SetProjection(ix.crs_wkt.c_str());
  dst->GetRasterBand(1)->SetNoDataValue(std::nan(""));
  const char* argv[] = {"-r",  "average",           "-et", "0",    "-dstnodata", "nan",
                        "-wo", "INIT_DEST=NO_DATA", "-q",  nullptr};
  GDALWarpAppOptions* wo = GDALWarpAppOptionsNew(const_cast<char**>(argv), nullptr);
  GDALDatasetH src_h = GDALDataset::ToHandle(src);
  int usage_error = 0;
  ASSERT_NE(GDALWarp(nullptr, GDALDataset::ToHandle(dst.get()), 1, &src_h, wo, &usage_error),
            nullptr);
  GDALWarpAppOptionsFree(wo);
  GDALClose(src);
  float dn = NAN;
  ASSERT_EQ(
      dst->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, 1, 1, &dn, 1, 1, GDT_Float32, 0, 0, nullptr),
      CE_None);
  const double expected = dn * scale;
  ASSERT_TRUE(std::isfinite(expected));
  // Both are one float32 average of the same pixels scaled by 0.5 (exact) and stored as float32:
  // a few roundings of relative size 2^-24 apart.
  EXPECT_NEAR(h, expected, 1e-6 * std::abs(expected))
      << "GDAL average of the source pixels: " << expected << " m";
}

}  // namespace
}  // namespace terranav::terrain
