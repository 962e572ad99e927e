// Tile pyramid construction: GDAL warping of every source DEM into one local metric frame, tile
// by tile and level by level (coarsest first), the finest source winning, nodata filled by
// bilinear interpolation of the next coarser level, plus the per-level height-error bound.
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>

#include "terrain/internal/gdal_util.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/terrain/dem_reader.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::terrain {

void TilePyramidBuildOptions::Validate() const {
  TN_OPTIONS_SCOPE("TilePyramidBuildOptions");
  TN_CHECK(!dem_paths.empty(), InvalidArgument,
           "TilePyramidBuildOptions.dem_paths: at least one DEM is needed");
  TN_CHECK_OPTION(tile_size >= 16 && tile_size <= 4096 && (tile_size & (tile_size - 1)) == 0,
                  tile_size, "must be a power of two in [16, 4096]");
  TN_CHECK_OPTION(resolution_m >= 0, resolution_m, "must be >= 0 (0: finest source)");
  TN_CHECK_OPTION_IN(max_levels, 1, 24);
  TN_CHECK_OPTION_GE(max_posts, 1);
  TN_CHECK(!has_origin || (std::isfinite(origin_e) && std::isfinite(origin_n)), InvalidArgument,
           "TilePyramidBuildOptions.origin=" << origin_e << "," << origin_n << ": must be finite");
}

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

struct Source {
  std::string path;
  std::unique_ptr<DemReader> dem;
  GDALDataset* ds = nullptr;  // dem->dataset()
  double bbox[4];             // min x, min y, max x, max y in the target CRS (map coordinates)
  double resolution_m;        // approximate post spacing in the target CRS
  double scale = 1, offset = 0;
};

struct BuiltTile {
  std::vector<float> h;  // (T+1)^2, apron from neighbours once the level is complete
  std::vector<uint8_t> f;
};

std::string Wkt(const OGRSpatialReference& srs) {
  char* w = nullptr;
  srs.exportToWkt(&w);
  std::string s = w ? w : "";
  CPLFree(w);
  return s;
}

// Bounding box of a raster in the target CRS, from a 41x41 grid of points over it (edges alone
// miss the interior of global rasters, whose edges map to the far side of the body).
void TransformedBox(Source& s, const OGRSpatialReference* src_srs,
                    const OGRSpatialReference* dst_srs) {
  double gt[6];
  TN_CHECK(s.ds->GetGeoTransform(gt) == CE_None, IoError,
           s.path << ": no geotransform (not georeferenced)");
  const int w = s.ds->GetRasterXSize(), h = s.ds->GetRasterYSize();
  std::vector<double> xs, ys;
  for (int kj = 0; kj <= 40; ++kj) {
    for (int ki = 0; ki <= 40; ++ki) {
      const double px = ki / 40.0 * w, py = kj / 40.0 * h;
      xs.push_back(gt[0] + px * gt[1] + py * gt[2]);
      ys.push_back(gt[3] + px * gt[4] + py * gt[5]);
    }
  }
  if (src_srs && dst_srs && !src_srs->IsSame(dst_srs)) {
    CPLErrorReset();
    std::unique_ptr<OGRCoordinateTransformation> ct(
        OGRCreateCoordinateTransformation(src_srs, dst_srs));
    TN_CHECK(ct != nullptr, InvalidArgument,
             s.path << ": no coordinate transformation from its CRS to the pyramid's ("
                    << CPLGetLastErrorMsg() << ")");
    std::vector<int> ok(xs.size(), 0);
    ct->Transform(xs.size(), xs.data(), ys.data(), nullptr, ok.data());
    std::vector<double> gx, gy;
    for (size_t k = 0; k < xs.size(); ++k) {
      if (ok[k] && std::isfinite(xs[k]) && std::isfinite(ys[k])) {
        gx.push_back(xs[k]);
        gy.push_back(ys[k]);
      }
    }
    TN_CHECK(gx.size() >= 4, InvalidArgument,
             s.path << ": its extent cannot be transformed into the pyramid's CRS (no overlap)");
    xs = gx;
    ys = gy;
  } else {
    TN_CHECK((src_srs == nullptr) == (dst_srs == nullptr), InvalidArgument,
             s.path << ": has " << (src_srs ? "a CRS" : "no CRS") << " while the first DEM has "
                    << (dst_srs ? "one" : "none"));
  }
  s.bbox[0] = *std::min_element(xs.begin(), xs.end());
  s.bbox[1] = *std::min_element(ys.begin(), ys.end());
  s.bbox[2] = *std::max_element(xs.begin(), xs.end());
  s.bbox[3] = *std::max_element(ys.begin(), ys.end());
  s.resolution_m = std::sqrt((s.bbox[2] - s.bbox[0]) * (s.bbox[3] - s.bbox[1]) / (double(w) * h));
}

