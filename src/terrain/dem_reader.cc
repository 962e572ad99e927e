// The one GDAL elevation-model reader (dem_reader.h): georeferencing, scale, offset with the
// body-radius rule, and nodata of band 1, read once for the simulator and the tile pyramid.
#include "terranav/terrain/dem_reader.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <limits>

#include "terrain/internal/gdal_util.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav::terrain {

struct DemReader::Impl {
  std::string path;
  std::unique_ptr<GDALDataset> ds;
  DemInfo info;
};

DemReader::DemReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  impl_->path = path;
  impl_->ds = internal::OpenRaster(path);
  GDALDataset& ds = *impl_->ds;
  DemInfo& info = impl_->info;
  info.width = ds.GetRasterXSize();
  info.height = ds.GetRasterYSize();
  info.has_geotransform = ds.GetGeoTransform(info.geotransform.data()) == CE_None;
  const OGRSpatialReference* srs = ds.GetSpatialRef();
  info.has_crs = srs != nullptr && !srs->IsEmpty();
  info.datum_radius_m = info.has_crs ? srs->GetSemiMajor() : 0.0;
  TN_CHECK(info.width >= 1 && info.height >= 1, IoError,
           path << ": raster size " << info.width << "x" << info.height << " is empty");
  GDALRasterBand* band = ds.GetRasterBand(1);
  TN_CHECK(band != nullptr, IoError, path << ": band 1 cannot be read (" << LastGdalError() << ")");
  int has_scale = 0, has_offset = 0, has_nodata = 0;
  info.scale = band->GetScale(&has_scale);
  info.band_offset_m = band->GetOffset(&has_offset);
  if (!has_scale) info.scale = 1;
  if (!has_offset) info.band_offset_m = 0;
  TN_CHECK(std::isfinite(info.scale) && info.scale != 0, IoError,
           path << ": band 1 scale=" << info.scale << ": must be finite and non-zero");
  TN_CHECK(std::isfinite(info.band_offset_m), IoError,
           path << ": band 1 offset=" << info.band_offset_m << ": must be finite");
  info.nodata = band->GetNoDataValue(&has_nodata);
  info.has_nodata = has_nodata != 0;
  info.offset_m = info.band_offset_m;
  // The body-radius rule (dem_reader.h): values are radii, heights are taken above the datum.
  const double r = info.datum_radius_m;
  if (r > 0 && info.band_offset_m != 0 && std::abs(info.band_offset_m - r) < 1e-3 * r) {
    info.offset_m = info.band_offset_m - r;
    TN_LOG(kInfo, path << ": band 1 offset=" << info.band_offset_m << " m is the datum radius ("
                       << r << " m): values are radii; reading heights above the datum");
  }
}

DemReader::~DemReader() = default;
DemReader::DemReader(DemReader&&) noexcept = default;
DemReader& DemReader::operator=(DemReader&&) noexcept = default;

const std::string& DemReader::path() const { return impl_->path; }
const DemInfo& DemReader::info() const { return impl_->info; }
GDALDataset& DemReader::dataset() const { return *impl_->ds; }

bool DemReader::IsNoData(double raw) const {
  const DemInfo& i = impl_->info;
  return !std::isfinite(raw) || std::abs(raw) >= 1e30 || (i.has_nodata && raw == i.nodata);
}

double DemReader::Height(double raw) const {
  return IsNoData(raw) ? std::numeric_limits<double>::quiet_NaN()
                       : raw * impl_->info.scale + impl_->info.offset_m;
}

Image<double> DemReader::ReadHeights(int x0, int y0, int w, int h) const {
  const DemInfo& i = impl_->info;
  TN_CHECK(w >= 1 && h >= 1 && x0 >= 0 && y0 >= 0 && x0 <= i.width - w && y0 <= i.height - h,
           IoError,
           impl_->path << ": window " << w << "x" << h << " at pixel (" << x0 << ", " << y0
                       << ") is outside the raster (" << i.width << "x" << i.height << ")");
  TN_CHECK(static_cast<long long>(w) * h <= kMaxDemWindowPosts, IoError,
           impl_->path << ": reading " << w << "x" << h << " posts of band 1 exceeds the limit of "
                       << kMaxDemWindowPosts << " posts in one read");
  Image<double> out(w, h);
  CPLErrorReset();
  const CPLErr err = impl_->ds->GetRasterBand(1)->RasterIO(
      GF_Read, x0, y0, w, h, out.data(), w, h, GDT_Float64, 0,
      static_cast<GSpacing>(out.stride()) * static_cast<GSpacing>(sizeof(double)), nullptr);
  TN_CHECK(err == CE_None, IoError,
           impl_->path << ": reading band 1 failed (" << LastGdalError() << ")");
  for (int y = 0; y < h; ++y) {
    double* row = out.row(y);
    for (int x = 0; x < w; ++x) row[x] = Height(row[x]);
  }
  return out;
}

Image<double> DemReader::ReadHeights() const {
  return ReadHeights(0, 0, impl_->info.width, impl_->info.height);
}

}  // namespace terranav::terrain
