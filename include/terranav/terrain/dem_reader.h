// The library's one GDAL elevation-model reader: band 1 of any raster GDAL opens (GeoTIFF, PDS3
// .LBL/.IMG, USGS DEM, ...) as heights in metres above the datum of its CRS, with its scale,
// offset and nodata applied by one rule. The simulator (sim::LoadDem) and the tile pyramid
// (BuildTilePyramid, TilePyramid::FromDem) read DEMs through it.
#pragma once

#include <array>
#include <memory>
#include <string>

#include "terranav/core/image.h"

class GDALDataset;  // gdal_priv.h; only callers that reproject need it

namespace terranav::terrain {

// Registers GDAL's drivers and installs the library's one process-wide GDAL error handler (GDAL
// messages go to the terranav log at debug level; failures surface as exceptions quoting them).
// Thread-safe; does its work once per process. Every terranav use of GDAL calls it first.
void InitGdal();

// GDAL's last error message ("no message" when empty), for exception texts.
std::string LastGdalError();

// What the reader found in the file. heights = raw * scale + offset_m, where the band offset has
// had the body-radius rule applied (see DemReader).
struct DemInfo {
  int width = 0, height = 0;  // [pixels]
  bool has_geotransform = false;
  std::array<double, 6> geotransform{};  // GDAL's: x = gt[0] + col * gt[1] + row * gt[2] (corners)
  bool has_crs = false;
  double datum_radius_m = 0;  // semi-major axis of the CRS's datum; 0 without a CRS
  double scale = 1;           // band scale [m per raw unit] (1 when absent)
  double band_offset_m = 0;   // band offset as stored (0 when absent)
  double offset_m = 0;        // offset applied: band_offset_m, less the datum radius
                              // when the band stores radii
  bool has_nodata = false;
  double nodata = 0;  // raw nodata value
};

// Opens a DEM read-only. Body-radius rule: a band offset within 0.1 % of the datum's radius
// (PDS shape maps such as LOLA's LDEM: radius = DN * scale + OFFSET, OFFSET = 1737400 m) means the
// values are radii; the datum radius is subtracted from the offset, so that heights are taken
// above the sphere the CRS places them on (h = radius - R_datum; equal to the label's
// DN * scale when OFFSET = R_datum, and still correct when a product's reference sphere differs
// slightly from its CRS's datum, where dropping the offset would misplace every height by the
// difference). A genuine height offset is never within 0.1 % of a body radius.
// Invalid raw values (NaN): non-finite, equal to the band's nodata, or of magnitude >= 1e30 (float
// nodata such as -3.4e38 often differs from its textual metadata in the last bits; no height on
// any body comes near 1e30 m).
// Throws IoError naming the path, and the field and value where one is wrong. One reader is used
// by one thread at a time (a GDAL dataset is not thread-safe); open one per thread.
// Posts one ReadHeights call may return: 1 GiB of doubles, the default host budget of the tile
// cache (`horizon render --host-budget-mib 1024`); the largest DEM in the project's data has 5.2
// million posts. A header can claim any size at no cost (a sparse GeoTIFF), so the window is
// checked before anything is allocated.
inline constexpr long long kMaxDemWindowPosts = 1ll << 27;

class DemReader {
 public:
  explicit DemReader(const std::string& path);
  ~DemReader();
  DemReader(DemReader&&) noexcept;
  DemReader& operator=(DemReader&&) noexcept;

  const std::string& path() const;
  const DemInfo& info() const;
  // True when a raw value is no data (the rule above).
  bool IsNoData(double raw) const;
  // Raw value -> height [m] (NaN for nodata): raw * scale + offset_m, in double.
  double Height(double raw) const;
  // Heights of pixels [x0, x0 + w) x [y0, y0 + h), NaN for nodata. Throws IoError naming the
  // window when it is outside the raster, larger than kMaxDemWindowPosts, or the read fails.
  Image<double> ReadHeights(int x0, int y0, int w, int h) const;
  // The whole band.
  Image<double> ReadHeights() const;
  // The open dataset, for callers that reproject or warp it (its georeferencing, GDALWarp).
  GDALDataset& dataset() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace terranav::terrain
