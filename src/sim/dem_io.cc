// Elevation models through GDAL: any raster with a CRS, read by terrain's one DEM reader
// (terrain/dem_reader.h: scale, offset, body-radius rule, nodata) and resampled into the site
// frame (the azimuthal-equidistant projection of the DEM's own datum centred on the site origin,
// so that no datum shift is involved); GeoTIFF truth files written to a temporary name and renamed.
#include <cpl_conv.h>
#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <vector>

#include "sim/internal/random.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/sim/terrain.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::sim {
namespace {

using terrain::InitGdal;
using terrain::LastGdalError;

struct DatasetCloser {
  void operator()(GDALDataset* d) const { GDALClose(d); }
};
using DatasetPtr = std::unique_ptr<GDALDataset, DatasetCloser>;

}  // namespace

namespace internal {
std::string SiteCrsWkt(double body_radius_m) {
  OGRSpatialReference srs;
  const double r = body_radius_m > 0 ? body_radius_m : 3389500;
  srs.SetGeogCS("Sphere of the simulated body", "Simulated body datum", "Simulated body sphere", r,
                0.0);
  srs.SetAE(0, 0, 0, 0);
  char* wkt = nullptr;
  srs.exportToWkt(&wkt);
  std::string out = wkt ? wkt : "";
  CPLFree(wkt);
  return out;
}
}  // namespace internal

