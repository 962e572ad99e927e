// The lander's Digital Elevation Map of its site (SPEC.md 1.4): a regular north-up "top view" grid
// in which every cell holds a height or UNSEEN (NaN), with the height's standard deviation, the
// number of stereo pairs that contributed and the pair that saw it best; the map frame is the site
// frame (ARCHITECTURE.md, Conventions), optionally as a projected CRS with that origin. GeoTIFF
// through GDAL: float32 bands named "height", "sigma", "count", "pair", nodata NaN, the CRS and
// the geotransform, so gdalinfo, QGIS, gdaldem and terranav plan (its "sigma" band) read it as it
// is.
#pragma once

#include <string>

#include "terranav/core/image.h"

namespace terranav::terrain {

// Cell (col, row) has its centre at x = x0_m + col * posting_m, y = y0_m - row * posting_m
// (the convention of plan::ElevationGrid); the GeoTIFF's geotransform is the outer corner
// (x0_m - posting_m / 2, y0_m + posting_m / 2).
struct DemGrid {
  double x0_m = 0, y0_m = 0;  // centre of cell (0, 0) [m]
  double posting_m = 0.02;    // > 0 [m]
  int width = 0, height = 0;  // [cells] > 0
  double X(double col) const { return x0_m + col * posting_m; }
  double Y(double row) const { return y0_m - row * posting_m; }
  double Col(double x_m) const { return (x_m - x0_m) / posting_m; }
  double Row(double y_m) const { return (y0_m - y_m) / posting_m; }
  long long cells() const { return static_cast<long long>(width) * height; }
  // The grid of posting_m whose cell centres cover [xmin, xmax] x [ymin, ymax] (the bounds are
  // rounded outwards to whole cells). Cell centres lie on multiples of posting_m, so that the
  // site origin is a cell centre and every grid of one posting aligns with every other; a bound
  // that is a multiple of posting_m (to 1e-9 relative) is a cell centre itself. Throws
  // InvalidArgument naming the value for a non-positive or non-finite posting, empty
  // (xmax <= xmin or ymax <= ymin) or non-finite bounds, or more than max_cells cells.
  static DemGrid FromBounds(double xmin_m, double ymin_m, double xmax_m, double ymax_m,
                            double posting_m, long long max_cells);
  // Throws InvalidArgument naming `name`.field and the value.
  void Validate(const std::string& name = "grid") const;
};

struct SiteDem {
  DemGrid grid;
  Image<float> height_m;  // site z [m]; NaN: UNSEEN
  Image<float> sigma_m;   // one standard deviation of the height [m]; NaN where UNSEEN
  Image<float> count;     // pairs that contributed a height (0 where UNSEEN)
  Image<float> pair;      // index of the pair with the smallest sigma (-1 where UNSEEN)
  std::string crs_wkt;    // the site frame as a projected CRS; empty: a local metric frame
                          // (written as an engineering CRS in metres, read back as empty)
  // Empty bands of the grid's size: heights and sigmas NaN, counts 0, pairs -1.
  static SiteDem Empty(const DemGrid& grid, const std::string& crs_wkt = {});
  long long seen_cells() const;  // cells with a finite height
  // Throws InvalidArgument naming `name`.field: an invalid grid, a band not of the grid's size.
  void Validate(const std::string& name = "dem") const;
};

// Writes the four bands as float32 (GeoTIFF bands share one type), LZW, tiled, nodata NaN,
// geotransform and CRS; to `path` directly (callers stage it through an OutputTransaction).
// Throws InvalidArgument for an invalid dem or a crs_wkt that is not a metric CRS, IoError naming
// the path and GDAL's message (a failed write removes the file).
void WriteSiteDemGeoTiff(const std::string& path, const SiteDem& dem);
// Reads a file written by WriteSiteDemGeoTiff; a DEM with one band (any GDAL raster with a
// metric, north-up, square-posted georeference) is read as heights with sigma NaN, count 1 where
// seen and pair -1. A file without a CRS is taken as the local site frame (crs_wkt empty), as is
// a local (engineering) CRS; a projected CRS is kept as crs_wkt. Four bands must be float32 and
// named as written; their NaN (nodata) counts read as 0 and pairs as -1. Throws IoError naming the
// path and the field (band, geotransform, CRS) and value: a geographic or non-metre CRS, a rotated
// or non-square geotransform, a band count other than 1 or 4, a wrong band type or name, a
// negative sigma, a count or pair that is not a whole number (count >= 0, pair >= -1).
SiteDem ReadSiteDemGeoTiff(const std::string& path);

}  // namespace terranav::terrain
