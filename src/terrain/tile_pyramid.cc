// Tile pyramid reading: index.json, lazy tile loads through GDAL, LRU host cache, max mips.
#include "terranav/terrain/tile_pyramid.h"

#include <gdal_priv.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <list>
#include <mutex>
#include <nlohmann/json.hpp>
#include <unordered_map>

#include "terrain/internal/gdal_util.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/log.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::terrain {

size_t Tile::bytes() const {
  size_t b = heights.size() * sizeof(float) + fill.size();
  for (const auto& m : max_mips) b += m.size() * sizeof(float);
  return b + sizeof(Tile);
}

void Tile::BuildMaxMips() {
  const int t = size;
  const int n = t + 1;
  max_mips.clear();
  std::vector<float> m0(static_cast<size_t>(t) * t);
  const float ninf = -std::numeric_limits<float>::infinity();
  for (int j = 0; j < t; ++j) {
    for (int i = 0; i < t; ++i) {
      float m = ninf;
      for (int dj = 0; dj <= 1; ++dj) {
        for (int di = 0; di <= 1; ++di) {
          const float h = heights[static_cast<size_t>(j + dj) * n + i + di];
          // A cell with a missing corner falls back to coarser data: no bound here.
          m = std::isnan(h) ? std::numeric_limits<float>::infinity() : std::max(m, h);
          if (std::isinf(m) && m > 0) break;
        }
      }
      m0[static_cast<size_t>(j) * t + i] = m;
    }
  }
  max_mips.push_back(std::move(m0));
  for (int w = t / 2; w >= 1; w /= 2) {
    const std::vector<float>& prev = max_mips.back();
    const int pw = w * 2;
    std::vector<float> m(static_cast<size_t>(w) * w);
    for (int j = 0; j < w; ++j) {
      for (int i = 0; i < w; ++i) {
        const size_t a = static_cast<size_t>(2 * j) * pw + 2 * i;
        m[static_cast<size_t>(j) * w + i] =
            std::max(std::max(prev[a], prev[a + 1]), std::max(prev[a + pw], prev[a + pw + 1]));
      }
    }
    max_mips.push_back(std::move(m));
  }
}

namespace {

struct TileKey {
  int level, tx, ty;
  bool operator==(const TileKey& o) const { return level == o.level && tx == o.tx && ty == o.ty; }
};
struct TileKeyHash {
  size_t operator()(const TileKey& k) const {
    return (static_cast<size_t>(k.level) * 73856093u) ^ (static_cast<size_t>(k.tx) * 19349663u) ^
           (static_cast<size_t>(k.ty) * 83492791u);
  }
};

size_t TileBytesFor(int t) {
  Tile probe;
  probe.size = t;
  probe.heights.resize(static_cast<size_t>(t + 1) * (t + 1));
  probe.fill.resize(probe.heights.size());
  size_t b = probe.heights.size() * sizeof(float) + probe.fill.size() + sizeof(Tile);
  for (int w = t; w >= 1; w /= 2) b += static_cast<size_t>(w) * w * sizeof(float);
  return b;
}

}  // namespace

struct TilePyramid::Impl {
  std::string dir;  // empty: in memory
  std::vector<Image<float>> mem_heights;
  std::vector<Image<uint8_t>> mem_fill;
  TileCacheOptions cache_options;

  mutable std::mutex mutex;
  mutable std::list<TileKey> lru;  // front = most recent
  struct Entry {
    std::shared_ptr<const Tile> tile;
    std::list<TileKey>::iterator it;
  };
  mutable std::unordered_map<TileKey, Entry, TileKeyHash> map;
  mutable TileCacheStats stats;
  mutable std::vector<std::unique_ptr<GDALDataset>> height_ds, fill_ds;

  std::shared_ptr<Tile> Load(const PyramidIndex& index, int level, int tx, int ty) const;
};

