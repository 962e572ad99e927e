// libFuzzer harness: elevation models through the one GDAL reader (terrain/dem_reader.h) and
// the pyramid built from one (TilePyramid::FromDem), from GDAL's in-memory file system.
#include <cpl_vsi.h>

#include <algorithm>

#include "fuzz_common.h"
#include "terranav/terrain/dem_reader.h"
#include "terranav/terrain/tile_pyramid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  terrain::InitGdal();
  const char* path = "/vsimem/fuzz_dem.tif";
  VSILFILE* f = VSIFileFromMemBuffer(path, const_cast<GByte*>(data), size, FALSE);
  if (f == nullptr) return 0;
  VSIFCloseL(f);
  fuzz::Expect([&] {
    const terrain::DemReader dem(path);
    const terrain::DemInfo& info = dem.info();
    // A corner window, then the whole band where it is small (a header may claim any size).
    dem.ReadHeights(0, 0, std::min(info.width, 64), std::min(info.height, 64));
    if (static_cast<long long>(info.width) * info.height <= 256 * 256) dem.ReadHeights();
  });
  fuzz::Expect([&] {
    const terrain::DemReader probe(path);
    if (static_cast<long long>(probe.info().width) * probe.info().height > 256 * 256) return;
    const auto pyramid = terrain::TilePyramid::FromDem(path, 16, terrain::TileCacheOptions{});
    pyramid->ReadLevel(0);
  });
  VSIUnlink(path);
  return 0;
}
