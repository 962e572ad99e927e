// libFuzzer harness: the tile pyramid's index.json reader (terrain/tile_pyramid.h).
#include "fuzz_common.h"
#include "terranav/terrain/tile_pyramid.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  fuzz::Expect([&] {
    const terrain::PyramidIndex ix =
        terrain::PyramidIndexFromJsonText(fuzz::Bytes(data, size), "fuzz/index.json");
    // Every tile the index describes can be asked about (tiles info walks them all).
    size_t present = 0;
    for (const terrain::LevelInfo& li : ix.levels) {
      for (int ty = 0; ty < li.tiles_y; ++ty)
        for (int tx = 0; tx < li.tiles_x; ++tx) present += li.IsPresent(tx, ty);
    }
    volatile size_t sink = present;
    (void)sink;
  });
  return 0;
}