// Bilinear sample of a built level at fractional post coordinates; NaN if a corner is missing.
float SampleLevel(const std::map<std::pair<int, int>, BuiltTile>& tiles, int t, int width,
                  int height, double fx, double fy) {
  if (!(fx >= 0 && fy >= 0 && fx <= width - 1 && fy <= height - 1)) return kNaN;
  const int i = std::min(static_cast<int>(fx), width - 2),
            j = std::min(static_cast<int>(fy), height - 2);
  auto it = tiles.find({i / t, j / t});
  if (it == tiles.end()) return kNaN;
  const int n = t + 1, ci = i % t, cj = j % t;
  const float* p = it->second.h.data() + static_cast<size_t>(cj) * n + ci;
  const double ax = fx - i, ay = fy - j;
  return static_cast<float>((1 - ay) * ((1 - ax) * p[0] + ax * p[1]) +
                            ay * ((1 - ax) * p[n] + ax * p[n + 1]));
}

GDALDataset* CreateTiff(const std::string& path, int w, int h, GDALDataType type, int t,
                        const double gt[6], const std::string& wkt) {
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  TN_CHECK(drv != nullptr, IoError, "GDAL has no GTiff driver");
  const std::string bs = std::to_string(t);
  const char* opts[] = {"TILED=YES",
                        nullptr,
                        nullptr,
                        "SPARSE_OK=TRUE",
                        "COMPRESS=DEFLATE",
                        type == GDT_Float32 ? "PREDICTOR=3" : "PREDICTOR=1",
                        "BIGTIFF=IF_SAFER",
                        nullptr};
  const std::string bx = "BLOCKXSIZE=" + bs, by = "BLOCKYSIZE=" + bs;
  opts[1] = bx.c_str();
  opts[2] = by.c_str();
  CPLErrorReset();
  GDALDataset* ds = drv->Create(path.c_str(), w, h, 1, type, const_cast<char**>(opts));
  TN_CHECK(ds != nullptr, IoError,
           path << ": cannot create GeoTIFF (" << CPLGetLastErrorMsg() << ")");
  ds->SetGeoTransform(const_cast<double*>(gt));
  if (!wkt.empty()) ds->SetProjection(wkt.c_str());
  if (type == GDT_Float32) ds->GetRasterBand(1)->SetNoDataValue(std::nan(""));
  return ds;
}

// --- The steps of BuildTilePyramid, in order ---

using TileMap = std::map<std::pair<int, int>, BuiltTile>;

std::vector<Source> OpenSources(const std::vector<std::string>& paths) {
  std::vector<Source> sources;
  for (const std::string& p : paths) {
    Source s;
    s.path = p;
    s.dem = std::make_unique<DemReader>(p);
    s.ds = &s.dem->dataset();
    s.scale = s.dem->info().scale;
    s.offset = s.dem->info().offset_m;  // the body-radius rule applied
    sources.push_back(std::move(s));
  }
  return sources;
}

// The pyramid's map frame: its CRS (none when the first DEM has none) and the map point of local
// (0, 0).
struct TargetFrame {
  std::optional<OGRSpatialReference> srs;
  std::string wkt;
  double origin_e = 0, origin_n = 0;
};

