#include "terrain/internal/gdal_util.h"

#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>

#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include <ogr_spatialref.h>

namespace terranav::terrain::internal {

namespace {
void RouteGdalMessage(CPLErr level, CPLErrorNum, const char* msg) {
  if (level >= CE_Failure) {
    TN_LOG(kDebug, "GDAL: " << msg);  // failures surface as exceptions that quote the message
  } else if (level == CE_Warning) {
    TN_LOG(kDebug, "GDAL warning: " << msg);
  }
}
}  // namespace

void EnsureGdal() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(RouteGdalMessage);
  });
}

std::unique_ptr<GDALDataset> OpenRaster(const std::string& path) {
  EnsureGdal();
  std::error_code ec;
  TN_CHECK(std::filesystem::exists(path, ec), IoError, path << ": no such file");
  CPLErrorReset();
  GDALDataset* ds = GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
  TN_CHECK(ds != nullptr, IoError, path << ": not a raster GDAL can read (" << CPLGetLastErrorMsg() << ")");
  std::unique_ptr<GDALDataset> out(ds);
  TN_CHECK(out->GetRasterCount() >= 1, IoError, path << ": no raster band");
  return out;
}

double HeightOffset(GDALDataset& ds, double offset, const std::string& path) {
  const OGRSpatialReference* srs = ds.GetSpatialRef();
  if (srs == nullptr || offset == 0) return offset;
  const double a = srs->GetSemiMajor();
  if (a > 0 && std::abs(offset - a) < 1000) {
    TN_LOG(kInfo, path << ": band offset " << offset << " m is the body radius: reading heights above the "
                       << a << " m sphere");
    return 0.0;
  }
  return offset;
}

Image<float> ReadBand(GDALDataset& ds, const std::string& path) {
  GDALRasterBand* band = ds.GetRasterBand(1);
  const int w = ds.GetRasterXSize(), h = ds.GetRasterYSize();
  TN_CHECK(w >= 2 && h >= 2, IoError, path << ": raster " << w << "x" << h << " is too small (need 2x2)");
  Image<double> raw(w, h);
  CPLErrorReset();
  TN_CHECK(band->RasterIO(GF_Read, 0, 0, w, h, raw.data(), w, h, GDT_Float64, 0, 0, nullptr) == CE_None,
           IoError, path << ": cannot read band 1 (" << CPLGetLastErrorMsg() << ")");
  int has_nodata = 0;
  const double nodata = band->GetNoDataValue(&has_nodata);
  int has_scale = 0, has_offset = 0;
  double scale = band->GetScale(&has_scale), offset = band->GetOffset(&has_offset);
  if (!has_scale) scale = 1;
  if (!has_offset) offset = 0;
  offset = HeightOffset(ds, offset, path);
  Image<float> out(w, h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double v = raw(x, y);
      const bool invalid = !std::isfinite(v) || (has_nodata && (v == nodata ||
                           (std::isfinite(nodata) && std::abs(nodata) > 1e30 && std::abs(v) > 1e30)));
      out(x, y) = invalid ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(v * scale + offset);
    }
  }
  return out;
}

}  // namespace terranav::terrain::internal
