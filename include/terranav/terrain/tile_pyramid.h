// Tiled multi-resolution elevation model (after the rover-localization paper: a small
// fine DEM inside a wide coarse one, split into tiles with subsampled levels). Level L has post
// spacing spacing_m(0) * 2^L; every tile stores (T+1)^2 posts (one post of apron, so bilinear
// interpolation never leaves a tile) and a maximum-height mip chain for conservative
// empty-space skipping (Cohen & Shaked 1993; Tevs et al. 2008, "maximum mipmaps").
//
// Local metric frame: x east, y north, z up, metres; local (0, 0) is map point (origin_e,
// origin_n) of the pyramid's CRS. Post (i, j) of level L lies at x = x0_m + i * s_L,
// y = y0_m - j * s_L (row 0 is the northern edge), s_L = spacing of level L.
//
// Stored form (directory): index.json (schema in README.md, "Tile pyramid"), and per level
// level_<L>.tif (tiled float32 GeoTIFF, heights, nodata NaN, sparse: absent tiles are not written)
// and level_<L>_fill.tif (tiled uint8 GeoTIFF: 0 source data, 1 filled from the next coarser
// level, 2 no data). Both are ordinary GDAL rasters (gdalinfo, QGIS, GRASS r.in.gdal).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "terranav/core/image.h"

namespace terranav::terrain {

// Fill flags of a post.
inline constexpr uint8_t kFillSource = 0;   // resampled from a source DEM
inline constexpr uint8_t kFillCoarser = 1;  // source had no data: bilinear from the next level up
inline constexpr uint8_t kFillNoData = 2;   // no data at any level (height NaN)

struct TilePyramidBuildOptions {
  std::vector<std::string> dem_paths;  // >= 1 GDAL-readable DEMs (band 1, metres); finer wins
  bool has_origin = false;             // false: origin = centre of the first DEM
  double origin_e = 0, origin_n = 0;   // map point of local (0, 0), in the first DEM's CRS
                                       // (lon, lat degrees when that CRS is geographic)
  int tile_size = 256;                 // [posts] power of two in [16, 4096]
  double resolution_m = 0;             // level-0 post spacing [m]; 0: the finest source's
  int max_levels = 16;                 // [1, 24]; levels stop once one tile covers the extent
  // Most level-0 posts, checked before any tile is built: the builder holds one level in memory
  // (5 bytes a post), so 2^28 posts (16384 x 16384) are about 1.3 GiB. >= 1.
  double max_posts = 268435456;
  void Validate() const;  // throws InvalidArgument naming field, value and rule
};

struct LevelInfo {
  double spacing_m = 0;       // post spacing of this level
  int width = 0, height = 0;  // [posts]
  int tiles_x = 0, tiles_y = 0;
  // Bound on |h_this(x) - h_finest(x)| over posts with source data of every finer level, [m],
  // accumulated level by level (0 at level 0). The horizon uses it to choose the level by
  // distance (HorizonRenderOptions::lod_error_rad).
  double max_height_error_m = 0;
  std::vector<uint8_t> present;   // tiles_x * tiles_y, 1 where the tile is stored
  std::vector<float> tile_max_m;  // per tile maximum height (NaN where absent)
  std::string file;               // heights GeoTIFF, relative to the directory ("" in memory)
  std::string fill_file;          // fill-flag GeoTIFF
  bool IsPresent(int tx, int ty) const {
    return tx >= 0 && ty >= 0 && tx < tiles_x && ty < tiles_y &&
           present[static_cast<size_t>(ty) * tiles_x + tx] != 0;
  }
};

struct PyramidIndex {
  int format_version = 2;             // index.json: 2 writes units in its keys; 1 is still read
  std::string crs_wkt;                // CRS of the map coordinates ("" for a local frame)
  double origin_e = 0, origin_n = 0;  // map coordinates of local (0, 0)
  int tile_size = 256;
  double x0_m = 0, y0_m = 0;  // local coordinates of post (0, 0) of every level (north-west)
  float min_height_m = 0, max_height_m = 0;
  std::vector<std::string> sources;  // the DEMs it was built from
  std::vector<LevelInfo> levels;
  int num_levels() const { return static_cast<int>(levels.size()); }
};

// One tile: (T+1) x (T+1) posts from post (tx*T, ty*T) of its level; posts beyond the level are
// NaN / kFillNoData. max_mips[k] has (T >> k)^2 cells; cell (i, j) of mip k is the maximum
// height of the posts of cells [i*2^k, (i+1)*2^k) x [j*2^k, (j+1)*2^k) of mip 0 (corners
// included), i.e. an upper bound of the bilinear surface there; +inf where a post is NaN (the
// surface there comes from another level, so the block bounds nothing).
struct Tile {
  int level = 0, tx = 0, ty = 0, size = 0;
  std::vector<float> heights;  // (size+1)^2 row-major, NaN = no data
  std::vector<uint8_t> fill;   // (size+1)^2
  std::vector<std::vector<float>> max_mips;
  size_t bytes() const;
  // Builds max_mips from heights.
  void BuildMaxMips();
};

struct TileCacheOptions {
  size_t host_budget_bytes = size_t(1) << 30;  // host tile cache [bytes]; >= one tile
};

struct TileCacheStats {
  size_t loads = 0, hits = 0, evictions = 0, resident_bytes = 0, resident_tiles = 0;
};

// Builds a pyramid from options.dem_paths into directory out_dir (created; files written
// atomically). Throws InvalidArgument (options, DEMs without overlap, no valid height) or
// IoError (unreadable DEM, unwritable directory). Returns the index it wrote.
PyramidIndex BuildTilePyramid(const TilePyramidBuildOptions& options, const std::string& out_dir);

// A pyramid opened for reading: tiles load lazily into an LRU host cache. Thread-safe.
class TilePyramid {
 public:
  // Opens a directory written by BuildTilePyramid; throws IoError naming the file and field.
  static std::shared_ptr<TilePyramid> Open(const std::string& dir,
                                           const TileCacheOptions& cache = {});
  // One level held in memory, no resampling (the whole DEM at its own resolution): post (0, 0)
  // at local (x0_m, y0_m), spacing_m between posts; NaN = no data. Map CRS and origin are
  // carried for reporting only.
  static std::shared_ptr<TilePyramid> FromImage(ImageView<const float> heights, double spacing_m,
                                                double x0_m, double y0_m, int tile_size = 256,
                                                const TileCacheOptions& cache = {},
                                                const std::string& crs_wkt = "",
                                                double origin_e = 0, double origin_n = 0);
  // A single GDAL DEM with square, north-up pixels, read whole into one level (its own CRS;
  // local (0, 0) = the DEM's centre post). Throws IoError when unreadable or rotated.
  static std::shared_ptr<TilePyramid> FromDem(const std::string& path, int tile_size = 256,
                                              const TileCacheOptions& cache = {});

