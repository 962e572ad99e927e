// The site DEM's grid and GeoTIFF (terranav/terrain/site_dem.h): FromBounds' rounding and limit,
// a bit-exact round trip of the four bands, what gdalinfo and gdaldem (independent readers) see,
// terranav plan's reader on the same file, one-band DEMs, and files the reader must refuse.
#include "terranav/terrain/site_dem.h"

#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "terrain/synthetic_dem.h"
#include "terranav/core/error.h"
#include "terranav/plan/cost_map.h"
#include "terranav/terrain/dem_reader.h"
#include "testing/data.h"
#include "testing/expect.h"

namespace terranav::terrain {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// The site frame of a simulated dataset: azimuthal equidistant on a Mars-sized sphere.
std::string SiteAeWkt() {
  OGRSpatialReference srs;
  srs.SetGeogCS("Sphere", "Datum", "Sphere", 3389500, 0.0);
  srs.SetAE(0, 0, 0, 0);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string out = wkt;
  CPLFree(wkt);
  return out;
}

// 13 x 9 cells (neither a tile nor a power of two), a sloping surface with an UNSEEN hole and
// an UNSEEN border column; sigmas grow with range, counts 1-3, pairs 0-7.
SiteDem TestDem(const std::string& crs_wkt) {
  DemGrid g;
  g.x0_m = -0.24;
  g.y0_m = 0.16;
  g.posting_m = 0.04;
  g.width = 13;
  g.height = 9;
  SiteDem d = SiteDem::Empty(g, crs_wkt);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0, 1);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const bool hole = (x >= 4 && x <= 6 && y >= 3 && y <= 4) || x == 12;
      if (hole) continue;
      d.height_m(x, y) = static_cast<float>(0.1 * g.X(x) - 0.2 * g.Y(y)) + 1e-3f * u(rng);
      d.sigma_m(x, y) = 1e-3f + 1e-2f * u(rng);
      d.count(x, y) = static_cast<float>(1 + (x + y) % 3);
      d.pair(x, y) = static_cast<float>((3 * x + y) % 8);
    }
  }
  return d;
}

// Bit patterns equal (NaN included), with the first difference named.
void ExpectBandBitsEqual(const Image<float>& a, const Image<float>& b, const char* band) {
  ASSERT_EQ(a.width(), b.width()) << band;
  ASSERT_EQ(a.height(), b.height()) << band;
  int diffs = 0;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      if (std::bit_cast<uint32_t>(a(x, y)) != std::bit_cast<uint32_t>(b(x, y))) {
        if (diffs == 0)
          ADD_FAILURE() << band << ": first difference at (" << x << ", " << y << "): " << a(x, y)
                        << " vs " << b(x, y);
        ++diffs;
      }
    }
  }
  EXPECT_EQ(diffs, 0) << band;
}

std::string Tmp(const std::string& name) { return testing::TempDir() + "/" + name; }

std::string ShellQuote(const std::string& s) { return "'" + s + "'"; }