std::shared_ptr<Tile> TilePyramid::Impl::Load(const PyramidIndex& index, int level, int tx,
                                              int ty) const {
  const LevelInfo& li = index.levels[static_cast<size_t>(level)];
  const int t = index.tile_size;
  const int n = t + 1;
  auto tile = std::make_shared<Tile>();
  tile->level = level;
  tile->tx = tx;
  tile->ty = ty;
  tile->size = t;
  tile->heights.assign(static_cast<size_t>(n) * n, std::numeric_limits<float>::quiet_NaN());
  tile->fill.assign(static_cast<size_t>(n) * n, kFillNoData);
  const int i0 = tx * t, j0 = ty * t;
  const int w = std::min(n, li.width - i0), h = std::min(n, li.height - j0);
  if (w > 0 && h > 0) {
    if (dir.empty()) {
      const Image<float>& hi = mem_heights[static_cast<size_t>(level)];
      const Image<uint8_t>& fi = mem_fill[static_cast<size_t>(level)];
      for (int j = 0; j < h; ++j) {
        for (int i = 0; i < w; ++i) {
          tile->heights[static_cast<size_t>(j) * n + i] = hi(i0 + i, j0 + j);
          tile->fill[static_cast<size_t>(j) * n + i] = fi(i0 + i, j0 + j);
        }
      }
    } else {
      auto& hds = height_ds[static_cast<size_t>(level)];
      auto& fds = fill_ds[static_cast<size_t>(level)];
      const std::string hpath = (std::filesystem::path(dir) / li.file).string();
      const std::string fpath = (std::filesystem::path(dir) / li.fill_file).string();
      if (!hds) hds = internal::OpenRaster(hpath);
      if (!fds) fds = internal::OpenRaster(fpath);
      TN_CHECK(hds->GetRasterXSize() == li.width && hds->GetRasterYSize() == li.height, IoError,
               hpath << ": size " << hds->GetRasterXSize() << "x" << hds->GetRasterYSize()
                     << " differs from index.json levels[" << level << "] " << li.width << "x"
                     << li.height);
      TN_CHECK(fds->GetRasterXSize() == li.width && fds->GetRasterYSize() == li.height, IoError,
               fpath << ": size differs from index.json levels[" << level << "]");
      CPLErr e1 = hds->GetRasterBand(1)->RasterIO(
          GF_Read, i0, j0, w, h, tile->heights.data(), w, h, GDT_Float32, sizeof(float),
          static_cast<GSpacing>(n) * sizeof(float), nullptr);
      CPLErr e2 = fds->GetRasterBand(1)->RasterIO(GF_Read, i0, j0, w, h, tile->fill.data(), w, h,
                                                  GDT_Byte, 1, n, nullptr);
      TN_CHECK(e1 == CE_None && e2 == CE_None, IoError,
               hpath << ": cannot read tile (" << tx << ", " << ty << ") of level " << level << ": "
                     << CPLGetLastErrorMsg());
      // Sparse GeoTIFFs return the nodata value for absent neighbour tiles in the apron.
      for (float& v : tile->heights) {
        if (!std::isfinite(v) || v < -1e30f || v > 1e30f)
          v = std::numeric_limits<float>::quiet_NaN();
      }
      for (size_t k = 0; k < tile->heights.size(); ++k) {
        if (std::isnan(tile->heights[k])) tile->fill[k] = kFillNoData;
      }
    }
  }
  tile->BuildMaxMips();
  return tile;
}

TilePyramid::TilePyramid(PyramidIndex index, std::unique_ptr<Impl> impl)
    : index_(std::move(index)), impl_(std::move(impl)) {
  const size_t one = TileBytesFor(index_.tile_size);
  TN_CHECK(impl_->cache_options.host_budget_bytes >= one, InvalidArgument,
           "TileCacheOptions.host_budget_bytes="
               << impl_->cache_options.host_budget_bytes << ": smaller than one tile of "
               << index_.tile_size << " posts (" << one << " bytes)");
  impl_->height_ds.resize(index_.levels.size());
  impl_->fill_ds.resize(index_.levels.size());
}