Terrain LoadDem(const std::string& path, const DemLoadOptions& o) {
  TN_CHECK(o.max_posts >= 2, InvalidArgument,
           "DemLoadOptions.max_posts=" << o.max_posts << ": must be >= 2");
  TN_CHECK(o.extent_m >= 0 && o.posting_m >= 0, InvalidArgument,
           "DemLoadOptions.extent_m/posting_m: must be >= 0 (0: automatic)");
  const terrain::DemReader dem(path);
  GDALDataset* ds = &dem.dataset();
  const OGRSpatialReference* dem_srs = ds->GetSpatialRef();
  TN_CHECK(dem_srs != nullptr && !dem_srs->IsEmpty(), IoError,
           path << ": has no coordinate reference system; cannot place it in a metric site frame");
  TN_CHECK(
      dem_srs->IsGeographic() || dem_srs->IsProjected(), IoError,
      path << ": coordinate reference system is neither geographic nor projected (unsupported)");
  double gt[6];
  TN_CHECK(ds->GetGeoTransform(gt) == CE_None, IoError, path << ": has no geotransform");
  double inv[6];
  TN_CHECK(GDALInvGeoTransform(gt, inv), IoError, path << ": geotransform is not invertible");
  const int w = ds->GetRasterXSize(), h = ds->GetRasterYSize();

  OGRSpatialReference geog;
  TN_CHECK(geog.CopyGeogCSFrom(dem_srs) == OGRERR_NONE, IoError,
           path << ": cannot derive the geographic CRS of its datum");
  geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  OGRSpatialReference src(*dem_srs);
  src.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  // OGR takes degrees.
  double lon0 = o.origin_lon_rad * 180.0 / M_PI, lat0 = o.origin_lat_rad * 180.0 / M_PI;
  if (std::isnan(lon0) || std::isnan(lat0)) {
    std::unique_ptr<OGRCoordinateTransformation> to_geog(
        OGRCreateCoordinateTransformation(&src, &geog));
    TN_CHECK(to_geog != nullptr, IoError,
             path << ": its CRS cannot be transformed to geographic coordinates ("
                  << LastGdalError() << ")");
    double x = gt[0] + 0.5 * w * gt[1] + 0.5 * h * gt[2],
           y = gt[3] + 0.5 * w * gt[4] + 0.5 * h * gt[5];
    TN_CHECK(to_geog->Transform(1, &x, &y), IoError,
             path << ": cannot transform its centre to geographic coordinates");
    if (std::isnan(lon0)) lon0 = x;
    if (std::isnan(lat0)) lat0 = y;
  }
  TN_CHECK(std::isfinite(lon0) && std::isfinite(lat0) && std::abs(lat0) <= 90, InvalidArgument,
           "DemLoadOptions.origin_lon_rad/origin_lat_rad="
               << o.origin_lon_rad << "," << o.origin_lat_rad << " (" << lon0 << "," << lat0
               << " deg): not a valid position");
  OGRSpatialReference local;
  local.CopyGeogCSFrom(dem_srs);
  local.SetAE(lat0, lon0, 0, 0);
  local.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> to_dem(
      OGRCreateCoordinateTransformation(&local, &src));
  TN_CHECK(to_dem != nullptr, IoError,
           path << ": cannot build a transformation from the site frame to its CRS ("
                << LastGdalError() << ")");
  std::unique_ptr<OGRCoordinateTransformation> to_local(
      OGRCreateCoordinateTransformation(&src, &local));
  TN_CHECK(to_local != nullptr, IoError, path << ": cannot transform its CRS into the site frame");

  // Native posting at the origin: distance in the site frame between neighbouring pixel centres.
  double ox = 0, oy = 0;
  {
    double px[1] = {0}, py[1] = {0};
    TN_CHECK(to_dem->Transform(1, px, py), IoError,
             path << ": the site origin cannot be transformed into its CRS");
    const double col = inv[0] + inv[1] * px[0] + inv[2] * py[0],
                 row = inv[3] + inv[4] * px[0] + inv[5] * py[0];
    double xs[3] = {0, 0, 0}, ys[3] = {0, 0, 0};
    const double cc[3][2] = {{col, row}, {col + 1, row}, {col, row + 1}};
    for (int k = 0; k < 3; ++k) {
      xs[k] = gt[0] + cc[k][0] * gt[1] + cc[k][1] * gt[2];
      ys[k] = gt[3] + cc[k][0] * gt[4] + cc[k][1] * gt[5];
    }
    TN_CHECK(to_local->Transform(3, xs, ys), IoError,
             path << ": pixels near the origin cannot be transformed");
    ox = std::hypot(xs[1] - xs[0], ys[1] - ys[0]);
    oy = std::hypot(xs[2] - xs[0], ys[2] - ys[0]);
  }
  const double native = std::sqrt(ox * oy);
  TN_CHECK(std::isfinite(native) && native > 0, IoError,
           path << ": cannot determine its posting in metres");
  double extent = o.extent_m > 0 ? o.extent_m : 0.5 * std::min(w, h) * native;
  double posting = o.posting_m > 0 ? o.posting_m : native;
  if (extent / posting + 1 > o.max_posts) posting = extent / (o.max_posts - 1);
  const int n = static_cast<int>(std::lround(extent / posting)) + 1;
  TN_CHECK(n >= 2, InvalidArgument,
           "DemLoadOptions: extent " << extent << " m at posting " << posting
                                     << " m gives fewer than 2 posts");

  // Site posts -> DEM pixel coordinates (centre of pixel (i, j) at i + 0.5, j + 0.5).
  Terrain t;
  t.posting_m = posting;
  t.origin_x_m = -0.5 * (n - 1) * posting;
  t.origin_y_m = 0.5 * (n - 1) * posting;
  t.height_m = Image<float>(n, n);
  {
    // The border first, so that a grid reaching outside the data fails before the full transform.
    std::vector<double> xs, ys;
    for (int k = 0; k < n; ++k) {
      const double a = t.origin_x_m + k * posting, b = t.origin_y_m - k * posting;
      xs.insert(xs.end(), {a, a, t.origin_x_m, t.origin_x_m + (n - 1) * posting});
      ys.insert(ys.end(), {t.origin_y_m, t.origin_y_m - (n - 1) * posting, b, b});
    }
    std::vector<int> ok(xs.size(), 0);
    to_dem->Transform(static_cast<int>(xs.size()), xs.data(), ys.data(), nullptr, ok.data());
    for (size_t k = 0; k < xs.size(); ++k) {
      const double col = inv[0] + inv[1] * xs[k] + inv[2] * ys[k] - 0.5,
                   row = inv[3] + inv[4] * xs[k] + inv[5] * ys[k] - 0.5;
      TN_CHECK(ok[k] && col >= 0 && row >= 0 && col < w - 1 && row < h - 1, IoError,
               path << ": the site grid (" << extent << " m square around lon " << lon0 << ", lat "
                    << lat0 << ") reaches outside the DEM (" << w << "x" << h << " pixels)");
    }
  }
  std::vector<double> cols(static_cast<size_t>(n) * n), rows(cols.size());
  {
    std::vector<double> xs(n), ys(n);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c < n; ++c) {
        xs[c] = t.origin_x_m + c * posting;
        ys[c] = t.origin_y_m - r * posting;
      }
      std::vector<int> ok(n, 0);
      to_dem->Transform(n, xs.data(), ys.data(), nullptr, ok.data());
      for (int c = 0; c < n; ++c) {
        TN_CHECK(ok[c], IoError,
                 path << ": site point (" << t.origin_x_m + c * posting << ", "
                      << t.origin_y_m - r * posting << ") m cannot be transformed into its CRS");
        cols[static_cast<size_t>(r) * n + c] = inv[0] + inv[1] * xs[c] + inv[2] * ys[c] - 0.5;
        rows[static_cast<size_t>(r) * n + c] = inv[3] + inv[4] * xs[c] + inv[5] * ys[c] - 0.5;
      }
    }
  }
  const auto [cmin_it, cmax_it] = std::minmax_element(cols.begin(), cols.end());
  const auto [rmin_it, rmax_it] = std::minmax_element(rows.begin(), rows.end());
  const int c0 = static_cast<int>(std::floor(*cmin_it)),
            c1 = static_cast<int>(std::floor(*cmax_it)) + 1;
  const int r0 = static_cast<int>(std::floor(*rmin_it)),
            r1 = static_cast<int>(std::floor(*rmax_it)) + 1;
  TN_CHECK(c0 >= 0 && r0 >= 0 && c1 < w && r1 < h, IoError,
           path << ": the site grid (" << extent << " m square around lon " << lon0 << ", lat "
                << lat0 << ") reaches outside the DEM (pixels " << c0 << ".." << c1 << " x " << r0
                << ".." << r1 << " of " << w << "x" << h << ")");
  const int ww = c1 - c0 + 1, wh = r1 - r0 + 1;
  const Image<double> window =
      dem.ReadHeights(c0, r0, ww, wh);  // metres above the datum, NaN: nodata
  auto value = [&](int c, int r) {
    const double z = window(c - c0, r - r0);
    if (std::isnan(z))
      TN_THROW(IoError,
               path << ": the site grid covers nodata at pixel (" << c << ", " << r << ")");
    return z;
  };
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double u = cols[static_cast<size_t>(r) * n + c],
                   v = rows[static_cast<size_t>(r) * n + c];
      const int iu = static_cast<int>(std::floor(u)), iv = static_cast<int>(std::floor(v));
      const double a = u - iu, b = v - iv;
      const double z = (1 - b) * ((1 - a) * value(iu, iv) + a * value(iu + 1, iv)) +
                       b * ((1 - a) * value(iu, iv + 1) + a * value(iu + 1, iv + 1));
      t.height_m(c, r) = static_cast<float>(z);
    }
  }
  t.body_radius_m = dem_srs->GetSemiMajor();
  char* wkt = nullptr;
  local.exportToWkt(&wkt);
  t.crs_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  MakeRegolithAlbedo(t, 1);
  TN_LOG(kInfo, path << ": site grid " << n << "x" << n << " at " << posting << " m around lon "
                     << lon0 << ", lat " << lat0 << " (native posting " << native << " m)");
  return t;
}