#ifdef TERRANAV_GDALINFO
// gdalinfo -json's document. Its stderr is sent away (RunCommand merges it): for an engineering
// CRS, gdalinfo 3.6's -json prints PROJ's "CRS has no geodetic CRS" while it looks for a
// longitude-latitude extent, which such a frame does not have (plain gdalinfo prints nothing).
nlohmann::json GdalinfoJson(const std::string& path) {
  const testing::CommandResult run = testing::RunCommand(
      "(" + std::string(TERRANAV_GDALINFO) + " -json " + ShellQuote(path) + " 2>/dev/null)");
  EXPECT_EQ(run.code, 0) << run.out;
  const nlohmann::json j = nlohmann::json::parse(run.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << run.out.substr(0, 400);
  return j.is_discarded() ? nlohmann::json::object() : j;
}
#endif

TEST(DemGridTest, FromBoundsCoversTheBoundsWithWholeCellsOnTheLattice) {
  struct Case {
    double xmin, ymin, xmax, ymax, posting;
  };
  for (const Case& c : {Case{-8, -8, 8, 8, 0.02}, Case{-0.95, -0.31, 0.93, 0.47, 0.1},
                        Case{0.013, 2.2, 0.017, 2.21, 0.05}, Case{-3.7, 1.05, 12.9, 19.99, 0.3}}) {
    const DemGrid g = DemGrid::FromBounds(c.xmin, c.ymin, c.xmax, c.ymax, c.posting, 1 << 24);
    SCOPED_TRACE(::testing::Message() << c.xmin << "," << c.ymin << "," << c.xmax << "," << c.ymax
                                      << " @ " << c.posting);
    EXPECT_EQ(g.posting_m, c.posting);
    const double eps = 1e-9 * c.posting * 1e3;
    // Covers: the first and last cell centres lie at or beyond the bounds...
    EXPECT_LE(g.X(0), c.xmin + eps);
    EXPECT_GE(g.X(g.width - 1), c.xmax - eps);
    EXPECT_GE(g.Y(0), c.ymax - eps);
    EXPECT_LE(g.Y(g.height - 1), c.ymin + eps);
    // ... by less than a whole cell (rounded outwards to the next cell, no further).
    EXPECT_GT(g.X(0), c.xmin - c.posting + eps);
    EXPECT_LT(g.X(g.width - 1), c.xmax + c.posting - eps);
    EXPECT_LT(g.Y(0), c.ymax + c.posting - eps);
    EXPECT_GT(g.Y(g.height - 1), c.ymin - c.posting + eps);
    // Cell centres on multiples of the posting.
    EXPECT_NEAR(g.x0_m / c.posting, std::round(g.x0_m / c.posting), 1e-9);
    EXPECT_NEAR(g.y0_m / c.posting, std::round(g.y0_m / c.posting), 1e-9);
    EXPECT_NO_THROW(g.Validate());
  }
  // Bounds on the lattice are cell centres themselves: 16 m at 2 cm is 801 cells, not 802 or 803.
  const DemGrid g = DemGrid::FromBounds(-8, -8, 8, 8, 0.02, 1 << 24);
  EXPECT_EQ(g.width, static_cast<int>(std::lround(16 / 0.02)) + 1);
  EXPECT_EQ(g.height, g.width);
  EXPECT_NEAR(g.x0_m, -8, 1e-12);
  EXPECT_NEAR(g.y0_m, 8, 1e-12);
}

TEST(DemGridTest, FromBoundsRefusesBadPostingsBoundsAndTooManyCells) {
  auto message = [](auto f) {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no exception");
  };
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, 1, 1, 0, 100); }), "posting_m=0");
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, 1, 1, -0.1, 100); }), "posting_m=-0.1");
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, 1, 1, NAN, 100); }), "posting_m=nan");
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(1, 0, 1, 1, 0.1, 100); }), "empty");
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 2, 1, 1, 0.1, 100); }), "empty");
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, INFINITY, 1, 0.1, 100); }),
                  "must be finite");
  // A billion cells (the bad input): refused by count, before anything is allocated.
  const std::string big = message([] { DemGrid::FromBounds(-1e3, -1e3, 1e3, 1e3, 0.05, 1e8); });
  EXPECT_CONTAINS(big, "40001x40001");
  EXPECT_CONTAINS(big, "more than the limit of 100000000");
  // Exactly at the limit passes; one cell fewer allowed refuses.
  const DemGrid g = DemGrid::FromBounds(0, 0, 0.9, 0.4, 0.1, 10 * 5);
  EXPECT_EQ(g.cells(), 50);
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, 0.9, 0.4, 0.1, 49); }), "limit of 49");
  // A side beyond int range never wraps around into a small grid.
  EXPECT_CONTAINS(message([] { DemGrid::FromBounds(0, 0, 1e9, 1e-3, 1e-3, 1ll << 62); }),
                  "more than the limit");
}

