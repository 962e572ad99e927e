// The site DEM (terranav/terrain/site_dem.h): its grid and its four-band GeoTIFF through GDAL.
#include "terranav/terrain/site_dem.h"

#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <limits>

#include "terrain/internal/gdal_util.h"
#include "terranav/core/error.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::terrain {

namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();
constexpr std::array<const char*, 4> kBandNames = {"height", "sigma", "count", "pair"};

// The site frame as GDAL's engineering CRS (ARCHITECTURE.md, Conventions): metres, x east, y
// north. GeoTIFF stores it as a user-defined CRS with a linear unit, which GDAL reads back as a
// local (engineering) CRS: gdalinfo and terranav plan then know the unit is the metre.
constexpr const char* kLocalSiteCrsWkt =
    "LOCAL_CS[\"terranav site frame (x east, y north, z up, metres)\","
    "UNIT[\"metre\",1,AUTHORITY[\"EPSG\",\"9001\"]],AXIS[\"Easting\",EAST],"
    "AXIS[\"Northing\",NORTH]]";

// Index of the first lattice point at or above / below v, forgiving the rounding of a division
// (bounds given as multiples of the posting, -8 / 0.02, land on their own lattice point).
double FloorLattice(double v) { return std::floor(v + 1e-9 * std::max(1.0, std::abs(v))); }
double CeilLattice(double v) { return std::ceil(v - 1e-9 * std::max(1.0, std::abs(v))); }

void CheckBand(const std::string& name, const char* field, const Image<float>& band,
               const DemGrid& grid) {
  TN_CHECK(band.width() == grid.width && band.height() == grid.height && band.channels() == 1,
           InvalidArgument,
           name << "." << field << ": " << band.width() << "x" << band.height() << "x"
                << band.channels() << ", the grid is " << grid.width << "x" << grid.height << "x1");
}

}  // namespace

DemGrid DemGrid::FromBounds(double xmin_m, double ymin_m, double xmax_m, double ymax_m,
                            double posting_m, long long max_cells) {
  TN_CHECK(std::isfinite(posting_m) && posting_m > 0, InvalidArgument,
           "DemGrid.posting_m=" << posting_m << ": must be finite and > 0");
  TN_CHECK(std::isfinite(xmin_m) && std::isfinite(ymin_m) && std::isfinite(xmax_m) &&
               std::isfinite(ymax_m),
           InvalidArgument,
           "DemGrid bounds_m=" << xmin_m << "," << ymin_m << "," << xmax_m << "," << ymax_m
                               << ": must be finite");
  TN_CHECK(xmax_m > xmin_m && ymax_m > ymin_m, InvalidArgument,
           "DemGrid bounds_m=" << xmin_m << "," << ymin_m << "," << xmax_m << "," << ymax_m
                               << ": empty (need xmin < xmax and ymin < ymax)");
  TN_CHECK(max_cells > 0, InvalidArgument, "DemGrid max_cells=" << max_cells << ": must be > 0");
  const double c0 = FloorLattice(xmin_m / posting_m), c1 = CeilLattice(xmax_m / posting_m);
  const double r0 = CeilLattice(ymax_m / posting_m), r1 = FloorLattice(ymin_m / posting_m);
  const double w = c1 - c0 + 1, h = r0 - r1 + 1;  // doubles: a billion-cell extent must not wrap
  TN_CHECK(w * h <= static_cast<double>(max_cells) && w <= std::numeric_limits<int>::max() &&
               h <= std::numeric_limits<int>::max(),
           InvalidArgument,
           "DemGrid bounds_m=" << xmin_m << "," << ymin_m << "," << xmax_m << "," << ymax_m
                               << " at posting_m=" << posting_m << ": " << w << "x" << h << " = "
                               << w * h << " cells, more than the limit of " << max_cells);
  DemGrid g;
  g.posting_m = posting_m;
  g.x0_m = c0 * posting_m;
  g.y0_m = r0 * posting_m;
  g.width = static_cast<int>(w);
  g.height = static_cast<int>(h);
  return g;
}