// Target CRS: the first DEM's when projected; a local azimuthal equidistant projection on its
// datum (or body) centred at the origin when geographic; none when it has no CRS.
TargetFrame ChooseTargetFrame(const Source& first, const TilePyramidBuildOptions& options) {
  TargetFrame f;
  const OGRSpatialReference* first_srs = first.ds->GetSpatialRef();
  double origin_e = options.origin_e, origin_n = options.origin_n;
  double gt0[6];
  TN_CHECK(first.ds->GetGeoTransform(gt0) == CE_None, IoError, first.path << ": no geotransform");
  const double centre_e = gt0[0] + 0.5 * first.ds->GetRasterXSize() * gt0[1] +
                          0.5 * first.ds->GetRasterYSize() * gt0[2];
  const double centre_n = gt0[3] + 0.5 * first.ds->GetRasterXSize() * gt0[4] +
                          0.5 * first.ds->GetRasterYSize() * gt0[5];
  if (!options.has_origin) {
    origin_e = centre_e;
    origin_n = centre_n;
  }
  if (first_srs != nullptr) {
    f.srs.emplace(*first_srs);
    f.srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    // Plate carree maps are not metric away from the equator: use a local AEQD for them too.
    const char* method = first_srs->GetAttrValue("PROJECTION");
    const std::string m = method ? method : "";
    const bool equirect = m.find("Equirectangular") != std::string::npos ||
                          m.find("Plate_Carree") != std::string::npos ||
                          m.find("Equidistant_Cylindrical") != std::string::npos;
    if (first_srs->IsProjected() && equirect) {
      OGRSpatialReference geog, proj(*first_srs);
      geog.CopyGeogCSFrom(first_srs);
      geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      proj.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      std::unique_ptr<OGRCoordinateTransformation> ct(
          OGRCreateCoordinateTransformation(&proj, &geog));
      TN_CHECK(
          ct && ct->Transform(1, &origin_e, &origin_n), InvalidArgument,
          first.path << ": origin " << origin_e << "," << origin_n << " has no longitude/latitude");
    }
    if (first_srs->IsGeographic() || equirect) {
      OGRSpatialReference geog;
      geog.CopyGeogCSFrom(first_srs);
      geog.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      OGRSpatialReference aeqd;
      aeqd.CopyGeogCSFrom(first_srs);
      aeqd.SetProjCS("terranav local azimuthal equidistant");
      aeqd.SetAE(origin_n, origin_e, 0, 0);
      aeqd.SetLinearUnits(SRS_UL_METER, 1.0);
      aeqd.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
      f.srs = aeqd;
      origin_e = 0;
      origin_n = 0;
    }
  }
  f.wkt = f.srs ? Wkt(*f.srs) : std::string();
  f.origin_e = origin_e;
  f.origin_n = origin_n;
  return f;
}

// Sets every source's bounding box in the target CRS; returns their union (min x, min y, max x,
// max y). Each DEM must overlap the ones before it.
std::array<double, 4> UnionBox(std::vector<Source>& sources, const OGRSpatialReference* dst_srs) {
  std::array<double, 4> ubox = {0, 0, 0, 0};
  for (size_t k = 0; k < sources.size(); ++k) {
    Source& s = sources[k];
    OGRSpatialReference src_copy;
    const OGRSpatialReference* src_srs = s.ds->GetSpatialRef();
    if (src_srs) {
      src_copy = *src_srs;
      src_copy.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
    }
    TransformedBox(s, src_srs ? &src_copy : nullptr, dst_srs);
    if (k == 0) {
      std::copy(s.bbox, s.bbox + 4, ubox.begin());
    } else {
      const bool overlap =
          s.bbox[0] < ubox[2] && s.bbox[2] > ubox[0] && s.bbox[1] < ubox[3] && s.bbox[3] > ubox[1];
      TN_CHECK(overlap, InvalidArgument,
               s.path << ": does not overlap the DEMs before it (its extent in the pyramid CRS ["
                      << s.bbox[0] << ", " << s.bbox[2] << "] x [" << s.bbox[1] << ", " << s.bbox[3]
                      << "], theirs [" << ubox[0] << ", " << ubox[2] << "] x [" << ubox[1] << ", "
                      << ubox[3] << "])");
      ubox[0] = std::min(ubox[0], s.bbox[0]);
      ubox[1] = std::min(ubox[1], s.bbox[1]);
      ubox[2] = std::max(ubox[2], s.bbox[2]);
      ubox[3] = std::max(ubox[3], s.bbox[3]);
    }
  }
  return ubox;
}