TEST(DemGridTest, ValidateNamesTheField) {
  DemGrid g;
  g.width = 0;
  g.height = 3;
  try {
    g.Validate("dem.grid");
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_CONTAINS(e.what(), "dem.grid.width=0");
  }
}

TEST(SiteDemTest, EmptyHasUnseenBands) {
  const SiteDem d = SiteDem::Empty(DemGrid::FromBounds(0, 0, 1, 1, 0.5, 100));
  EXPECT_EQ(d.height_m.width(), 3);
  EXPECT_EQ(d.seen_cells(), 0);
  for (int y = 0; y < 3; ++y) {
    for (int x = 0; x < 3; ++x) {
      EXPECT_TRUE(std::isnan(d.height_m(x, y)) && std::isnan(d.sigma_m(x, y)));
      EXPECT_EQ(d.count(x, y), 0);
      EXPECT_EQ(d.pair(x, y), -1);
    }
  }
  EXPECT_EQ(TestDem("").seen_cells(), 13 * 9 - 9 - 6);
}

TEST(SiteDemGeoTiffTest, RoundTripIsBitExactInBothFrames) {
  for (const std::string& wkt : {std::string(), SiteAeWkt()}) {
    const SiteDem d = TestDem(wkt);
    const std::string path = Tmp(wkt.empty() ? "rt_local.tif" : "rt_ae.tif");
    WriteSiteDemGeoTiff(path, d);
    const SiteDem r = ReadSiteDemGeoTiff(path);
    EXPECT_EQ(r.grid.width, d.grid.width);
    EXPECT_EQ(r.grid.height, d.grid.height);
    // The geotransform holds x0 - p/2 and p: both back to within an ulp of the sums.
    EXPECT_NEAR(r.grid.x0_m, d.grid.x0_m, 1e-15);
    EXPECT_NEAR(r.grid.y0_m, d.grid.y0_m, 1e-15);
    EXPECT_EQ(r.grid.posting_m, d.grid.posting_m);
    ExpectBandBitsEqual(d.height_m, r.height_m, "height");
    ExpectBandBitsEqual(d.sigma_m, r.sigma_m, "sigma");
    ExpectBandBitsEqual(d.count, r.count, "count");
    ExpectBandBitsEqual(d.pair, r.pair, "pair");
    EXPECT_EQ(r.seen_cells(), d.seen_cells());
    if (wkt.empty()) {
      EXPECT_TRUE(r.crs_wkt.empty()) << r.crs_wkt;
    } else {
      OGRSpatialReference a, b;
      ASSERT_EQ(a.importFromWkt(wkt.c_str()), OGRERR_NONE);
      ASSERT_EQ(b.importFromWkt(r.crs_wkt.c_str()), OGRERR_NONE) << r.crs_wkt;
      EXPECT_TRUE(a.IsSame(&b)) << r.crs_wkt;
    }
  }
}

