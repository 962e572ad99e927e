// Real elevation models through GDAL (../shared/data): values at the site origin equal the DEM's
// own pixel, every height within the range of the source pixels under the site; bad files give
// IoError naming the path.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <utility>
#include <vector>

#include "terranav/core/error.h"
#include "terranav/sim/terrain.h"
#include "terranav/terrain/dem_reader.h"
#include "terranav/terrain/tile_pyramid.h"
#include "testing/data.h"

namespace terranav::sim {
namespace {

// Geographic position of the centre of pixel (col, row) and its value, read with GDAL directly.
struct PixelTruth {
  double lon, lat, value;
};
PixelTruth Pixel(const std::string& path, int col, int row) {
  GDALAllRegister();
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  EXPECT_NE(ds, nullptr);
  double gt[6];
  ds->GetGeoTransform(gt);
  double x = gt[0] + (col + 0.5) * gt[1] + (row + 0.5) * gt[2],
         y = gt[3] + (col + 0.5) * gt[4] + (row + 0.5) * gt[5];
  OGRSpatialReference src(*ds->GetSpatialRef()), geog;
  geog.CopyGeogCSFrom(&src);
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRCoordinateTransformation* ct = OGRCreateCoordinateTransformation(&src, &geog);
  ct->Transform(1, &x, &y);
  OGRCoordinateTransformation::DestroyCT(ct);
  double v = 0;
  GDALRasterBand* b = ds->GetRasterBand(1);
  EXPECT_EQ(b->RasterIO(GF_Read, col, row, 1, 1, &v, 1, 1, GDT_Float64, 0, 0), CE_None);
  int has = 0;
  const double scale = b->GetScale(&has);
  const double offset = b->GetOffset(&has);
  GDALClose(ds);
  return {x, y, v * scale + offset};
}

// Lowest and highest height (scale and offset applied) of the source pixels that bilinear
// resampling can reach from a square site of side `extent_m` plus one `margin_m` all round, in
// the azimuthal equidistant frame of the DEM's datum centred on (lon, lat): the pixels whose
// centres lie within one pixel of the site's footprint in the source grid.
std::pair<double, double> SourceRange(const std::string& path, double lon, double lat,
                                      double extent_m, double margin_m) {
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen(path.c_str(), GA_ReadOnly));
  EXPECT_NE(ds, nullptr);
  double gt[6], inv[6];
  ds->GetGeoTransform(gt);
  EXPECT_TRUE(GDALInvGeoTransform(gt, inv));
  OGRSpatialReference src(*ds->GetSpatialRef()), local;
  local.CopyGeogCSFrom(&src);
  local.SetAE(lat, lon, 0, 0);
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  local.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> ct(OGRCreateCoordinateTransformation(&local, &src));
  EXPECT_NE(ct, nullptr);
  double c0 = 1e300, c1 = -1e300, r0 = 1e300, r1 = -1e300;
  const double half = extent_m / 2 + margin_m;
  for (int j = 0; j <= 60; ++j) {
    for (int i = 0; i <= 60; ++i) {
      double x = -half + 2 * half * i / 60, y = -half + 2 * half * j / 60;
      EXPECT_TRUE(ct->Transform(1, &x, &y));
      const double col = inv[0] + inv[1] * x + inv[2] * y, row = inv[3] + inv[4] * x + inv[5] * y;
      c0 = std::min(c0, col);
      c1 = std::max(c1, col);
      r0 = std::min(r0, row);
      r1 = std::max(r1, row);
    }
  }
  // Pixel k's centre is at k + 0.5: bilinear at c uses the pixels floor(c - 0.5) and the next.
  const int i0 = std::max(0, static_cast<int>(std::floor(c0 - 0.5)) - 1);
  const int i1 = std::min(ds->GetRasterXSize() - 1, static_cast<int>(std::floor(c1 - 0.5)) + 2);
  const int j0 = std::max(0, static_cast<int>(std::floor(r0 - 0.5)) - 1);
  const int j1 = std::min(ds->GetRasterYSize() - 1, static_cast<int>(std::floor(r1 - 0.5)) + 2);
  const int w = i1 - i0 + 1, h = j1 - j0 + 1;
  std::vector<double> v(static_cast<size_t>(w) * h);
  GDALRasterBand* b = ds->GetRasterBand(1);
  EXPECT_EQ(b->RasterIO(GF_Read, i0, j0, w, h, v.data(), w, h, GDT_Float64, 0, 0, nullptr),
            CE_None);
  int has = 0;
  double scale = b->GetScale(&has);
  if (!has) scale = 1;
  double offset = b->GetOffset(&has);
  if (!has) offset = 0;
  const double nodata = b->GetNoDataValue(&has);
  double lo = 1e300, hi = -1e300;
  for (double d : v) {
    if (has && (d == nodata || std::abs(d) > 1e30)) continue;
    lo = std::min(lo, d * scale + offset);
    hi = std::max(hi, d * scale + offset);
  }
  GDALClose(ds);
  return {lo, hi};
}

struct Case {
  const char* file;
  int col, row;  // origin pixel
  double extent_m;
  double radius_offset_m = 0;
};

TEST(DemRealData, ResamplesEachFormatIntoTheSiteFrame) {
  TN_REQUIRE_DATA_DIR();
  const std::string dir = testing::DataDir();
  const Case cases[] = {
      {"geotiff-test-data-dems/vestfold.tif", 190, 610, 4000},             // polar stereographic
      {"geotiff-test-data-dems/LisbonElevation.tif", 270, 210, 3000},      // EPSG:4326
      {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 160, 230, 4000},  // USGS DEM, NAD27 UTM
      {"lro-lola-ldem4-moon/LDEM_4.LBL", 720, 360, 200000, 1737400},       // PDS3, Moon
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string path = dir + "/" + c.file;
    const PixelTruth p = Pixel(path, c.col, c.row);
    DemLoadOptions o;
    o.origin_lon_rad = p.lon * M_PI / 180.0;
    o.origin_lat_rad = p.lat * M_PI / 180.0;
    o.extent_m = c.extent_m;
    o.posting_m = c.extent_m / 150;
    const Terrain t = LoadDem(path, o);
    ASSERT_GE(t.width(), 100);
    // The origin post sits on the centre of the origin pixel: bilinear weights are (1, 0).
    const double expected = p.value - c.radius_offset_m;  // LDEM stores radii
    EXPECT_NEAR(t.HeightAt(0, 0), expected, 1e-3 * std::max(1.0, std::abs(expected)));
    float lo = 1e30f, hi = -1e30f;
    for (int y = 0; y < t.height(); ++y) {
      for (int x = 0; x < t.width(); ++x) {
        lo = std::min(lo, t.height_m(x, y));
        hi = std::max(hi, t.height_m(x, y));
      }
    }
    // Bilinear resampling makes every post a convex combination of four source pixels: the site's
    // heights lie within those of the pixels under it (float32 storage: 1e-6 relative).
    const auto [raw_lo, raw_hi] = SourceRange(path, p.lon, p.lat, c.extent_m, o.posting_m);
    const double src_lo = raw_lo - c.radius_offset_m, src_hi = raw_hi - c.radius_offset_m;
    const double tol = 1e-6 * std::max({1.0, std::abs(src_lo), std::abs(src_hi)});
    std::printf(
        "[ measured ] %s: site heights %.2f..%.2f m, source pixels under the site %.2f..%.2f m\n",
        c.file, lo, hi, src_lo, src_hi);
    EXPECT_GE(lo, src_lo - tol);
    EXPECT_LE(hi, src_hi + tol);
    EXPECT_GT(hi - lo, 1.0) << "a real landscape has relief";
    EXPECT_FALSE(t.crs_wkt.empty());
  }
}

TEST(DemRealData, StHelensSummitHeight) {
  TN_REQUIRE_DATA_DIR();
  // Mount St. Helens after 1980: the highest point of the crater rim is 2549 m (USGS).
  DemLoadOptions o;
  o.extent_m = 6000;
  o.posting_m = 30;
  o.origin_lon_rad = -122.19 * M_PI / 180.0;
  o.origin_lat_rad = 46.20 * M_PI / 180.0;
  const Terrain t =
      LoadDem(testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", o);
  float hi = -1e30f;
  for (int y = 0; y < t.height(); ++y) {
    for (int x = 0; x < t.width(); ++x) hi = std::max(hi, t.height_m(x, y));
  }
  EXPECT_NEAR(hi, 2549, 60);
}

// The simulator (LoadDem) and the tile pyramid (TilePyramid::FromDem) read DEMs through the one
// reader (terrain/dem_reader.h): at a pixel centre both give the same height, bit for bit, and
// for the Moon's LDEM (values are radii) both apply the body-radius rule: DN * 0.5 m.
TEST(DemRealData, SimulatorAndPyramidReadIdenticalHeights) {
  TN_REQUIRE_DATA_DIR();
  const std::string dir = testing::DataDir();
  struct Pix {
    const char* file;
    int col, row;
    double radius_offset_m;
  };
  const Pix pixels[] = {{"lro-lola-ldem4-moon/LDEM_4.LBL", 720, 360, 1737400},
                        {"lro-lola-ldem4-moon/LDEM_4.LBL", 97, 211, 1737400},
                        {"lro-lola-ldem4-moon/LDEM_4.LBL", 1301, 577, 1737400},
                        {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 160, 230, 0},
                        {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 101, 317, 0}};
  std::string opened;
  std::shared_ptr<terrain::TilePyramid> pyramid;
  Image<float> level;
  for (const Pix& px : pixels) {
    SCOPED_TRACE(std::string(px.file) + " pixel " + std::to_string(px.col) + "," +
                 std::to_string(px.row));
    const std::string path = dir + "/" + px.file;
    if (opened != path) {
      pyramid = terrain::TilePyramid::FromDem(path);
      level = pyramid->ReadLevel(0);
      opened = path;
    }
    const terrain::DemReader reader(path);
    ASSERT_EQ(level.width(), reader.info().width);
    const float from_pyramid = level(px.col, px.row);
    // The site origin on the pixel centre; a 3x3 grid whose centre post is the origin.
    const PixelTruth p = Pixel(path, px.col, px.row);
    DemLoadOptions o;
    o.origin_lon_rad = p.lon * M_PI / 180.0;
    o.origin_lat_rad = p.lat * M_PI / 180.0;
    o.posting_m = std::abs(reader.info().geotransform[1]);
    o.extent_m = 2 * o.posting_m;
    const Terrain t = LoadDem(path, o);
    ASSERT_EQ(t.width(), 3);
    EXPECT_EQ(t.height_m(1, 1), from_pyramid);
    EXPECT_EQ(static_cast<float>(reader.ReadHeights(px.col, px.row, 1, 1)(0, 0)), from_pyramid);
    EXPECT_EQ(from_pyramid, static_cast<float>(p.value - px.radius_offset_m));
    EXPECT_EQ(reader.info().offset_m, reader.info().band_offset_m - px.radius_offset_m);
  }
}

TEST(DemRealData, ReaderErrorsNameTheFile) {
  TN_REQUIRE_DATA_DIR();
  const std::string missing = testing::TempDir() + "/no_such_dem.tif";
  try {
    terrain::DemReader r(missing);
    ADD_FAILURE() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const terrain::DemReader r(testing::DataDir() +
                             "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem");
  try {
    r.ReadHeights(300, 0, 100, 1);
    ADD_FAILURE() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("SainteHelens.dem: window 100x1 at pixel (300, 0)"),
              std::string::npos)
        << e.what();
  }
}

TEST(DemRealData, BadFilesFailClearly) {
  TN_REQUIRE_DATA_DIR();
  const std::string dir = testing::DataDir();
  // A PNG tile without any georeferencing: no CRS.
  try {
    LoadDem(dir + "/mmgis-gale-hirise-dem-tiles/Gale_HiRISE_DEM/16/57775/31917.png");
    ADD_FAILURE() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("coordinate reference system"), std::string::npos)
        << e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception: " << e.what();
  }
  // Not an elevation model at all.
  const std::string text = testing::TempDir() + "/notes.txt";
  std::ofstream(text) << "not a raster\n";
  try {
    LoadDem(text);
    ADD_FAILURE() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
  // A site grid larger than the data.
  DemLoadOptions o;
  o.extent_m = 1e6;
  EXPECT_THROW(LoadDem(dir + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", o), IoError);
}

}  // namespace
}  // namespace terranav::sim