namespace {

void WriteGeoTiff(const std::string& path, const Terrain& t, GDALDataType type, const void* data,
                  std::ptrdiff_t stride_elems, size_t elem_size, bool nan_nodata) {
  InitGdal();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  TN_CHECK(drv != nullptr, IoError, path << ": GDAL has no GTiff driver");
  const std::string tmp = path + ".tmp-write.tif";
  char** opts = nullptr;
  opts = CSLSetNameValue(opts, "COMPRESS", "DEFLATE");
  DatasetPtr ds(drv->Create(tmp.c_str(), t.width(), t.height(), 1, type, opts));
  CSLDestroy(opts);
  TN_CHECK(ds != nullptr, IoError, path << ": cannot create (" << LastGdalError() << ")");
  double gt[6] = {t.origin_x_m - 0.5 * t.posting_m, t.posting_m, 0,
                  t.origin_y_m + 0.5 * t.posting_m, 0,           -t.posting_m};
  ds->SetGeoTransform(gt);
  const std::string wkt = t.crs_wkt.empty() ? internal::SiteCrsWkt(t.body_radius_m) : t.crs_wkt;
  ds->SetProjection(wkt.c_str());
  GDALRasterBand* band = ds->GetRasterBand(1);
  if (nan_nodata) band->SetNoDataValue(std::numeric_limits<double>::quiet_NaN());
  const CPLErr err = band->RasterIO(GF_Write, 0, 0, t.width(), t.height(), const_cast<void*>(data),
                                    t.width(), t.height(), type, static_cast<GSpacing>(elem_size),
                                    static_cast<GSpacing>(stride_elems * elem_size));
  TN_CHECK(err == CE_None, IoError, path << ": writing failed (" << LastGdalError() << ")");
  ds.reset();
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    TN_THROW(IoError, path << ": cannot rename the temporary file into place");
  }
}

}  // namespace