#ifdef TERRANAV_GDALINFO
TEST(SiteDemGeoTiffTest, GdalinfoSeesTheGeoreferenceBandsAndNodata) {
  const SiteDem d = TestDem(SiteAeWkt());
  const std::string path = Tmp("gdalinfo.tif");
  WriteSiteDemGeoTiff(path, d);
  const nlohmann::json j = GdalinfoJson(path);
  ASSERT_TRUE(j.contains("geoTransform")) << j.dump();
  const auto& gt = j.at("geoTransform");
  ASSERT_EQ(gt.size(), 6u);
  const double p = d.grid.posting_m;
  EXPECT_NEAR(gt[0].get<double>(), d.grid.x0_m - p / 2, 1e-12);
  EXPECT_EQ(gt[1].get<double>(), p);
  EXPECT_EQ(gt[2].get<double>(), 0);
  EXPECT_NEAR(gt[3].get<double>(), d.grid.y0_m + p / 2, 1e-12);
  EXPECT_EQ(gt[4].get<double>(), 0);
  EXPECT_EQ(gt[5].get<double>(), -p);
  EXPECT_EQ(j.at("size")[0].get<int>(), d.grid.width);
  EXPECT_EQ(j.at("size")[1].get<int>(), d.grid.height);
  OGRSpatialReference want, got;
  want.importFromWkt(SiteAeWkt().c_str());
  ASSERT_EQ(got.importFromWkt(j.at("coordinateSystem").at("wkt").get<std::string>().c_str()),
            OGRERR_NONE);
  EXPECT_TRUE(want.IsSame(&got));
  EXPECT_EQ(j.at("metadata").at("IMAGE_STRUCTURE").at("COMPRESSION").get<std::string>(), "LZW");
  const auto& bands = j.at("bands");
  ASSERT_EQ(bands.size(), 4u);
  const char* names[4] = {"height", "sigma", "count", "pair"};
  for (int b = 0; b < 4; ++b) {
    SCOPED_TRACE(names[b]);
    EXPECT_EQ(bands[b].at("description").get<std::string>(), names[b]);
    EXPECT_EQ(bands[b].at("type").get<std::string>(), "Float32");
    EXPECT_EQ(bands[b].at("noDataValue").get<std::string>(), "NaN");  // gdalinfo's spelling
    // Tiled: square blocks (GDAL's 256 x 256), not strips of whole rows.
    EXPECT_EQ(bands[b].at("block")[0].get<int>(), bands[b].at("block")[1].get<int>());
  }
  // The local frame (no crs_wkt) is an engineering CRS in metres.
  WriteSiteDemGeoTiff(path, TestDem(""));
  const std::string local_wkt =
      GdalinfoJson(path).at("coordinateSystem").at("wkt").get<std::string>();
  EXPECT_CONTAINS(local_wkt, "ENGCRS");
  EXPECT_CONTAINS(local_wkt, "metre");
}
#endif

#ifdef TERRANAV_GDALDEM
TEST(SiteDemGeoTiffTest, GdaldemHillshadeOpensIt) {
  const std::string path = Tmp("gdaldem_in.tif"), out = Tmp("gdaldem_out.tif");
  WriteSiteDemGeoTiff(path, TestDem(""));
  const testing::CommandResult run = testing::RunCommand(
      std::string(TERRANAV_GDALDEM) + " hillshade -q " + ShellQuote(path) + " " + ShellQuote(out));
  ASSERT_EQ(run.code, 0) << run.out;
  InitGdal();
  std::unique_ptr<GDALDataset> ds(
      GDALDataset::Open(out.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY));
  ASSERT_NE(ds, nullptr);
  EXPECT_EQ(ds->GetRasterXSize(), 13);
  EXPECT_EQ(ds->GetRasterYSize(), 9);
}
#endif

TEST(SiteDemGeoTiffTest, PlanReadsHeightsAndTheSigmaBand) {
  for (const std::string& wkt : {std::string(), SiteAeWkt()}) {
    const SiteDem d = TestDem(wkt);
    const std::string path = Tmp("plan.tif");
    WriteSiteDemGeoTiff(path, d);
    const plan::ElevationGrid g = plan::ReadElevationGrid(path);
    ASSERT_EQ(g.width(), d.grid.width);
    ASSERT_EQ(g.height(), d.grid.height);
    EXPECT_NEAR(g.x0_m, d.grid.x0_m, 1e-15);
    EXPECT_NEAR(g.y0_m, d.grid.y0_m, 1e-15);
    EXPECT_EQ(g.posting_m, d.grid.posting_m);
    ASSERT_FALSE(g.sigma_m.empty()) << "plan did not find the sigma band";
    for (int y = 0; y < d.grid.height; ++y) {
      for (int x = 0; x < d.grid.width; ++x) {
        if (std::isnan(d.height_m(x, y))) {
          EXPECT_TRUE(std::isnan(g.height_m(x, y)));
          EXPECT_TRUE(std::isnan(g.sigma_m(x, y)));
        } else {
          EXPECT_EQ(g.height_m(x, y), static_cast<double>(d.height_m(x, y)));
          EXPECT_EQ(g.sigma_m(x, y), static_cast<double>(d.sigma_m(x, y)));
        }
      }
    }
  }
}