void DemGrid::Validate(const std::string& name) const {
  TN_CHECK(std::isfinite(posting_m) && posting_m > 0, InvalidArgument,
           name << ".posting_m=" << posting_m << ": must be finite and > 0");
  TN_CHECK(std::isfinite(x0_m), InvalidArgument, name << ".x0_m=" << x0_m << ": must be finite");
  TN_CHECK(std::isfinite(y0_m), InvalidArgument, name << ".y0_m=" << y0_m << ": must be finite");
  TN_CHECK(width > 0, InvalidArgument, name << ".width=" << width << ": must be > 0");
  TN_CHECK(height > 0, InvalidArgument, name << ".height=" << height << ": must be > 0");
}

SiteDem SiteDem::Empty(const DemGrid& grid, const std::string& crs_wkt) {
  grid.Validate("SiteDem::Empty grid");
  SiteDem d;
  d.grid = grid;
  d.height_m = Image<float>(grid.width, grid.height, 1, kNaNf);
  d.sigma_m = Image<float>(grid.width, grid.height, 1, kNaNf);
  d.count = Image<float>(grid.width, grid.height, 1, 0.0f);
  d.pair = Image<float>(grid.width, grid.height, 1, -1.0f);
  d.crs_wkt = crs_wkt;
  return d;
}

long long SiteDem::seen_cells() const {
  long long n = 0;
  for (int y = 0; y < height_m.height(); ++y) {
    for (int x = 0; x < height_m.width(); ++x) n += std::isfinite(height_m(x, y)) ? 1 : 0;
  }
  return n;
}

void SiteDem::Validate(const std::string& name) const {
  grid.Validate(name + ".grid");
  CheckBand(name, "height_m", height_m, grid);
  CheckBand(name, "sigma_m", sigma_m, grid);
  CheckBand(name, "count", count, grid);
  CheckBand(name, "pair", pair, grid);
}

void WriteSiteDemGeoTiff(const std::string& path, const SiteDem& dem) {
  dem.Validate("WriteSiteDemGeoTiff dem");
  InitGdal();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  TN_CHECK(drv != nullptr, IoError, path << ": GDAL has no GTiff driver");
  const DemGrid& g = dem.grid;
  char** opts = nullptr;
  opts = CSLSetNameValue(opts, "COMPRESS", "LZW");
  opts = CSLSetNameValue(opts, "TILED", "YES");
  // Four bands of one type in one block per tile: each band is read alone by gdaldem and plan.
  opts = CSLSetNameValue(opts, "INTERLEAVE", "BAND");
  // Beyond 4 GiB (a 100 m square site at 1 cm posting) a classic TIFF cannot hold the bands.
  opts = CSLSetNameValue(opts, "BIGTIFF", "IF_SAFER");
  CPLErrorReset();
  internal::GdalDatasetPtr ds(drv->Create(path.c_str(), g.width, g.height, 4, GDT_Float32, opts));
  CSLDestroy(opts);
  TN_CHECK(ds != nullptr, IoError, path << ": cannot create (" << LastGdalError() << ")");
  bool ok = true;
  double gt[6] = {g.x0_m - 0.5 * g.posting_m, g.posting_m, 0,
                  g.y0_m + 0.5 * g.posting_m, 0,           -g.posting_m};
  ok = ok && ds->SetGeoTransform(gt) == CE_None;
  {
    OGRSpatialReference srs;
    const std::string wkt = dem.crs_wkt.empty() ? kLocalSiteCrsWkt : dem.crs_wkt;
    TN_CHECK(srs.importFromWkt(wkt.c_str()) == OGRERR_NONE, InvalidArgument,
             "WriteSiteDemGeoTiff dem.crs_wkt: not a WKT GDAL can parse ("
                 << wkt.substr(0, 80) << (wkt.size() > 80 ? "..." : "") << ")");
    TN_CHECK(!srs.IsGeographic(), InvalidArgument,
             "WriteSiteDemGeoTiff dem.crs_wkt: a geographic CRS (degrees); the site DEM's "
             "posting is in metres (a projected CRS or the local site frame)");
    ok = ok && ds->SetSpatialRef(&srs) == CE_None;
  }
  const Image<float>* bands[4] = {&dem.height_m, &dem.sigma_m, &dem.count, &dem.pair};
  for (int b = 0; b < 4 && ok; ++b) {
    GDALRasterBand* band = ds->GetRasterBand(b + 1);
    band->SetDescription(kBandNames[b]);
    ok = band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN()) == CE_None;
    const Image<float>& img = *bands[b];
    ok = ok && band->RasterIO(GF_Write, 0, 0, g.width, g.height, const_cast<float*>(img.data()),
                              g.width, g.height, GDT_Float32, sizeof(float),
                              static_cast<GSpacing>(img.stride() * sizeof(float))) == CE_None;
  }
  std::string err = ok ? "" : LastGdalError();
  CPLErrorReset();
  ds.reset();  // flushes the tiles: a full disk shows here
  if (ok && CPLGetLastErrorType() >= CE_Failure) {
    ok = false;
    err = LastGdalError();
  }
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(path, ec);
    TN_THROW(IoError, path << ": writing the site DEM failed (" << err << ")");
  }
}

