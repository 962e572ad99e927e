// GDAL helpers of the terrain module (internal): one-time driver registration with GDAL's
// messages routed to the terranav log, checked opens and band reads.
#pragma once

#include <gdal_priv.h>

#include <memory>
#include <string>

#include "terranav/core/image.h"

namespace terranav::terrain::internal {

struct GdalCloser {
  void operator()(GDALDataset* ds) const { GDALClose(ds); }
};
using GdalDatasetPtr = std::unique_ptr<GDALDataset, GdalCloser>;

void EnsureGdal();
// Opens a raster read-only; throws IoError naming the path and GDAL's message.
std::unique_ptr<GDALDataset> OpenRaster(const std::string& path);
// The offset to apply after the scale: a band offset equal to the body's radius (a PDS shape map
// such as LOLA's LDEM, radius = DN * scale + offset) is dropped, giving heights above the
// reference sphere, as the product's label defines them.
double HeightOffset(GDALDataset& ds, double offset, const std::string& path);
// Band 1 as float metres: nodata and non-finite values -> NaN, scale/offset applied.
Image<float> ReadBand(GDALDataset& ds, const std::string& path);

}  // namespace terranav::terrain::internal