TEST(SiteDemGeoTiffTest, ReadsAOneBandDemAsHeights) {
  testing::PostGrid pg;
  pg.x_min = 500000;
  pg.y_max = 4100000;
  pg.spacing = 1;
  pg.width = 6;
  pg.height = 5;
  Image<float> h = testing::SampleHeights(
      pg, [](double x, double y) { return 0.01 * (x - 500000) + 0.02 * (4100000 - y) + 100; });
  h(2, 3) = kNaN;
  const std::string path = Tmp("one_band.tif");
  testing::WriteDemTiff(path, pg, h, 32633);  // UTM 33N: projected, metres
  const SiteDem d = ReadSiteDemGeoTiff(path);
  EXPECT_EQ(d.grid.x0_m, pg.x_min);
  EXPECT_EQ(d.grid.y0_m, pg.y_max);
  EXPECT_EQ(d.grid.posting_m, 1);
  EXPECT_FALSE(d.crs_wkt.empty());
  EXPECT_EQ(d.seen_cells(), 6 * 5 - 1);
  for (int y = 0; y < pg.height; ++y) {
    for (int x = 0; x < pg.width; ++x) {
      const bool seen = !(x == 2 && y == 3);
      EXPECT_EQ(std::isfinite(d.height_m(x, y)), seen);
      if (seen) {
        EXPECT_EQ(d.height_m(x, y), h(x, y));
      }
      EXPECT_TRUE(std::isnan(d.sigma_m(x, y)));
      EXPECT_EQ(d.count(x, y), seen ? 1 : 0);
      EXPECT_EQ(d.pair(x, y), -1);
    }
  }
}

// A raster written by GDAL directly, with the given bands' type, names and georeference.
struct RawFile {
  int bands = 4;
  GDALDataType type = GDT_Float32;
  std::vector<std::string> names{"height", "sigma", "count", "pair"};
  std::array<double, 6> gt{0, 0.1, 0, 1, 0, -0.1};
  int epsg = 0;  // 0: none
  float sigma_value = 0.01f;
  float count_value = 1;
  void Write(const std::string& path) const {
    InitGdal();
    GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
    std::unique_ptr<GDALDataset> ds(drv->Create(path.c_str(), 4, 3, bands, type, nullptr));
    ASSERT_NE(ds, nullptr);
    std::array<double, 6> g = gt;
    ds->SetGeoTransform(g.data());
    if (epsg > 0) {
      OGRSpatialReference srs;
      srs.importFromEPSG(epsg);
      ds->SetSpatialRef(&srs);
    }
    for (int b = 1; b <= bands; ++b) {
      GDALRasterBand* band = ds->GetRasterBand(b);
      if (b <= static_cast<int>(names.size())) band->SetDescription(names[b - 1].c_str());
      const double v = b == 2 ? sigma_value : b == 3 ? count_value : b == 4 ? 0 : 1.5;
      band->Fill(v);
    }
  }
};

std::string ReadError(const std::string& path) {
  try {
    ReadSiteDemGeoTiff(path);
  } catch (const IoError& e) {
    return e.what();
  }
  return "no exception";
}