namespace {

// Georeference of a site DEM file: north-up, square posting, metres.
DemGrid ReadGrid(const std::string& path, GDALDataset& ds, std::string* crs_wkt) {
  double gt[6];
  TN_CHECK(ds.GetGeoTransform(gt) == CE_None, IoError,
           path << ": geotransform: missing (a site DEM needs its georeference)");
  TN_CHECK(gt[2] == 0 && gt[4] == 0, IoError,
           path << ": geotransform: rotated or sheared (terms " << gt[2] << ", " << gt[4]
                << "); a site DEM is north-up");
  TN_CHECK(std::isfinite(gt[1]) && gt[1] > 0 && std::isfinite(gt[5]) && gt[5] < 0, IoError,
           path << ": geotransform: pixel size " << gt[1] << " x " << gt[5]
                << "; a site DEM has x increasing east and rows going south");
  TN_CHECK(std::abs(gt[1] + gt[5]) <= 1e-9 * gt[1], IoError,
           path << ": geotransform: posting " << gt[1] << " x " << -gt[5] << " m is not square");
  TN_CHECK(std::isfinite(gt[0]) && std::isfinite(gt[3]), IoError,
           path << ": geotransform: origin " << gt[0] << ", " << gt[3] << " is not finite");
  const OGRSpatialReference* srs = ds.GetSpatialRef();
  crs_wkt->clear();
  if (srs != nullptr && !srs->IsEmpty()) {
    TN_CHECK(!srs->IsGeographic(), IoError,
             path << ": CRS: geographic (degrees); a site DEM needs metres (reproject it, e.g. "
                     "gdalwarp -t_srs with a projected CRS)");
    TN_CHECK(srs->IsProjected() || srs->IsLocal(), IoError,
             path << ": CRS: neither projected nor local; a site DEM needs metres");
    const double unit_m = srs->GetLinearUnits();
    TN_CHECK(std::abs(unit_m - 1) < 1e-9, IoError,
             path << ": CRS: linear unit " << unit_m << " m; a site DEM needs metres");
    if (srs->IsProjected()) {
      char* wkt = nullptr;
      if (srs->exportToWkt(&wkt) == OGRERR_NONE && wkt != nullptr) *crs_wkt = wkt;
      CPLFree(wkt);
    }  // a local CRS is the site frame itself: crs_wkt stays empty (site_dem.h)
  }
  DemGrid g;
  g.posting_m = gt[1];
  g.x0_m = gt[0] + 0.5 * gt[1];
  g.y0_m = gt[3] + 0.5 * gt[5];
  g.width = ds.GetRasterXSize();
  g.height = ds.GetRasterYSize();
  return g;
}

Image<float> ReadFloatBand(const std::string& path, GDALDataset& ds, int b, const DemGrid& g) {
  GDALRasterBand* band = ds.GetRasterBand(b);
  TN_CHECK(band->GetRasterDataType() == GDT_Float32, IoError,
           path << ": band " << b << " (" << kBandNames[b - 1] << "): type "
                << GDALGetDataTypeName(band->GetRasterDataType())
                << "; a four-band site DEM is Float32");
  Image<float> img(g.width, g.height);
  CPLErrorReset();
  TN_CHECK(band->RasterIO(GF_Read, 0, 0, g.width, g.height, img.data(), g.width, g.height,
                          GDT_Float32, 0, 0) == CE_None,
           IoError,
           path << ": band " << b << " (" << kBandNames[b - 1] << ") unreadable ("
                << LastGdalError() << ")");
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  if (has_nodata && !std::isnan(nodata)) {
    const float nd = static_cast<float>(nodata);
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        if (img(x, y) == nd) img(x, y) = kNaNf;
      }
    }
  }
  return img;
}

}  // namespace