// Level-0 post spacing: the option, or the finest source's.
double LevelZeroSpacing(const TilePyramidBuildOptions& options,
                        const std::vector<Source>& sources) {
  double r0 = options.resolution_m;
  if (r0 == 0) {
    r0 = sources[0].resolution_m;
    for (const Source& s : sources) r0 = std::min(r0, s.resolution_m);
  }
  TN_CHECK(r0 > 0 && std::isfinite(r0), InvalidArgument,
           "tiles build: level-0 post spacing " << r0 << " m is not positive");
  return r0;
}

// The index without heights: frame, sources and the geometry of every level (post (0, 0) on the
// r0 grid of the local frame, north-west corner; levels stop once one tile covers the extent).
PyramidIndex PlanLevels(const TilePyramidBuildOptions& options, const std::vector<Source>& sources,
                        const TargetFrame& frame, const std::array<double, 4>& ubox, double r0) {
  const int t = options.tile_size;
  const double origin_e = frame.origin_e, origin_n = frame.origin_n;
  PyramidIndex ix;
  ix.crs_wkt = frame.wkt;
  ix.origin_e = origin_e;
  ix.origin_n = origin_n;
  ix.tile_size = t;
  ix.x0_m = std::floor((ubox[0] - origin_e) / r0) * r0;
  ix.y0_m = std::ceil((ubox[3] - origin_n) / r0) * r0;
  for (const Source& s : sources) ix.sources.push_back(s.path);
  const double w0 = std::ceil((ubox[2] - origin_e - ix.x0_m) / r0) + 1;
  const double h0 = std::ceil((ix.y0_m - (ubox[1] - origin_n)) / r0) + 1;
  auto count = [](double v) { return static_cast<long long>(std::min(v, 9e18)); };
  TN_CHECK(w0 * h0 <= options.max_posts, InvalidArgument,
           "tiles build: level 0 at " << r0 << " m would have " << count(w0) << "x" << count(h0)
                                      << " = " << count(w0 * h0) << " posts, over the limit of "
                                      << count(options.max_posts)
                                      << " (TilePyramidBuildOptions.max_posts, --max-posts; or a "
                                         "coarser --resolution-m)");
  int w = static_cast<int>(w0), h = static_cast<int>(h0);
  for (int l = 0; l < options.max_levels; ++l) {
    LevelInfo li;
    li.spacing_m = r0 * std::ldexp(1.0, l);
    li.width = std::max(w, 2);
    li.height = std::max(h, 2);
    li.tiles_x = std::max(1, (li.width - 1 + t - 1) / t);
    li.tiles_y = std::max(1, (li.height - 1 + t - 1) / t);
    li.present.assign(static_cast<size_t>(li.tiles_x) * li.tiles_y, 0);
    li.tile_max_m.assign(li.present.size(), kNaN);
    li.file = "level_" + std::to_string(l) + ".tif";
    li.fill_file = "level_" + std::to_string(l) + "_fill.tif";
    ix.levels.push_back(li);
    if (li.tiles_x == 1 && li.tiles_y == 1) break;
    w = (w - 1 + 1) / 2 + 1;
    h = (h - 1 + 1) / 2 + 1;
  }
  return ix;
}

// Sources used at level l of nl, finest first: not upsampled by more than 1.5x; all at the top.
std::vector<int> SourcesForLevel(const std::vector<Source>& sources, int l, int nl,
                                 double spacing_m) {
  std::vector<int> used;
  for (size_t k = 0; k < sources.size(); ++k) {
    if (l == nl - 1 || spacing_m >= sources[k].resolution_m / 1.5)
      used.push_back(static_cast<int>(k));
  }
  std::sort(used.begin(), used.end(),
            [&](int a, int b) { return sources[a].resolution_m < sources[b].resolution_m; });
  return used;
}

