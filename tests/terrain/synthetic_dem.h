// Synthetic elevation models for terrain and horizon tests: analytic height functions sampled at
// posts, written as GeoTIFFs (GDAL) or held in memory as a one-level TilePyramid.
#pragma once

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include "terranav/core/error.h"
#include "terranav/core/image.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::testing {

using HeightFunction = std::function<double(double x_m, double y_m)>;

// A grid of posts: post (i, j) at (x_min + i * spacing, y_max - j * spacing).
struct PostGrid {
  double x_min = 0, y_max = 0, spacing = 1;
  int width = 0, height = 0;
};

inline Image<float> SampleHeights(const PostGrid& g, const HeightFunction& f) {
  Image<float> img(g.width, g.height);
  for (int j = 0; j < g.height; ++j) {
    for (int i = 0; i < g.width; ++i)
      img(i, j) = static_cast<float>(f(g.x_min + i * g.spacing, g.y_max - j * g.spacing));
  }
  return img;
}

// Writes a float32 GeoTIFF whose pixel centres are the posts, in EPSG `epsg` (0: no CRS), the
// local frame offset by (east0, north0). nodata NaN.
inline void WriteDemTiff(const std::string& path, const PostGrid& g, ImageView<const float> heights,
                         int epsg, double east0 = 0, double north0 = 0,
                         double nodata = std::nan("")) {
  GDALAllRegister();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), g.width, g.height, 1, GDT_Float32, nullptr);
  TN_CHECK(ds != nullptr, IoError, path << ": cannot create test GeoTIFF");
  double gt[6] = {east0 + g.x_min - g.spacing / 2,  g.spacing, 0,
                  north0 + g.y_max + g.spacing / 2, 0,         -g.spacing};
  ds->SetGeoTransform(gt);
  if (epsg > 0) {
    OGRSpatialReference srs;
    srs.importFromEPSG(epsg);
    ds->SetSpatialRef(&srs);
  }
  GDALRasterBand* band = ds->GetRasterBand(1);
  band->SetNoDataValue(nodata);
  Image<float> copy = Image<float>::FromView(heights);
  if (!std::isnan(nodata)) {
    for (int j = 0; j < g.height; ++j)
      for (int i = 0; i < g.width; ++i)
        if (std::isnan(copy(i, j))) copy(i, j) = static_cast<float>(nodata);
  }
  CPLErr e = band->RasterIO(GF_Write, 0, 0, g.width, g.height, copy.data(), g.width, g.height,
                            GDT_Float32, 0, 0, nullptr);
  GDALClose(ds);
  TN_CHECK(e == CE_None, IoError, path << ": cannot write test GeoTIFF");
}

// The grid as a one-level in-memory pyramid (no resampling).
inline std::shared_ptr<terrain::TilePyramid> MemoryPyramid(const PostGrid& g,
                                                           const HeightFunction& f,
                                                           int tile_size = 256) {
  Image<float> h = SampleHeights(g, f);
  return terrain::TilePyramid::FromImage(h, g.spacing, g.x_min, g.y_max, tile_size);
}

// Centred square grid of half-width `half_m`.
inline PostGrid CentredGrid(double half_m, double spacing) {
  PostGrid g;
  g.spacing = spacing;
  g.width = g.height = static_cast<int>(std::lround(2 * half_m / spacing)) + 1;
  g.x_min = -half_m;
  g.y_max = half_m;
  return g;
}

}  // namespace terranav::testing