SiteDem ReadSiteDemGeoTiff(const std::string& path) {
  const DemReader reader(path);
  GDALDataset& ds = reader.dataset();
  SiteDem dem;
  dem.grid = ReadGrid(path, ds, &dem.crs_wkt);
  const DemGrid& g = dem.grid;
  const int bands = ds.GetRasterCount();
  TN_CHECK(bands == 1 || bands == 4, IoError,
           path << ": band count " << bands
                << ": a site DEM has 4 bands (height, sigma, count, pair) or 1 (height)");
  TN_CHECK(g.cells() <= kMaxDemWindowPosts, IoError,
           path << ": size " << g.width << "x" << g.height << " exceeds the limit of "
                << kMaxDemWindowPosts << " cells");
  if (bands == 1) {
    // Any DEM: heights through the one reader's rule (scale, offset, nodata; dem_reader.h).
    const Image<double> h = reader.ReadHeights();
    dem.height_m = Image<float>(g.width, g.height);
    dem.sigma_m = Image<float>(g.width, g.height, 1, kNaNf);
    dem.count = Image<float>(g.width, g.height, 1, 0.0f);
    dem.pair = Image<float>(g.width, g.height, 1, -1.0f);
    for (int y = 0; y < g.height; ++y) {
      for (int x = 0; x < g.width; ++x) {
        const float z = static_cast<float>(h(x, y));
        dem.height_m(x, y) = std::isfinite(z) ? z : kNaNf;
        if (std::isfinite(z)) dem.count(x, y) = 1;
      }
    }
    return dem;
  }
  for (int b = 1; b <= 4; ++b) {
    const std::string desc = ds.GetRasterBand(b)->GetDescription();
    TN_CHECK(desc == kBandNames[b - 1], IoError,
             path << ": band " << b << " description \"" << desc << "\": expected \""
                  << kBandNames[b - 1] << "\" (a four-band site DEM)");
  }
  dem.height_m = ReadFloatBand(path, ds, 1, g);
  dem.sigma_m = ReadFloatBand(path, ds, 2, g);
  dem.count = ReadFloatBand(path, ds, 3, g);
  dem.pair = ReadFloatBand(path, ds, 4, g);
  // Band 1 went through the reader's rule (scale and offset must then be the identity).
  TN_CHECK(reader.info().scale == 1 && reader.info().offset_m == 0, IoError,
           path << ": band 1 (height): scale " << reader.info().scale << ", offset "
                << reader.info().offset_m << "; a four-band site DEM stores metres as they are");
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      float& z = dem.height_m(x, y);
      if (!std::isfinite(z)) z = kNaNf;
      const float s = dem.sigma_m(x, y), c = dem.count(x, y), p = dem.pair(x, y);
      TN_CHECK(std::isnan(s) || s >= 0, IoError,
               path << ": band 2 (sigma) at cell (" << x << ", " << y << "): " << s
                    << " m; must be >= 0 or NaN");
      // NaN is the band's nodata: count 0 and pair -1 (no pair) there.
      const float cc = std::isnan(c) ? 0.0f : c, pp = std::isnan(p) ? -1.0f : p;
      TN_CHECK(std::isfinite(cc) && cc >= 0 && cc == std::floor(cc), IoError,
               path << ": band 3 (count) at cell (" << x << ", " << y << "): " << c
                    << "; must be a whole number >= 0");
      TN_CHECK(std::isfinite(pp) && pp >= -1 && pp == std::floor(pp), IoError,
               path << ": band 4 (pair) at cell (" << x << ", " << y << "): " << p
                    << "; must be a whole number >= -1");
      dem.count(x, y) = cc;
      dem.pair(x, y) = pp;
    }
  }
  return dem;
}

}  // namespace terranav::terrain