TilePyramid::~TilePyramid() = default;

std::shared_ptr<const Tile> TilePyramid::GetTile(int level, int tx, int ty) const {
  if (level < 0 || level >= num_levels()) return nullptr;
  const LevelInfo& li = index_.levels[static_cast<size_t>(level)];
  if (!li.IsPresent(tx, ty)) return nullptr;
  std::lock_guard<std::mutex> lock(impl_->mutex);
  const TileKey key{level, tx, ty};
  auto found = impl_->map.find(key);
  if (found != impl_->map.end()) {
    impl_->lru.splice(impl_->lru.begin(), impl_->lru, found->second.it);
    ++impl_->stats.hits;
    return found->second.tile;
  }
  std::shared_ptr<const Tile> tile = impl_->Load(index_, level, tx, ty);
  ++impl_->stats.loads;
  const size_t bytes = tile->bytes();
  while (!impl_->lru.empty() &&
         impl_->stats.resident_bytes + bytes > impl_->cache_options.host_budget_bytes) {
    const TileKey victim = impl_->lru.back();
    impl_->lru.pop_back();
    auto v = impl_->map.find(victim);
    impl_->stats.resident_bytes -= v->second.tile->bytes();
    impl_->map.erase(v);
    ++impl_->stats.evictions;
  }
  impl_->lru.push_front(key);
  impl_->map.emplace(key, Impl::Entry{tile, impl_->lru.begin()});
  impl_->stats.resident_bytes += bytes;
  impl_->stats.resident_tiles = impl_->map.size();
  return tile;
}

TileCacheStats TilePyramid::cache_stats() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  TileCacheStats s = impl_->stats;
  s.resident_tiles = impl_->map.size();
  return s;
}

double TilePyramid::HeightAt(double x_m, double y_m, int* out_level) const {
  const int t = index_.tile_size;
  for (int l = 0; l < num_levels(); ++l) {
    const LevelInfo& li = index_.levels[static_cast<size_t>(l)];
    const double fx = (x_m - index_.x0_m) / li.spacing_m;
    const double fy = (index_.y0_m - y_m) / li.spacing_m;
    if (!(fx >= 0 && fy >= 0 && fx <= li.width - 1 && fy <= li.height - 1)) continue;
    const int i = std::min(static_cast<int>(fx), std::max(li.width - 2, 0));
    const int j = std::min(static_cast<int>(fy), std::max(li.height - 2, 0));
    auto tile = GetTile(l, i / t, j / t);
    if (!tile) continue;
    const int ci = i - (i / t) * t, cj = j - (j / t) * t;
    const int n = t + 1;
    const float* p = tile->heights.data() + static_cast<size_t>(cj) * n + ci;
    const double ax = fx - i, ay = fy - j;
    const double h =
        (1 - ay) * ((1 - ax) * p[0] + ax * p[1]) + ay * ((1 - ax) * p[n] + ax * p[n + 1]);
    if (std::isnan(h)) continue;
    if (out_level) *out_level = l;
    return h;
  }
  if (out_level) *out_level = -1;
  return std::numeric_limits<double>::quiet_NaN();
}

Image<float> TilePyramid::ReadLevel(int level) const {
  TN_CHECK(level >= 0 && level < num_levels(), InvalidArgument,
           "TilePyramid::ReadLevel: level=" << level << " outside [0, " << num_levels() << ")");
  const LevelInfo& li = index_.levels[static_cast<size_t>(level)];
  Image<float> out(li.width, li.height, 1, std::numeric_limits<float>::quiet_NaN());
  const int t = index_.tile_size;
  for (int ty = 0; ty < li.tiles_y; ++ty) {
    for (int tx = 0; tx < li.tiles_x; ++tx) {
      auto tile = GetTile(level, tx, ty);
      if (!tile) continue;
      for (int j = 0; j < t && ty * t + j < li.height; ++j) {
        for (int i = 0; i < t && tx * t + i < li.width; ++i) {
          out(tx * t + i, ty * t + j) = tile->heights[static_cast<size_t>(j) * (t + 1) + i];
        }
      }
    }
  }
  return out;
}