// Core posts of tile (tx, ty) of level l from the sources, finest first (a post keeps the first
// valid value), warped by GDAL into a t x t float MEM raster whose pixel centres are the posts.
// Returns whether any post got source data.
bool WarpSourcesIntoTile(std::vector<Source>& sources, const std::vector<int>& used,
                         const PyramidIndex& ix, const TargetFrame& frame, int l, int tx, int ty,
                         BuiltTile& bt) {
  const int t = ix.tile_size, n = t + 1;
  const double s = ix.levels[static_cast<size_t>(l)].spacing_m;
  const std::string& wkt = frame.wkt;
  // Tile core: posts [tx*t, tx*t + t) x [ty*t, ty*t + t) in map coordinates.
  const double e0 = frame.origin_e + ix.x0_m + tx * t * s,
               n0 = frame.origin_n + ix.y0_m - ty * t * s;
  const double e1 = e0 + (t - 1) * s, n1 = n0 - (t - 1) * s;
  bool any = false;
  for (int k : used) {
    Source& src = sources[static_cast<size_t>(k)];
    if (!(src.bbox[0] <= e1 + s && src.bbox[2] >= e0 - s && src.bbox[1] <= n0 + s &&
          src.bbox[3] >= n1 - s))
      continue;
    GDALDriver* mem = GetGDALDriverManager()->GetDriverByName("MEM");
    internal::GdalDatasetPtr dst(mem->Create("", t, t, 1, GDT_Float32, nullptr));
    double gt[6] = {e0 - s / 2, s, 0, n0 + s / 2, 0, -s};
    dst->SetGeoTransform(gt);
    if (!wkt.empty()) dst->SetProjection(wkt.c_str());
    dst->GetRasterBand(1)->SetNoDataValue(std::nan(""));
    dst->GetRasterBand(1)->Fill(std::nan(""));
    const char* resampling = s > 1.5 * src.resolution_m ? "average" : "bilinear";
    const char* argv[] = {"-r",  resampling,          "-dstnodata", "nan",
                          "-wo", "INIT_DEST=NO_DATA", "-q",         nullptr};
    GDALWarpAppOptions* wo = GDALWarpAppOptionsNew(const_cast<char**>(argv), nullptr);
    GDALDatasetH src_h = GDALDataset::ToHandle(src.ds);
    int usage_error = 0;
    CPLErrorReset();
    GDALDatasetH res =
        GDALWarp(nullptr, GDALDataset::ToHandle(dst.get()), 1, &src_h, wo, &usage_error);
    GDALWarpAppOptionsFree(wo);
    TN_CHECK(res != nullptr && !usage_error, IoError,
             src.path << ": GDAL warp into tile (" << tx << ", " << ty << ") of level " << l
                      << " failed (" << CPLGetLastErrorMsg() << ")");
    std::vector<float> buf(static_cast<size_t>(t) * t);
    TN_CHECK(dst->GetRasterBand(1)->RasterIO(GF_Read, 0, 0, t, t, buf.data(), t, t, GDT_Float32, 0,
                                             0, nullptr) == CE_None,
             IoError, "tiles build: cannot read back a warped tile");
    // Warped raw values: GDAL has mapped the source's nodata to NaN; scale and offset follow.
    for (int j = 0; j < t; ++j) {
      for (int i = 0; i < t; ++i) {
        const size_t q = static_cast<size_t>(j) * n + i;
        const float v = buf[static_cast<size_t>(j) * t + i];
        if (!std::isnan(bt.h[q]) || !std::isfinite(v) || std::abs(v) > 1e30f) continue;
        bt.h[q] = static_cast<float>(v * src.scale + src.offset);
        bt.f[q] = kFillSource;
        any = true;
      }
    }
  }
  return any;
}

// Posts of tile (tx, ty) beyond the level stay no data.
void ClearBeyondLevel(const LevelInfo& li, int t, int tx, int ty, BuiltTile& bt) {
  const int n = t + 1;
  for (int j = 0; j < t; ++j) {
    for (int i = 0; i < t; ++i) {
      if (tx * t + i >= li.width || ty * t + j >= li.height) {
        bt.h[static_cast<size_t>(j) * n + i] = kNaN;
        bt.f[static_cast<size_t>(j) * n + i] = kFillNoData;
      }
    }
  }
}