  ~TilePyramid();
  TilePyramid(const TilePyramid&) = delete;
  TilePyramid& operator=(const TilePyramid&) = delete;

  const PyramidIndex& index() const { return index_; }
  const LevelInfo& level(int l) const { return index_.levels.at(static_cast<size_t>(l)); }
  int num_levels() const { return index_.num_levels(); }
  int tile_size() const { return index_.tile_size; }
  // Null when the tile is absent (or outside the level). Loads it on a miss.
  std::shared_ptr<const Tile> GetTile(int level, int tx, int ty) const;
  TileCacheStats cache_stats() const;

  // Bilinear height at local (x, y): the finest level whose tile there is present; NaN where no
  // data. `out_level` (optional) receives the level used.
  double HeightAt(double x_m, double y_m, int* out_level = nullptr) const;
  // Map <-> local coordinates.
  double LocalX(double map_e) const { return map_e - index_.origin_e; }
  double LocalY(double map_n) const { return map_n - index_.origin_n; }
  // Whole level as one image (posts; NaN no data); for tests and tools. Loads every tile.
  Image<float> ReadLevel(int level) const;

  struct Impl;

 private:
  TilePyramid(PyramidIndex index, std::unique_ptr<Impl> impl);
  PyramidIndex index_;
  std::unique_ptr<Impl> impl_;
};

// Limits index.json is checked against before anything is allocated (README.md, "Tile
// pyramid"): a level's side, 2^30 posts, so that post and tile arithmetic stays within int;
// its tiles, because the index keeps 5 bytes per tile (80 MiB at the limit, where a
// Mars-wide 463 m map in 128-post tiles has 65 thousand); and the levels, since each halves the
// posts and 2^30 posts halve to one tile in 30 steps.
inline constexpr long long kMaxLevelSidePosts = 1ll << 30;
inline constexpr long long kMaxTilesPerLevel = 1ll << 24;
inline constexpr int kMaxPyramidLevels = 32;

// Reads / writes index.json. Throws IoError naming the path, the field and its value for
// anything missing, mistyped, non-finite or out of range, a tile grid that does not follow from
// the level's size, and sizes beyond the limits above.
PyramidIndex ReadPyramidIndex(const std::string& path);
PyramidIndex PyramidIndexFromJsonText(const std::string& text, const std::string& source);
void WritePyramidIndex(const std::string& path, const PyramidIndex& index);

}  // namespace terranav::terrain