TEST(SiteDemGeoTiffTest, RefusesBadFilesNamingPathFieldAndValue) {
  const std::string base = Tmp("bad_");
  {
    RawFile f;  // the control: the same file, correct, is read
    f.Write(base + "ok.tif");
    const SiteDem d = ReadSiteDemGeoTiff(base + "ok.tif");
    EXPECT_EQ(d.seen_cells(), 12);
    EXPECT_EQ(d.height_m(3, 2), 1.5f);
    EXPECT_NEAR(d.grid.x0_m, 0.05, 1e-15);
  }
  struct Case {
    std::string name;
    RawFile file;
    std::string expect;
  };
  std::vector<Case> cases;
  auto add = [&](const std::string& name, auto edit, const std::string& expect) {
    RawFile f;
    edit(f);
    cases.push_back({name, f, expect});
  };
  add(
      "geographic",
      [](RawFile& f) {
        f.epsg = 4326;
        f.bands = 1;
      },
      "CRS: geographic (degrees)");
  add(
      "feet", [](RawFile& f) { f.epsg = 2227; },  // NAD83 California zone 3, US survey feet
      "CRS: linear unit");
  add(
      "rotated", [](RawFile& f) { f.gt = {0, 0.1, 0.01, 1, 0, -0.1}; },
      "geotransform: rotated or sheared (terms 0.01, 0)");
  add(
      "non_square", [](RawFile& f) { f.gt = {0, 0.1, 0, 1, 0, -0.2}; },
      "geotransform: posting 0.1 x 0.2 m is not square");
  add(
      "south_up", [](RawFile& f) { f.gt = {0, 0.1, 0, 1, 0, 0.1}; },
      "geotransform: pixel size 0.1 x 0.1");
  add(
      "int16", [](RawFile& f) { f.type = GDT_Int16; }, "band 1 (height): type Int16");
  add(
      "names",
      [](RawFile& f) {
        f.names = {"height", "count", "sigma", "pair"};
      },
      "band 2 description \"count\": expected \"sigma\"");
  add(
      "two_bands", [](RawFile& f) { f.bands = 2; }, "band count 2");
  add(
      "negative_sigma", [](RawFile& f) { f.sigma_value = -0.5f; },
      "band 2 (sigma) at cell (0, 0): -0.5 m");
  add(
      "fractional_count", [](RawFile& f) { f.count_value = 1.5f; },
      "band 3 (count) at cell (0, 0): 1.5");
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = base + c.name + ".tif";
    c.file.Write(path);
    const std::string msg = ReadError(path);
    EXPECT_CONTAINS(msg, path);
    EXPECT_CONTAINS(msg, c.expect);
  }
  {
    const std::string path = base + "no_geotransform.tif";
    InitGdal();
    std::unique_ptr<GDALDataset> ds(GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
        path.c_str(), 4, 3, 1, GDT_Float32, nullptr));
    ds.reset();
    EXPECT_CONTAINS(ReadError(path), "geotransform: missing");
  }
  EXPECT_CONTAINS(ReadError(base + "missing.tif"), "no such file");
  {
    const std::string path = base + "text.tif";
    std::ofstream(path) << "not a raster\n";
    EXPECT_CONTAINS(ReadError(path), "not a raster GDAL can read");
  }
}

TEST(SiteDemGeoTiffTest, WriterRefusesMismatchedBandsAndGeographicCrs) {
  SiteDem d = TestDem("");
  d.sigma_m = Image<float>(3, 3);
  try {
    WriteSiteDemGeoTiff(Tmp("w.tif"), d);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_CONTAINS(e.what(), "dem.sigma_m: 3x3x1, the grid is 13x9x1");
  }
  OGRSpatialReference geo;
  geo.importFromEPSG(4326);
  char* wkt = nullptr;
  geo.exportToWkt(&wkt);
  SiteDem g = TestDem(wkt);
  CPLFree(wkt);
  EXPECT_THROW(WriteSiteDemGeoTiff(Tmp("w.tif"), g), InvalidArgument);
  EXPECT_THROW(WriteSiteDemGeoTiff(Tmp("no_such_dir/w.tif"), TestDem("")), IoError);
}

}  // namespace
}  // namespace terranav::terrain