// Fills the gaps of a tile of level li from the next coarser level `up` (bilinear); returns this
// tile's largest deviation from it over posts that have source data.
double FillFromCoarser(const TileMap& coarser, const LevelInfo& li, const LevelInfo& up, int t,
                       int tx, int ty, BuiltTile& bt) {
  const int n = t + 1;
  double dev = 0;
  for (int j = 0; j < t; ++j) {
    for (int i = 0; i < t; ++i) {
      if (tx * t + i >= li.width || ty * t + j >= li.height) continue;
      const size_t q = static_cast<size_t>(j) * n + i;
      const float c =
          SampleLevel(coarser, t, up.width, up.height, (tx * t + i) / 2.0, (ty * t + j) / 2.0);
      if (std::isnan(bt.h[q])) {
        if (!std::isnan(c)) {
          bt.h[q] = c;
          bt.f[q] = kFillCoarser;
        }
      } else if (!std::isnan(c)) {
        dev = std::max(dev, std::abs(double(bt.h[q]) - c));
      }
    }
  }
  return dev;
}

// Aprons from the neighbours (NaN where a neighbour is absent), as a reader will see them.
void FillAprons(TileMap& current, int t) {
  const int n = t + 1;
  for (auto& [key, bt] : current) {
    const auto [tx, ty] = key;
    auto right = current.find({tx + 1, ty}), below = current.find({tx, ty + 1}),
         diag = current.find({tx + 1, ty + 1});
    for (int j = 0; j <= t; ++j) {
      for (int i = 0; i <= t; ++i) {
        if (i < t && j < t) continue;
        const TileMap::iterator src = (i == t && j == t) ? diag : (i == t ? right : below);
        const size_t q = static_cast<size_t>(j) * n + i;
        if (src == current.end()) {
          bt.h[q] = kNaN;
          bt.f[q] = kFillNoData;
        } else {
          const int si = i == t ? 0 : i, sj = j == t ? 0 : j;
          bt.h[q] = src->second.h[static_cast<size_t>(sj) * n + si];
          bt.f[q] = src->second.f[static_cast<size_t>(sj) * n + si];
        }
      }
    }
  }
}

// Writes level l's tiles into its two GeoTIFFs (to temporary names, then renamed), records which
// tiles are present and their maxima in li, and widens [gmin, gmax] by their core posts.
void WriteLevel(TileMap& current, const PyramidIndex& ix, const TargetFrame& frame, int l,
                LevelInfo& li, const std::string& out_dir, const std::string& tmp_suffix,
                float& gmin, float& gmax) {
  const int t = ix.tile_size, n = t + 1;
  const double s = li.spacing_m;
  const double gt[6] = {frame.origin_e + ix.x0_m - s / 2, s, 0,
                        frame.origin_n + ix.y0_m + s / 2, 0, -s};
  const std::string hpath = (std::filesystem::path(out_dir) / li.file).string();
  const std::string fpath = (std::filesystem::path(out_dir) / li.fill_file).string();
  {
    internal::GdalDatasetPtr hds(
        CreateTiff(hpath + tmp_suffix, li.width, li.height, GDT_Float32, t, gt, frame.wkt));
    internal::GdalDatasetPtr fds(
        CreateTiff(fpath + tmp_suffix, li.width, li.height, GDT_Byte, t, gt, frame.wkt));
    for (auto& [key, bt] : current) {
      const auto [tx, ty] = key;
      const int cw = std::min(t, li.width - tx * t), ch = std::min(t, li.height - ty * t);
      float tmax = -std::numeric_limits<float>::infinity();
      for (int j = 0; j <= t; ++j) {
        for (int i = 0; i <= t; ++i) {
          const float v = bt.h[static_cast<size_t>(j) * n + i];
          if (!std::isnan(v)) tmax = std::max(tmax, v);
          if (!std::isnan(v) && i < t && j < t) {
            gmin = std::min(gmin, v);
            gmax = std::max(gmax, v);
          }
        }
      }
      const size_t k = static_cast<size_t>(ty) * li.tiles_x + tx;
      li.present[k] = 1;
      li.tile_max_m[k] = std::isfinite(tmax) ? tmax : kNaN;
      CPLErr e1 = hds->GetRasterBand(1)->RasterIO(
          GF_Write, tx * t, ty * t, cw, ch, bt.h.data(), cw, ch, GDT_Float32, sizeof(float),
          static_cast<GSpacing>(n) * sizeof(float), nullptr);
      CPLErr e2 = fds->GetRasterBand(1)->RasterIO(GF_Write, tx * t, ty * t, cw, ch, bt.f.data(), cw,
                                                  ch, GDT_Byte, 1, n, nullptr);
      TN_CHECK(e1 == CE_None && e2 == CE_None, IoError,
               hpath << ": cannot write tile (" << CPLGetLastErrorMsg() << ")");
    }
  }
  std::error_code ec;
  std::filesystem::rename(hpath + tmp_suffix, hpath, ec);
  TN_CHECK(!ec, IoError, hpath << ": cannot rename into place (" << ec.message() << ")");
  std::filesystem::rename(fpath + tmp_suffix, fpath, ec);
  TN_CHECK(!ec, IoError, fpath << ": cannot rename into place (" << ec.message() << ")");
  TN_LOG(kInfo, "tiles build: level " << l << " (" << s << " m, " << li.width << "x" << li.height
                                      << " posts): " << current.size() << " of "
                                      << li.tiles_x * li.tiles_y << " tiles");
}

}  // namespace