void WriteTerrainGeoTiff(const std::string& path, const Terrain& t) {
  t.Validate("WriteTerrainGeoTiff terrain");
  WriteGeoTiff(path, t, GDT_Float32, t.height_m.data(), t.height_m.stride(), sizeof(float), true);
}

void WriteMaskGeoTiff(const std::string& path, const Terrain& t, ImageView<const uint8_t> mask) {
  TN_CHECK(mask.width() == t.width() && mask.height() == t.height() && mask.channels() == 1,
           InvalidArgument,
           "WriteMaskGeoTiff: mask " << mask.width() << "x" << mask.height()
                                     << " differs from the terrain grid " << t.width() << "x"
                                     << t.height());
  WriteGeoTiff(path, t, GDT_Byte, mask.data(), mask.stride(), 1, false);
}

Terrain ReadTerrainGeoTiff(const std::string& path) {
  const terrain::DemReader dem(path);
  GDALDataset* ds = &dem.dataset();
  double gt[6];
  TN_CHECK(ds->GetGeoTransform(gt) == CE_None, IoError, path << ": has no geotransform");
  TN_CHECK(
      gt[2] == 0 && gt[4] == 0 && gt[1] > 0 && gt[5] < 0 && std::abs(gt[1] + gt[5]) <= 1e-9 * gt[1],
      IoError,
      path << ": must be north-up with square pixels (geotransform " << gt[1] << ", " << gt[2]
           << ", " << gt[4] << ", " << gt[5] << ")");
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  TN_CHECK(srs != nullptr && srs->IsProjected(), IoError,
           path << ": must be in a projected (metric) CRS, the site frame");
  Terrain t;
  t.posting_m = gt[1];
  t.origin_x_m = gt[0] + 0.5 * gt[1];
  t.origin_y_m = gt[3] + 0.5 * gt[5];
  const Image<double> heights = dem.ReadHeights();  // NaN: nodata
  t.height_m = Image<float>(heights.width(), heights.height());
  for (int y = 0; y < t.height(); ++y) {
    for (int x = 0; x < t.width(); ++x) {
      TN_CHECK(std::isfinite(heights(x, y)), IoError,
               path << ": nodata or non-finite height at (" << x << ", " << y << ")");
      t.height_m(x, y) = static_cast<float>(heights(x, y));
    }
  }
  t.body_radius_m = srs->GetSemiMajor();
  char* wkt = nullptr;
  srs->exportToWkt(&wkt);
  t.crs_wkt = wkt ? wkt : "";
  CPLFree(wkt);
  return t;
}

}  // namespace terranav::sim