std::shared_ptr<TilePyramid> TilePyramid::Open(const std::string& dir,
                                               const TileCacheOptions& cache) {
  const std::string index_path = (std::filesystem::path(dir) / "index.json").string();
  PyramidIndex index = ReadPyramidIndex(index_path);
  auto impl = std::make_unique<Impl>();
  impl->dir = dir;
  impl->cache_options = cache;
  InitGdal();
  for (const LevelInfo& li : index.levels) {
    for (const std::string& f : {li.file, li.fill_file}) {
      const auto p = std::filesystem::path(dir) / f;
      TN_CHECK(std::filesystem::is_regular_file(p), IoError,
               index_path << ": level file " << p.string() << " does not exist");
    }
  }
  return std::shared_ptr<TilePyramid>(new TilePyramid(std::move(index), std::move(impl)));
}

std::shared_ptr<TilePyramid> TilePyramid::FromImage(ImageView<const float> heights,
                                                    double spacing_m, double x0_m, double y0_m,
                                                    int tile_size, const TileCacheOptions& cache,
                                                    const std::string& crs_wkt, double origin_e,
                                                    double origin_n) {
  TN_CHECK(heights.width() >= 2 && heights.height() >= 2, InvalidArgument,
           "TilePyramid::FromImage: heights " << heights.width() << "x" << heights.height()
                                              << ": need at least 2x2 posts");
  TN_CHECK(spacing_m > 0 && std::isfinite(spacing_m), InvalidArgument,
           "TilePyramid::FromImage: spacing_m=" << spacing_m << ": must be > 0");
  TN_CHECK(tile_size >= 16 && tile_size <= 4096 && (tile_size & (tile_size - 1)) == 0,
           InvalidArgument,
           "TilePyramid::FromImage: tile_size=" << tile_size
                                                << ": must be a power of two in [16, 4096]");
  PyramidIndex index;
  index.crs_wkt = crs_wkt;
  index.origin_e = origin_e;
  index.origin_n = origin_n;
  index.tile_size = tile_size;
  index.x0_m = x0_m;
  index.y0_m = y0_m;
  LevelInfo li;
  li.spacing_m = spacing_m;
  li.width = heights.width();
  li.height = heights.height();
  li.tiles_x = (li.width - 1 + tile_size - 1) / tile_size;
  li.tiles_y = (li.height - 1 + tile_size - 1) / tile_size;
  li.tiles_x = std::max(li.tiles_x, 1);
  li.tiles_y = std::max(li.tiles_y, 1);
  li.present.assign(static_cast<size_t>(li.tiles_x) * li.tiles_y, 0);
  li.tile_max_m.assign(li.present.size(), std::numeric_limits<float>::quiet_NaN());
  auto impl = std::make_unique<Impl>();
  impl->cache_options = cache;
  Image<float> h = Image<float>::FromView(heights);
  Image<uint8_t> f(li.width, li.height, 1, kFillSource);
  float mn = std::numeric_limits<float>::infinity(), mx = -mn;
  for (int j = 0; j < li.height; ++j) {
    for (int i = 0; i < li.width; ++i) {
      float& v = h(i, j);
      if (!std::isfinite(v)) {
        v = std::numeric_limits<float>::quiet_NaN();
        f(i, j) = kFillNoData;
        continue;
      }
      mn = std::min(mn, v);
      mx = std::max(mx, v);
      const int tx = std::min(i / tile_size, li.tiles_x - 1),
                ty = std::min(j / tile_size, li.tiles_y - 1);
      const size_t k = static_cast<size_t>(ty) * li.tiles_x + tx;
      li.present[k] = 1;
      li.tile_max_m[k] = std::isnan(li.tile_max_m[k]) ? v : std::max(li.tile_max_m[k], v);
    }
  }
  TN_CHECK(mn <= mx, InvalidArgument, "TilePyramid::FromImage: no valid height (all NaN)");
  index.min_height_m = mn;
  index.max_height_m = mx;
  index.levels.push_back(std::move(li));
  impl->mem_heights.push_back(std::move(h));
  impl->mem_fill.push_back(std::move(f));
  return std::shared_ptr<TilePyramid>(new TilePyramid(std::move(index), std::move(impl)));
}