PyramidIndex BuildTilePyramid(const TilePyramidBuildOptions& options, const std::string& out_dir) {
  options.Validate();
  InitGdal();
  std::vector<Source> sources = OpenSources(options.dem_paths);
  const TargetFrame frame = ChooseTargetFrame(sources[0], options);
  const std::array<double, 4> ubox = UnionBox(sources, frame.srs ? &*frame.srs : nullptr);
  const double r0 = LevelZeroSpacing(options, sources);
  PyramidIndex ix = PlanLevels(options, sources, frame, ubox, r0);
  const int nl = ix.num_levels();
  const int t = options.tile_size, n = t + 1;

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  TN_CHECK(std::filesystem::is_directory(out_dir), IoError,
           out_dir << ": cannot create directory (" << ec.message() << ")");
  const std::string tmp_suffix = ".tmp" + std::to_string(::getpid());

  // Coarsest level first: each finer level fills its gaps from the one above.
  TileMap coarser, current;
  float gmin = std::numeric_limits<float>::infinity(), gmax = -gmin;
  std::vector<double> level_error(static_cast<size_t>(nl), 0.0);
  for (int l = nl - 1; l >= 0; --l) {
    LevelInfo& li = ix.levels[static_cast<size_t>(l)];
    const std::vector<int> used = SourcesForLevel(sources, l, nl, li.spacing_m);
    current.clear();
    for (int ty = 0; ty < li.tiles_y; ++ty) {
      for (int tx = 0; tx < li.tiles_x; ++tx) {
        BuiltTile bt;
        bt.h.assign(static_cast<size_t>(n) * n, kNaN);
        bt.f.assign(static_cast<size_t>(n) * n, kFillNoData);
        const bool any = WarpSourcesIntoTile(sources, used, ix, frame, l, tx, ty, bt);
        ClearBeyondLevel(li, t, tx, ty, bt);
        if (!any) continue;
        if (l + 1 < nl) {
          const double dev =
              FillFromCoarser(coarser, li, ix.levels[static_cast<size_t>(l + 1)], t, tx, ty, bt);
          level_error[static_cast<size_t>(l + 1)] =
              std::max(level_error[static_cast<size_t>(l + 1)], dev);
        }
        current[{tx, ty}] = std::move(bt);
      }
    }
    FillAprons(current, t);
    WriteLevel(current, ix, frame, l, li, out_dir, tmp_suffix, gmin, gmax);
    coarser = std::move(current);
    current.clear();
  }
  TN_CHECK(gmin <= gmax, InvalidArgument,
           "tiles build: no valid height in any of the DEMs (nodata everywhere?): "
               << options.dem_paths[0] << (sources.size() > 1 ? " ..." : ""));
  // The per-level bound accumulates: level l may deviate from level 0 by the sum of the steps.
  double acc = 0;
  for (int l = 0; l < nl; ++l) {
    acc += level_error[static_cast<size_t>(l)];
    ix.levels[static_cast<size_t>(l)].max_height_error_m = l == 0 ? 0.0 : acc;
  }
  ix.min_height_m = gmin;
  ix.max_height_m = gmax;
  WritePyramidIndex((std::filesystem::path(out_dir) / "index.json").string(), ix);
  return ix;
}

}  // namespace terranav::terrain
