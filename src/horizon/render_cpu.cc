// CPU horizon ray march: the reference (ref::, every sample of the table decided on its own, the
// contract read literally) and the fast march (fast::, the same samples with maximum-mipmap
// skipping). Contract in internal/render_stages.h.
#include <algorithm>
#include <cmath>
#include <limits>

#include "horizon/internal/render_stages.h"
#include "terranav/core/error.h"

namespace terranav::horizon::internal {

MarchTable BuildMarchTable(const terrain::PyramidIndex& index, const HorizonRenderOptions& o) {
  MarchTable table;
  table.radius_m = o.body_radius_m;
  table.coarsen = o.fixed_step_m == 0;
  const int nl = index.num_levels();
  const double tan_lod = std::tan(o.lod_error_rad);
  std::vector<double> start(static_cast<size_t>(nl), 0.0);
  for (int l = 1; l < nl; ++l) {
    const double e = index.levels[static_cast<size_t>(l)].max_height_error_m;
    start[static_cast<size_t>(l)] =
        std::max(start[static_cast<size_t>(l - 1)],
                 std::isfinite(e) ? e / tan_lod : std::numeric_limits<double>::infinity());
  }
  // A fixed step keeps every sample on one grid k * step whatever the bands.
  if (o.fixed_step_m > 0) {
    for (double& d : start)
      d = std::isfinite(d) ? std::ceil(d / o.fixed_step_m) * o.fixed_step_m : d;
  }
  for (int l = 0; l < nl; ++l) {
    const double d0 = start[static_cast<size_t>(l)];
    const double d1 =
        l + 1 < nl ? start[static_cast<size_t>(l + 1)] : std::numeric_limits<double>::infinity();
    if (!(d0 < d1) || d0 > o.max_range_m) continue;  // empty band
    MarchBand band;
    band.level = l;
    band.start_m = d0;
    band.end_m =
        std::min(d1, std::nextafter(o.max_range_m, std::numeric_limits<double>::infinity()));
    band.step_m = o.fixed_step_m > 0
                      ? o.fixed_step_m
                      : o.step_fraction * index.levels[static_cast<size_t>(l)].spacing_m;
    band.first = static_cast<int>(table.t_m.size());
    band.k0 = table.bands.empty() ? 1 : 0;
    for (int64_t k = band.k0;; ++k) {
      const double t = d0 + static_cast<double>(k) * band.step_m;
      if (!(t < band.end_m)) break;
      table.t_m.push_back(t);
      table.band_of.push_back(static_cast<int>(table.bands.size()));
      TN_CHECK(
          table.t_m.size() < (size_t(1) << 26), InvalidArgument,
          "HorizonRenderOptions: more than 2^26 ray samples; raise step_fraction or fixed_step_m");
    }
    band.count = static_cast<int>(table.t_m.size()) - band.first;
    table.bands.push_back(band);
  }
  const double r = table.radius_m;
  for (double t : table.t_m) {
    if (r > 0) {
      const double phi = t / r;
      const double sh = std::sin(0.5 * phi);
      table.cos_phi.push_back(std::cos(phi));
      table.one_minus_cos.push_back(2.0 * sh * sh);
      table.sin_phi.push_back(std::sin(phi));
    } else {
      table.cos_phi.push_back(1.0);
      table.one_minus_cos.push_back(0.0);
      table.sin_phi.push_back(t);
    }
  }
  return table;
}

ResidentTerrain PinTiles(const terrain::TilePyramid& pyramid, const MarchTable& table,
                         std::span<const double> xs, std::span<const double> ys) {
  const terrain::PyramidIndex& ix = pyramid.index();
  ResidentTerrain rt;
  rt.tile_size = ix.tile_size;
  while ((1 << rt.tile_shift) < ix.tile_size) ++rt.tile_shift;
  rt.x0_m = ix.x0_m;
  rt.y0_m = ix.y0_m;
  const int nl = ix.num_levels();
  // Level l serves the bands of levels <= l (as fallback): pin it out to the end of the last one.
  std::vector<double> reach(static_cast<size_t>(nl), -1.0);
  for (const MarchBand& b : table.bands) {
    for (int l = b.level; l < nl; ++l)
      reach[static_cast<size_t>(l)] = std::max(reach[static_cast<size_t>(l)], b.end_m);
  }
  for (int l = 0; l < nl; ++l) {
    const terrain::LevelInfo& li = ix.levels[static_cast<size_t>(l)];
    ResidentTerrain::Level lv;
    lv.spacing_m = li.spacing_m;
    lv.inv_spacing = 1.0 / li.spacing_m;
    lv.width = li.width;
    lv.height = li.height;
    lv.tiles_x = li.tiles_x;
    lv.tiles_y = li.tiles_y;
    lv.tiles.assign(static_cast<size_t>(li.tiles_x) * li.tiles_y, nullptr);
    const double r = reach[static_cast<size_t>(l)];
    if (r >= 0) {
      const double tile_m = ix.tile_size * li.spacing_m;
      for (size_t k = 0; k < xs.size(); ++k) {
        const int tx0 =
            std::max(0, static_cast<int>(std::floor((xs[k] - r - ix.x0_m) / tile_m)) - 1);
        const int tx1 = std::min(li.tiles_x - 1,
                                 static_cast<int>(std::floor((xs[k] + r - ix.x0_m) / tile_m)) + 1);
        const int ty0 =
            std::max(0, static_cast<int>(std::floor((ix.y0_m - ys[k] - r) / tile_m)) - 1);
        const int ty1 = std::min(li.tiles_y - 1,
                                 static_cast<int>(std::floor((ix.y0_m - ys[k] + r) / tile_m)) + 1);
        for (int ty = ty0; ty <= ty1; ++ty) {
          for (int tx = tx0; tx <= tx1; ++tx) {
            const size_t q = static_cast<size_t>(ty) * li.tiles_x + tx;
            if (lv.tiles[q] != nullptr || !li.IsPresent(tx, ty)) continue;
            std::shared_ptr<const terrain::Tile> tile = pyramid.GetTile(l, tx, ty);
            if (!tile) continue;
            lv.tiles[q] = tile.get();
            rt.keep.push_back(std::move(tile));
          }
        }
      }
    }
    rt.levels.push_back(std::move(lv));
  }
  return rt;
}

namespace {

enum class SampleStatus { kOk, kNoData, kOutside };

struct SampleHit {
  int level = -1;
  const terrain::Tile* tile = nullptr;
  int i = 0, j = 0;  // post indices in the level
};

// Contract step 2. The bilinear arithmetic is written once here for both CPU marches.
inline SampleStatus SampleHeight(const ResidentTerrain& rt, int level, double x, double y,
                                 double* h, SampleHit* hit) {
  const int nl = static_cast<int>(rt.levels.size());
  const int n = rt.tile_size + 1, mask = rt.tile_size - 1;
  bool inside_any = false;
  for (int l = level; l < nl; ++l) {
    const ResidentTerrain::Level& lv = rt.levels[static_cast<size_t>(l)];
    const double fx = (x - rt.x0_m) * lv.inv_spacing;
    const double fy = (rt.y0_m - y) * lv.inv_spacing;
    if (!(fx >= 0 && fy >= 0 && fx < lv.width - 1 && fy < lv.height - 1)) continue;
    inside_any = true;
    const int i = static_cast<int>(fx), j = static_cast<int>(fy);
    const terrain::Tile* tile =
        lv.tiles[static_cast<size_t>(j >> rt.tile_shift) * lv.tiles_x + (i >> rt.tile_shift)];
    if (tile == nullptr) continue;
    const float* p = tile->heights.data() + static_cast<size_t>(j & mask) * n + (i & mask);
    const double ax = fx - i, ay = fy - j;
    const double v =
        (1 - ay) * ((1 - ax) * p[0] + ax * p[1]) + ay * ((1 - ax) * p[n] + ax * p[n + 1]);
    if (std::isnan(v)) continue;
    *h = v;
    hit->level = l;
    hit->tile = tile;
    hit->i = i;
    hit->j = j;
    return SampleStatus::kOk;
  }
  return inside_any ? SampleStatus::kNoData : SampleStatus::kOutside;
}

// tan of the elevation angle of sample s (height h, arc distance t) seen from eye height z0: on a
// sphere of radius r the chord's angle above the local horizontal, on flat ground (r = 0) the
// plain slope. Both marches call it, so that they agree bit for bit.
inline double ElevationTangent(const MarchTable& table, size_t s, double r, double z0, double h,
                               double t) {
  if (r > 0) {
    return ((h - z0) * table.cos_phi[s] - (r + z0) * table.one_minus_cos[s]) /
           ((r + h) * table.sin_phi[s]);
  }
  return (h - z0) / t;
}

// Least height that beats tan-elevation `best` for map distances in [ta, tb] (contract 4).
inline double RequiredHeight(double best, double z0, double ta, double tb, double radius) {
  if (radius <= 0) return best >= 0 ? z0 + best * ta : z0 + best * tb;
  const double phi = std::clamp(-std::atan(best), ta / radius, tb / radius);
  const double sn = std::sin(phi), sh = std::sin(0.5 * phi);
  const double den = std::cos(phi) - best * sn;
  if (den <= 0) return std::numeric_limits<double>::infinity();
  // (R + z0) / den - R without cancelling two radii (the shader does this in float).
  return (z0 + radius * (2.0 * sh * sh + best * sn)) / den;
}

constexpr double kSkipMarginM = 1e-3;

// Index of the first sample of `band` after s with t > t_exit (the band's end at most).
inline int NextSampleAfter(const MarchTable& table, const MarchBand& band, int s, double t_exit) {
  const int band_end = band.first + band.count;
  const int64_t k = static_cast<int64_t>(std::floor((t_exit - band.start_m) / band.step_m)) + 1;
  int next = static_cast<int>(std::clamp<int64_t>(band.first + (k - band.k0), s + 1, band_end));
  while (next < band_end && table.t_m[static_cast<size_t>(next)] <= t_exit) ++next;
  while (next > s + 1 && table.t_m[static_cast<size_t>(next - 1)] > t_exit) --next;
  return next;
}

// The fast march: contract steps 1-4, with runs of samples below the maximum-mipmap bound (4)
// jumped over.
void MarchOneFast(const ResidentTerrain& rt, const MarchTable& table, const Ray& ray, float* elev,
                  float* dist) {
  const double sa = std::sin(ray.azimuth_rad), ca = std::cos(ray.azimuth_rad);
  const double r = table.radius_m;
  const double z0 = ray.z0;
  double best = -std::numeric_limits<double>::infinity(),
         best_t = std::numeric_limits<double>::quiet_NaN();
  bool have = false;
  const int ns = static_cast<int>(table.size());
  const int top_mip = rt.tile_shift;
  int start_mip = 0;
  for (int s = 0; s < ns;) {
    const double t = table.t_m[static_cast<size_t>(s)];
    const MarchBand& band = table.bands[static_cast<size_t>(table.band_of[static_cast<size_t>(s)])];
    const double x = ray.ox + t * sa, y = ray.oy + t * ca;
    double h = 0;
    SampleHit hit;
    const SampleStatus st = SampleHeight(rt, band.level, x, y, &h, &hit);
    if (st == SampleStatus::kOutside) break;
    if (st == SampleStatus::kNoData) {
      ++s;
      continue;
    }
    // Where every level from the band's down to the hit's is absent over the band level's whole
    // tile footprint, the surface there is the hit level's: it is sampled at that level's step
    // (every 2^(hit - band)-th sample of the band; contract 1), and its max mips may be used.
    bool absent = hit.level > band.level;
    double fx0 = -std::numeric_limits<double>::infinity(), fx1 = -fx0, fy0 = fx0, fy1 = fx1;
    for (int l = band.level; l < hit.level && absent; ++l) {
      const ResidentTerrain::Level& lv = rt.levels[static_cast<size_t>(l)];
      const double gx = (x - rt.x0_m) * lv.inv_spacing, gy = (rt.y0_m - y) * lv.inv_spacing;
      if (!(gx >= 0 && gy >= 0 && gx < lv.width - 1 && gy < lv.height - 1)) {
        absent = false;
        break;
      }
      const int ti = static_cast<int>(gx) >> rt.tile_shift,
                tj = static_cast<int>(gy) >> rt.tile_shift;
      if (lv.tiles[static_cast<size_t>(tj) * lv.tiles_x + ti] != nullptr) {
        absent = false;
        break;
      }
      if (l == band.level) {
        const double tm = rt.tile_size * lv.spacing_m;
        fx0 = rt.x0_m + ti * tm;
        fx1 = fx0 + tm;
        fy1 = rt.y0_m - tj * tm;
        fy0 = fy1 - tm;
      }
    }
    if (absent && table.coarsen) {
      const int64_t stride = int64_t(1) << (hit.level - band.level);
      const int64_t k = s - band.first + band.k0;
      if (k % stride != 0) {
        // Not evaluated. The next sample is decided on its own, as in the reference: the level
        // that supplies the height can change inside the band level's tile (no valid posts, or
        // a present tile in between), and there every sample counts (contract 1b).
        ++s;
        continue;
      }
    }
    if (have) {
      const bool allowed = hit.level == band.level || absent;
      if (allowed) {
        const ResidentTerrain::Level& lv = rt.levels[static_cast<size_t>(hit.level)];
        const int ci = hit.i & (rt.tile_size - 1), cj = hit.j & (rt.tile_size - 1);
        const int ti0 = hit.i - ci, tj0 = hit.j - cj;
        bool skipped = false;
        for (int m = std::min(start_mip, top_mip); m >= 0; --m) {
          const int cells = rt.tile_size >> m;
          const int bi = ci >> m, bj = cj >> m;
          const float mx =
              hit.tile->max_mips[static_cast<size_t>(m)][static_cast<size_t>(bj) * cells + bi];
          const double bs = static_cast<double>(1 << m) * lv.spacing_m;
          const double blk_x0 = rt.x0_m + (ti0 + (bi << m)) * lv.spacing_m;
          const double blk_y1 = rt.y0_m - (tj0 + (bj << m)) * lv.spacing_m;
          const double bx0 = std::max(fx0, blk_x0), bx1 = std::min(fx1, blk_x0 + bs);
          const double by0 = std::max(fy0, blk_y1 - bs), by1 = std::min(fy1, blk_y1);
          const double tx_exit = sa > 0   ? (bx1 - ray.ox) / sa
                                 : sa < 0 ? (bx0 - ray.ox) / sa
                                          : std::numeric_limits<double>::infinity();
          const double ty_exit = ca > 0   ? (by1 - ray.oy) / ca
                                 : ca < 0 ? (by0 - ray.oy) / ca
                                          : std::numeric_limits<double>::infinity();
          // A ray along a block edge may compute an exit behind the sample: the sample alone.
          const double t_exit = std::max(t, std::min(std::min(tx_exit, ty_exit), band.end_m));
          if (static_cast<double>(mx) < RequiredHeight(best, z0, t, t_exit, r) - kSkipMarginM) {
            s = NextSampleAfter(table, band, s, t_exit);
            start_mip = m + 1;
            skipped = true;
            break;
          }
        }
        if (skipped) continue;
        start_mip = 0;
      }
    }
    const size_t q = static_cast<size_t>(s);
    const double ratio = ElevationTangent(table, q, r, z0, h, t);
    if (!have || ratio > best) {
      best = ratio;
      best_t = t;
      have = true;
    }
    ++s;
  }
  *elev = have ? static_cast<float>(std::atan(best)) : std::numeric_limits<float>::quiet_NaN();
  *dist = have ? static_cast<float>(best_t) : std::numeric_limits<float>::quiet_NaN();
}

// Contract 1b for one sample: the band's level and every level below the supplying one are absent
// (inside the level, no resident tile) at (x, y), so the surface there is the supplying level's.
inline bool OnlyCoarserDataAt(const ResidentTerrain& rt, int band_level, int supplying_level,
                              double x, double y) {
  if (supplying_level <= band_level) return false;
  for (int l = band_level; l < supplying_level; ++l) {
    const ResidentTerrain::Level& lv = rt.levels[static_cast<size_t>(l)];
    const double gx = (x - rt.x0_m) * lv.inv_spacing, gy = (rt.y0_m - y) * lv.inv_spacing;
    if (!(gx >= 0 && gy >= 0 && gx < lv.width - 1 && gy < lv.height - 1)) return false;
    const int ti = static_cast<int>(gx) >> rt.tile_shift,
              tj = static_cast<int>(gy) >> rt.tile_shift;
    if (lv.tiles[static_cast<size_t>(tj) * lv.tiles_x + ti] != nullptr) return false;
  }
  return true;
}

// The reference march: every sample of the table in order (contract 1), its height (2), whether
// it is evaluated (1b: over coarse data only every 2^(supplying - band level)-th k), and the
// largest num / den, the first one on ties (3). No skipping, no jumps.
void MarchOneReference(const ResidentTerrain& rt, const MarchTable& table, const Ray& ray,
                       float* elev, float* dist) {
  const double sa = std::sin(ray.azimuth_rad), ca = std::cos(ray.azimuth_rad);
  const double r = table.radius_m;
  const double z0 = ray.z0;
  double best = -std::numeric_limits<double>::infinity();
  double best_t = std::numeric_limits<double>::quiet_NaN();
  bool have = false;
  for (size_t s = 0; s < table.size(); ++s) {
    const double t = table.t_m[s];
    const MarchBand& band = table.bands[static_cast<size_t>(table.band_of[s])];
    const double x = ray.ox + t * sa, y = ray.oy + t * ca;
    double h = 0;
    SampleHit hit;
    const SampleStatus st = SampleHeight(rt, band.level, x, y, &h, &hit);
    if (st == SampleStatus::kOutside) break;
    if (st == SampleStatus::kNoData) continue;
    if (table.coarsen && OnlyCoarserDataAt(rt, band.level, hit.level, x, y)) {
      const int64_t k = static_cast<int64_t>(s) - band.first + band.k0;
      if (k % (int64_t(1) << (hit.level - band.level)) != 0) continue;
    }
    const double ratio = ElevationTangent(table, s, r, z0, h, t);
    if (!have || ratio > best) {
      best = ratio;
      best_t = t;
      have = true;
    }
  }
  *elev = have ? static_cast<float>(std::atan(best)) : std::numeric_limits<float>::quiet_NaN();
  *dist = have ? static_cast<float>(best_t) : std::numeric_limits<float>::quiet_NaN();
}

}  // namespace

namespace ref {
void MarchRays(const ResidentTerrain& terrain, const MarchTable& table, std::span<const Ray> rays,
               float* elevation_rad, float* distance_m) {
  for (size_t i = 0; i < rays.size(); ++i) {
    MarchOneReference(terrain, table, rays[i], elevation_rad + i, distance_m + i);
  }
}
}  // namespace ref

namespace fast {
void MarchRays(const ResidentTerrain& terrain, const MarchTable& table, std::span<const Ray> rays,
               float* elevation_rad, float* distance_m) {
  for (size_t i = 0; i < rays.size(); ++i) {
    MarchOneFast(terrain, table, rays[i], elevation_rad + i, distance_m + i);
  }
}
}  // namespace fast

}  // namespace terranav::horizon::internal