std::shared_ptr<TilePyramid> TilePyramid::FromDem(const std::string& path, int tile_size,
                                                  const TileCacheOptions& cache) {
  const DemReader reader(path);
  GDALDataset* ds = &reader.dataset();
  double gt[6];
  TN_CHECK(ds->GetGeoTransform(gt) == CE_None, IoError, path << ": no geotransform");
  TN_CHECK(gt[2] == 0 && gt[4] == 0 && gt[1] > 0 && gt[5] < 0, IoError,
           path << ": pixels are rotated or not north-up (geotransform " << gt[1] << ", " << gt[2]
                << ", " << gt[4] << ", " << gt[5]
                << "); build a pyramid with `terranav tiles build`");
  TN_CHECK(std::abs(gt[1] + gt[5]) <= 1e-6 * gt[1], IoError,
           path << ": pixels are not square (" << gt[1] << " x " << -gt[5]
                << "); build a pyramid with `terranav tiles build`");
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  TN_CHECK(
      srs == nullptr || !srs->IsGeographic(), IoError,
      path << ": geographic CRS (degrees); build a metric pyramid with `terranav tiles build`");
  TN_CHECK(reader.info().width >= 2 && reader.info().height >= 2, IoError,
           path << ": raster " << reader.info().width << "x" << reader.info().height
                << " is too small (need 2x2)");
  const Image<double> heights = reader.ReadHeights();
  Image<float> h(heights.width(), heights.height());
  for (int y = 0; y < h.height(); ++y) {
    for (int x = 0; x < h.width(); ++x)
      h(x, y) = static_cast<float>(heights(x, y));  // NaN stays NaN
  }
  std::string wkt;
  if (srs) {
    char* w = nullptr;
    srs->exportToWkt(&w);
    wkt = w ? w : "";
    CPLFree(w);
  }
  const double spacing = gt[1];
  // Posts at pixel centres; local (0, 0) at the centre post.
  const int ci = h.width() / 2, cj = h.height() / 2;
  const double origin_e = gt[0] + (ci + 0.5) * gt[1];
  const double origin_n = gt[3] + (cj + 0.5) * gt[5];
  return FromImage(h, spacing, -ci * spacing, cj * spacing, tile_size, cache, wkt, origin_e,
                   origin_n);
}

// --- index.json ---

namespace {

// A value of index.json with its dotted path, for messages that name the file, field and value.
struct IndexField {
  const nlohmann::json& value;
  const std::string& file;
  std::string path;

