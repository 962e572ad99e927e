// Real elevation models through GDAL (../shared/data): values at the site origin equal the DEM's
// own pixel, heights in the known range of each place; bad files give IoError naming the path.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <fstream>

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
  double x = gt[0] + (col + 0.5) * gt[1] + (row + 0.5) * gt[2], y = gt[3] + (col + 0.5) * gt[4] + (row + 0.5) * gt[5];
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

struct Case {
  const char* file;
  int col, row;        // origin pixel
  double extent_m;
  double lo_m, hi_m;   // known range of heights over the site
  double radius_offset_m = 0;
};

TEST(DemRealData, ResamplesEachFormatIntoTheSiteFrame) {
  TN_REQUIRE_DATA_DIR();
  const std::string dir = testing::DataDir();
  const Case cases[] = {
      {"geotiff-test-data-dems/vestfold.tif", 190, 610, 4000, -50, 600},          // polar stereographic
      {"geotiff-test-data-dems/LisbonElevation.tif", 270, 210, 3000, -20, 300},   // EPSG:4326
      {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 160, 230, 4000, 600, 2600},  // USGS DEM, NAD27 UTM
      {"lro-lola-ldem4-moon/LDEM_4.LBL", 720, 360, 200000, -10000, 11000, 1737400},      // PDS3, Moon
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.file);
    const std::string path = dir + "/" + c.file;
    const PixelTruth p = Pixel(path, c.col, c.row);
    DemLoadOptions o;
    o.origin_lon_deg = p.lon;
    o.origin_lat_deg = p.lat;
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
    EXPECT_GE(lo, c.lo_m);
    EXPECT_LE(hi, c.hi_m);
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
  o.origin_lon_deg = -122.19;
  o.origin_lat_deg = 46.20;
  const Terrain t = LoadDem(testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", o);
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
  const Pix pixels[] = {
      {"lro-lola-ldem4-moon/LDEM_4.LBL", 720, 360, 1737400}, {"lro-lola-ldem4-moon/LDEM_4.LBL", 97, 211, 1737400},
      {"lro-lola-ldem4-moon/LDEM_4.LBL", 1301, 577, 1737400}, {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 160, 230, 0},
      {"usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem", 101, 317, 0}};
  std::string opened;
  std::shared_ptr<terrain::TilePyramid> pyramid;
  Image<float> level;
  for (const Pix& px : pixels) {
    SCOPED_TRACE(std::string(px.file) + " pixel " + std::to_string(px.col) + "," + std::to_string(px.row));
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
    o.origin_lon_deg = p.lon;
    o.origin_lat_deg = p.lat;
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
  const terrain::DemReader r(testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem");
  try {
    r.ReadHeights(300, 0, 100, 1);
    ADD_FAILURE() << "no exception";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("SainteHelens.dem: window 100x1 at pixel (300, 0)"), std::string::npos)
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
    EXPECT_NE(std::string(e.what()).find("coordinate reference system"), std::string::npos) << e.what();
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
