// GDAL helpers of the terrain module (internal): checked opens of rasters (the DEM reader,
// dem_reader.h, and the pyramid's own level files). Driver registration and the one GDAL error
// handler are terrain::InitGdal (dem_reader.h).
#pragma once

#include <gdal_priv.h>

#include <memory>
#include <string>

namespace terranav::terrain::internal {

struct GdalCloser {
  void operator()(GDALDataset* ds) const { GDALClose(ds); }
};
using GdalDatasetPtr = std::unique_ptr<GDALDataset, GdalCloser>;

// Opens a raster read-only (InitGdal first); throws IoError naming the path and GDAL's message.
std::unique_ptr<GDALDataset> OpenRaster(const std::string& path);

}  // namespace terranav::terrain::internal