  [[noreturn]] void Fail(const std::string& what) const {
    std::string text = value.dump();
    if (text.size() > 80) text = text.substr(0, 77) + "...";
    TN_THROW(IoError, file << ": field '" << (path.empty() ? "(root)" : path) << "' = " << text
                           << ": " << what);
  }
  bool Has(const char* key) const { return value.is_object() && value.contains(key); }
  IndexField operator[](const std::string& key) const {
    if (!value.is_object()) Fail("expected an object");
    auto it = value.find(key);
    const std::string child = path.empty() ? key : path + "." + key;
    TN_CHECK(it != value.end(), IoError, file << ": missing field '" << child << "'");
    return IndexField{*it, file, child};
  }
  size_t ArraySize() const {
    if (!value.is_array()) Fail("expected an array");
    return value.size();
  }
  IndexField At(size_t i) const {
    if (i >= ArraySize()) Fail("expected at least " + std::to_string(i + 1) + " elements");
    return IndexField{value[i], file, path + "[" + std::to_string(i) + "]"};
  }
  double Number() const {
    if (!value.is_number()) Fail("expected a number");
    const double d = value.get<double>();
    if (!std::isfinite(d)) Fail("must be finite");
    return d;
  }
  // A height or height bound [m], stored as float: beyond float's range is not a height.
  float Height() const {
    const double d = Number();
    if (std::abs(d) > 1e30) Fail("must be within +-1e30 m");
    return static_cast<float>(d);
  }
  long long Int(long long lo, long long hi) const {
    if (!value.is_number_integer()) Fail("expected an integer");
    if (value.is_number_unsigned() && value.get<unsigned long long>() > (1ull << 62))
      Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    const long long v = value.get<long long>();
    if (v < lo || v > hi)
      Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return v;
  }
  std::string String() const {
    if (!value.is_string()) Fail("expected a string");
    return value.get<std::string>();
  }
  // A level file: a path relative to the pyramid's folder.
  std::string RelativePath() const {
    const std::string s = String();
    if (s.empty() || std::filesystem::path(s).is_absolute())
      Fail("expected a file name relative to the pyramid's folder");
    return s;
  }
};

}  // namespace

PyramidIndex ReadPyramidIndex(const std::string& path) {
  return PyramidIndexFromJsonText(ReadFileToString(path), path);
}

PyramidIndex PyramidIndexFromJsonText(const std::string& text, const std::string& path) {
  const nlohmann::json j = ParseJsonText(text, path);
  const IndexField root{j, path, ""};
  PyramidIndex ix;
  ix.format_version = static_cast<int>(root["format_version"].Int(1, 2));
  // Version 2 names its quantities with their units (README.md, "Naming rule"); version 1,
  // the previous release's, is still read.
  const bool v1 = ix.format_version == 1;
  ix.crs_wkt = root["crs_wkt"].String();
  const IndexField origin = root[v1 ? "origin" : "origin_en_m"];
  ix.origin_e = origin.At(0).Number();
  ix.origin_n = origin.At(1).Number();
  const IndexField tile_size = root[v1 ? "tile_size" : "tile_size_posts"];
  ix.tile_size = static_cast<int>(tile_size.Int(16, 4096));
  if ((ix.tile_size & (ix.tile_size - 1)) != 0) tile_size.Fail("must be a power of two");
  const IndexField post0 = root["post0_local_m"];
  ix.x0_m = post0.At(0).Number();
  ix.y0_m = post0.At(1).Number();
  const IndexField range = root["height_range_m"];
  ix.min_height_m = range.At(0).Height();
  ix.max_height_m = range.At(1).Height();
  if (!(ix.min_height_m <= ix.max_height_m)) range.Fail("expected [minimum, maximum]");
  const IndexField sources = root["sources"];
  for (size_t i = 0; i < sources.ArraySize(); ++i) ix.sources.push_back(sources.At(i).String());
  const IndexField levels = root["levels"];
  const size_t num_levels = levels.ArraySize();
  if (num_levels == 0 || num_levels > static_cast<size_t>(kMaxPyramidLevels))
    levels.Fail("must hold 1 to " + std::to_string(kMaxPyramidLevels) + " levels");
  const int t = ix.tile_size;
  for (size_t l = 0; l < num_levels; ++l) {
    const IndexField o = levels.At(l);
    LevelInfo li;
    li.spacing_m = o["spacing_m"].Number();
    if (!(li.spacing_m > 0)) o["spacing_m"].Fail("must be > 0");
    const IndexField size = o["size_posts"];
    li.width = static_cast<int>(size.At(0).Int(2, kMaxLevelSidePosts));
    li.height = static_cast<int>(size.At(1).Int(2, kMaxLevelSidePosts));
    // The tile grid follows from the size (tiles of t x t cells, t + 1 posts with the apron).
    const int want_x = static_cast<int>(std::max(1ll, (li.width - 1ll + t - 1) / t));
    const int want_y = static_cast<int>(std::max(1ll, (li.height - 1ll + t - 1) / t));
    const IndexField tiles = o["tiles"];
    li.tiles_x = static_cast<int>(tiles.At(0).Int(1, kMaxLevelSidePosts));
    li.tiles_y = static_cast<int>(tiles.At(1).Int(1, kMaxLevelSidePosts));
    if (li.tiles_x != want_x || li.tiles_y != want_y) {
      tiles.Fail("expected [" + std::to_string(want_x) + ", " + std::to_string(want_y) +
                 "] for size_posts [" + std::to_string(li.width) + ", " +
                 std::to_string(li.height) + "] and " + std::to_string(t) + "-post tiles");
    }
    const long long num_tiles = static_cast<long long>(li.tiles_x) * li.tiles_y;
    if (num_tiles > kMaxTilesPerLevel) {
      size.Fail(std::to_string(li.tiles_x) + " x " + std::to_string(li.tiles_y) +
                " tiles: more than the limit of " + std::to_string(kMaxTilesPerLevel) +
                " tiles per level");
    }
    li.max_height_error_m = o["max_height_error_m"].Number();
    if (!(li.max_height_error_m >= 0)) o["max_height_error_m"].Fail("must be >= 0");
    li.file = o["heights"].RelativePath();
    li.fill_file = o["fill"].RelativePath();
    li.present.assign(static_cast<size_t>(num_tiles), 0);
    li.tile_max_m.assign(li.present.size(), std::numeric_limits<float>::quiet_NaN());
    const IndexField present = o["present_tiles"];
    for (size_t k = 0; k < present.ArraySize(); ++k) {
      const IndexField e = present.At(k);
      if (e.ArraySize() != 3) e.Fail("expected [tx, ty, maximum height in m or null]");
      const int tx = static_cast<int>(e.At(0).Int(0, li.tiles_x - 1));
      const int ty = static_cast<int>(e.At(1).Int(0, li.tiles_y - 1));
      const size_t idx = static_cast<size_t>(ty) * li.tiles_x + tx;
      li.present[idx] = 1;
      li.tile_max_m[idx] =
          e.At(2).value.is_null() ? std::numeric_limits<float>::quiet_NaN() : e.At(2).Height();
    }
    ix.levels.push_back(std::move(li));
  }
  return ix;
}

void WritePyramidIndex(const std::string& path, const PyramidIndex& ix) {
  nlohmann::json j;
  j["format_version"] = ix.format_version;
  j["crs_wkt"] = ix.crs_wkt;
  j["origin_en_m"] = {ix.origin_e, ix.origin_n};
  j["tile_size_posts"] = ix.tile_size;
  j["post0_local_m"] = {ix.x0_m, ix.y0_m};
  j["height_range_m"] = {ix.min_height_m, ix.max_height_m};
  j["sources"] = ix.sources;
  j["levels"] = nlohmann::json::array();
  for (const LevelInfo& li : ix.levels) {
    nlohmann::json o;
    o["spacing_m"] = li.spacing_m;
    o["size_posts"] = {li.width, li.height};
    o["tiles"] = {li.tiles_x, li.tiles_y};
    o["max_height_error_m"] = li.max_height_error_m;
    o["heights"] = li.file;
    o["fill"] = li.fill_file;
    o["present_tiles"] = nlohmann::json::array();
    for (int ty = 0; ty < li.tiles_y; ++ty) {
      for (int tx = 0; tx < li.tiles_x; ++tx) {
        const size_t k = static_cast<size_t>(ty) * li.tiles_x + tx;
        if (!li.present[k]) continue;
        const float m = li.tile_max_m[k];
        o["present_tiles"].push_back(
            {tx, ty, std::isnan(m) ? nlohmann::json() : nlohmann::json(m)});
      }
    }
    j["levels"].push_back(o);
  }
  WriteFileAtomic(path, j.dump(1) + "\n");
}

}  // namespace terranav::terrain
