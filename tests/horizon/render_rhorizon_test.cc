// Horizon profiles of real DEMs against GRASS GIS r.horizon: Mt St Helens (USGS DEM, 30 m),
// Vestfold Hills (32 m), NRW 1 m surface model, and the Moon (LOLA LDEM_4 through the tile
// pyramid's local frame, 7.6 km posts), plus smooth synthetic ridges. Several observers each, on
// post centres at ground level plus 1.5 m. GRASS runs in batch mode (grass -c / --exec); the test
// skips visibly without it.
// The assertion is sampler-matched: r.horizon against a replica of its own method (nearest cell,
// one cell per step, its Earth curvature and true directions) on our level-0 posts, every
// direction within float32 rounding. Our reference ray march (bilinear heights at half a post)
// against r.horizon is printed for every DEM and asserted on the smooth ridges only, where the two
// samplers must agree (the bound at the assertion).
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>

#include "terranav/horizon/render.h"
#include "terranav/terrain/tile_pyramid.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kRad2Deg = 180.0 / M_PI;  // r.horizon's rad2deg

bool HaveGrass() { return std::system("command -v grass > /dev/null 2>&1") == 0; }

std::string RunCapture(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  ::pclose(p);
  return out;
}

struct MapPoint {
  double e, n;
};

// r.horizon at every point in one GRASS session: per point, (compass azimuth, degrees) and the
// seconds r.horizon itself took. GRASS 8.2's point mode (coordinates=) returns zeros for part
// of the directions (OSGeo/grass#3288, #3441, fixed in 8.3), so r.horizon runs in raster mode on
// a one-cell region at the observer with a buffer of at least the maximum distance (whole cells,
// see Compare). r.horizon has no observer height: the observer's cell is raised by eye_height_m
// (r.mapcalc), which moves r.horizon's eye (the cell's elevation) and nothing else it samples.
struct GrassResult {
  std::vector<std::pair<double, double>> az_el;
  std::vector<int>
      direction;  // per az_el entry: r.horizon's direction index (counter-clockwise from east)
  double seconds = 0;
};
std::vector<GrassResult> RHorizon(const std::string& dem, const std::vector<MapPoint>& pts,
                                  double res, double eye_height_m, double step_deg,
                                  double max_dist_m, double buffer_m) {
  const std::string dir = testing::TempDir();
  std::ostringstream script;
  script << "#!/bin/sh\nset -e\nr.in.gdal -o --quiet input='" << dem << "' output=dem\n";
  for (size_t k = 0; k < pts.size(); ++k) {
    char c[2048];
    const double e = pts[k].e, n = pts[k].n, h = res / 2;
    std::snprintf(c, sizeof(c),
                  "g.region raster=dem\n"
                  "r.mapcalc --quiet --overwrite expression='obs = if(abs(x() - %.6f) < %.6f && "
                  "abs(y() - %.6f) < %.6f, dem + %g, dem)'\n"
                  "g.region n=%.6f s=%.6f e=%.6f w=%.6f\n"
                  "t0=$(date +%%s.%%N)\n"
                  "r.horizon -d --quiet --overwrite elevation=obs step=%g bufferzone=%.6f "
                  "maxdistance=%.6f output=hz\n"
                  "t1=$(date +%%s.%%N)\n"
                  "echo \"@@ %zu $t0 $t1\"\n"
                  "r.what map=$(g.list raster pattern='hz_*' sep=,) coordinates=%.6f,%.6f\n"
                  "g.remove -f --quiet type=raster pattern='hz_*'\n",
                  e, h, n, h, eye_height_m, n + h, n - h, e + h, e - h, step_deg, buffer_m,
                  max_dist_m, k, e, n);
    script << c;
  }
  const std::string sp = dir + "/run.sh";
  std::ofstream(sp) << script.str();
  std::filesystem::permissions(sp, std::filesystem::perms::owner_all);
  const std::string cmd = "cd '" + dir + "' && grass -c '" + dem + "' -e '" + dir +
                          "/loc' > /dev/null 2>&1 && grass '" + dir + "/loc/PERMANENT' --exec '" +
                          sp + "' 2>/dev/null";
  const std::string out = RunCapture(cmd);
  std::vector<GrassResult> res_out(pts.size());
  std::istringstream in(out);
  std::string line;
  int cur = -1;
  while (std::getline(in, line)) {
    if (line.rfind("@@ ", 0) == 0) {
      size_t k;
      double t0, t1;
      if (std::sscanf(line.c_str(), "@@ %zu %lf %lf", &k, &t0, &t1) == 3 && k < pts.size()) {
        cur = static_cast<int>(k);
        res_out[k].seconds = t1 - t0;
      }
      continue;
    }
    if (cur < 0) continue;
    // e|n||v0|v1|...: direction i * step counter-clockwise from east.
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, '|')) f.push_back(item);
    if (f.size() < 4) continue;
    for (size_t i = 3; i < f.size(); ++i) {
      const double ccw = (i - 3) * step_deg;
      const double az = std::fmod(450.0 - ccw, 360.0);
      if (f[i].empty() || f[i] == "*") continue;
      res_out[cur].az_el.push_back({az, std::stod(f[i])});
      res_out[cur].direction.push_back(static_cast<int>(i - 3));
    }
    cur = -1;
  }
  return res_out;
}

void WriteFloatTiffWithGeo(const std::string& path, const Image<float>& img, double west,
                           double north, double res, int epsg) {
  GDALAllRegister();
  GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
      path.c_str(), img.width(), img.height(), 1, GDT_Float32, nullptr);
  ASSERT_NE(ds, nullptr);
  double gt[6] = {west, res, 0, north, 0, -res};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(epsg);
  ds->SetSpatialRef(&srs);
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, img.width(), img.height(),
                                           const_cast<float*>(img.data()), img.width(),
                                           img.height(), GDT_Float32, 0, 0, nullptr),
            CE_None);
  GDALClose(ds);
}

struct Diffs {
  std::vector<double> abs_deg;
  double Mean() const {
    double s = 0;
    for (double d : abs_deg) s += d;
    return abs_deg.empty() ? NAN : s / abs_deg.size();
  }
  double Median() const {
    std::vector<double> v = abs_deg;
    if (v.empty()) return NAN;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  }
  double Max() const {
    return abs_deg.empty() ? NAN : *std::max_element(abs_deg.begin(), abs_deg.end());
  }
};

// r.horizon's own method, re-implemented on the pyramid's level-0 posts (GRASS GIS r.horizon,
// Huld & Cebecauer 2006), so that the comparison can hold the harness and the data path to a
// tight bound: r.horizon reads the region of the observer's cell buffered by
// `bufferzone` (whole cells here), nodata as -9999 m; per direction it starts at the observer's
// grid point, steps one cell (its `distance` coefficient 1.0) along the direction, and each time
// the step enters a new cell (nearest cell: round the position to a cell centre) takes that
// cell's height at the distance between the two cell centres. The horizon's tangent starts below
// every cell (GRASS 8.2 reports horizons below the horizontal) and is the largest
// (z - z0 - L^2 / 2R) / L, R the Earth's 6371 km hard-wired (also for the Moon: r.horizon has no
// curvature or radius option). It stops outside the region, once the line of sight clears the
// highest cell, or at the first cell at or beyond maxdistance (or beyond the distance at which
// the highest cell subtends 0.5 degrees, if nearer).
// Directions are counter-clockwise from true east: r.horizon finds each one's grid direction by
// moving 1e-4 rad in latitude and longitude from the observer cell's south-west corner and
// projecting back (so in polar stereographic, grid and true north differ by the longitude).
struct RHorizonRegion {
  int cells = 0;  // (2 * buffer + 1) on each side
  double cell_m = 0;
  double west = 0, south = 0;  // map coordinates of the region's corner
  std::vector<float> z;        // row-major from the south, as r.horizon holds it
  float zmax = 0;
  float At(int ci, int cj) const { return z[static_cast<size_t>(cj) * cells + ci]; }
};

float PostHeight(const terrain::TilePyramid& pyr, int i, int j) {
  const terrain::LevelInfo& l0 = pyr.level(0);
  if (i < 0 || j < 0 || i >= l0.width || j >= l0.height) return NAN;
  const int t = pyr.tile_size();
  auto tile = pyr.GetTile(0, i / t, j / t);
  if (!tile) return NAN;
  return tile->heights[static_cast<size_t>(j % t) * (t + 1) + i % t];
}

RHorizonRegion ReadRegion(const terrain::TilePyramid& pyr, const MapPoint& obs, int buffer_cells,
                          double eye_height_m) {
  const terrain::PyramidIndex& ix = pyr.index();
  const double s = pyr.level(0).spacing_m;
  const int io = static_cast<int>(std::lround((pyr.LocalX(obs.e) - ix.x0_m) / s));
  const int jo = static_cast<int>(std::lround((ix.y0_m - pyr.LocalY(obs.n)) / s));
  RHorizonRegion r;
  r.cells = 2 * buffer_cells + 1;
  r.cell_m = s;
  r.west = obs.e - s / 2 - buffer_cells * s;
  r.south = obs.n - s / 2 - buffer_cells * s;
  r.z.resize(static_cast<size_t>(r.cells) * r.cells);
  r.zmax = 1e-20f;  // r.horizon's running maximum starts at a tiny positive value
  for (int cj = 0; cj < r.cells; ++cj) {
    for (int ci = 0; ci < r.cells; ++ci) {
      float h = PostHeight(pyr, io - buffer_cells + ci, jo + buffer_cells - cj);
      if (ci == buffer_cells && cj == buffer_cells)
        h = static_cast<float>(double(h) + eye_height_m);  // r.mapcalc
      if (std::isnan(h)) h = -9999.0f;
      r.z[static_cast<size_t>(cj) * r.cells + ci] = h;
      r.zmax = std::max(r.zmax, h);
    }
  }
  return r;
}

// Grid direction (sin, cos) of true direction `ccw_rad` (counter-clockwise from east) at map
// point (xp, yp), r.horizon's way.
std::pair<double, double> GridDirection(OGRCoordinateTransformation& to_geo,
                                        OGRCoordinateTransformation& to_map, double xp, double yp,
                                        double ccw_rad) {
  double lon = xp, lat = yp;
  to_geo.Transform(1, &lon, &lat);
  lat *= kDeg;
  lon *= kDeg;
  double a = ccw_rad + M_PI / 2;
  if (a >= 2 * M_PI) a -= 2 * M_PI;
  const double dlat = -0.0001 * std::cos(a), dlon = 0.0001 * std::sin(a) / std::cos(lat);
  lat = (lat + dlat) * kRad2Deg;
  lon = (lon + dlon) * kRad2Deg;
  to_map.Transform(1, &lon, &lat);
  const double de = lon - xp, dn = lat - yp, dd = std::sqrt(de * de + dn * dn);
  double sn = dn / dd, cs = de / dd;
  if (std::abs(sn) < 1e-7) sn = 0;
  if (std::abs(cs) < 1e-7) cs = 0;
  return {sn, cs};
}

// Horizon elevation [deg] along grid direction (sn, cs) from the region's centre cell, with
// r.horizon's skipping of 100x100-cell blocks whose highest cell (at least 1e-20 m) is not above
// the line of sight where the ray enters them: the skip stays inside the block, but below the
// horizontal (the line then falls with distance) it can step over a cell that would have raised
// the horizon (without it, 3 % of the St Helens directions differ by up to 2.9 degrees), so it is
// part of the method reproduced here.
double RHorizonReplicaDeg(const RHorizonRegion& r, double sn, double cs, double max_dist_m) {
  constexpr double kEarthR = 6371000.0, kTanHalfDegree = 0.008727, kBlock = 100;
  const int c0 = r.cells / 2, nb = (r.cells + 99) / 100;
  std::vector<float> block(static_cast<size_t>(nb) * nb, 1e-20f);
  for (int cj = 0; cj < r.cells; ++cj)
    for (int ci = 0; ci < r.cells; ++ci) {
      float& b = block[static_cast<size_t>(cj / 100) * nb + ci / 100];
      b = std::max(b, r.At(ci, cj));
    }
  const double s = r.cell_m, inv = 1.0 / s;
  const double step_x = s * cs, step_y = s * sn;
  const double steps_per_block_x = cs != 0 ? kBlock / cs : 32000,
               steps_per_block_y = sn != 0 ? kBlock / sn : 32000;
  const double xg = c0 * s, yg = c0 * s;
  const double z0 = r.At(c0, c0);
  const double max_len = std::min((r.zmax - z0) / kTanHalfDegree, max_dist_m);
  double x = xg, y = yg, tan_h = -std::numeric_limits<double>::infinity();
  int pi = 0, pj = 0;  // r.horizon's previous cell starts at (0, 0)
  int bi = static_cast<int>(std::floor(c0 / kBlock)), bj = bi;
  for (;;) {
    x += step_x;
    y += step_y;
    const double sx = x * inv + 0.5, sy = y * inv + 0.5;
    const int ci = static_cast<int>(sx), cj = static_cast<int>(sy);
    if (ci < 0 || ci >= r.cells || cj < 0 || cj >= r.cells) break;
    if (ci == pi && cj == pj) continue;
    const double dx = xg - ci * s, dy = yg - cj * s;
    const double len = std::sqrt(dx * dx + dy * dy);
    const double curv = 0.5 * len * len * (1.0 / kEarthR);
    const int obi = bi, obj = bj;
    bi = static_cast<int>(std::floor(ci / kBlock));
    bj = static_cast<int>(std::floor(cj / kBlock));
    if ((bi != obi || bj != obj) &&
        block[static_cast<size_t>(bj) * nb + bi] <= z0 + curv + len * tan_h) {
      int skip_x = 32000, skip_y = 32000;
      if (cs > 0)
        skip_x = static_cast<int>(
            std::floor(std::abs((std::ceil(sx / kBlock) - sx / kBlock) * steps_per_block_x)));
      if (cs < 0)
        skip_x = static_cast<int>(
            std::floor(std::abs((std::floor(sx / kBlock) - sx / kBlock) * steps_per_block_x)));
      if (sn > 0)
        skip_y = static_cast<int>(
            std::floor(std::abs((std::ceil(sy / kBlock) - sy / kBlock) * steps_per_block_y)));
      if (sn < 0)
        skip_y = static_cast<int>(
            std::floor(std::abs((std::floor(cj / kBlock) - sy / kBlock) * steps_per_block_y)));
      const int skip = std::min(skip_x, skip_y);
      y += skip * step_y;
      x += skip * step_x;
      continue;
    }
    pi = ci;
    pj = cj;
    const double line = z0 + curv + len * tan_h;
    const double zp = r.At(ci, cj);
    if (line < zp) tan_h = (zp - z0 - curv) / len;
    if (line >= r.zmax || len >= max_len) break;
  }
  return std::atan(tan_h) * kRad2Deg;
}

// Observers at grid fractions, snapped to post centres with data.
std::vector<MapPoint> Observers(const terrain::TilePyramid& pyr,
                                std::initializer_list<std::pair<double, double>> fr) {
  const terrain::PyramidIndex& ix = pyr.index();
  const terrain::LevelInfo& l0 = ix.levels[0];
  std::vector<MapPoint> pts;
  for (auto [fx, fy] : fr) {
    const int i = static_cast<int>(fx * (l0.width - 1)), j = static_cast<int>(fy * (l0.height - 1));
    const double x = ix.x0_m + i * l0.spacing_m, y = ix.y0_m - j * l0.spacing_m;
    if (std::isnan(pyr.HeightAt(x, y))) continue;
    pts.push_back({x + ix.origin_e, y + ix.origin_n});
  }
  return pts;
}

// Per DEM: r.horizon against the replica of its own method on our level-0 posts (asserted), and
// against our reference ray march (bilinear heights at half a post; printed, and asserted on
// smooth terrain only, where `bilinear_median_bound_deg` is finite).
void Compare(const std::string& name, std::shared_ptr<terrain::TilePyramid> pyr,
             const std::string& grass_dem, double max_range_m,
             std::initializer_list<std::pair<double, double>> fractions,
             double bilinear_median_bound_deg = NAN) {
  const std::vector<MapPoint> pts = Observers(*pyr, fractions);
  ASSERT_GE(pts.size(), 2u) << name;
  const double step = 1.0, eye = 1.5;
  const double cell = pyr->level(0).spacing_m;
  // Whole cells of buffer: a fractional one makes GRASS resample the DEM onto a region whose
  // resolution is no longer the cell r.horizon steps by.
  const int buffer_cells = static_cast<int>(std::ceil(max_range_m / cell));
  const auto grass = RHorizon(grass_dem, pts, cell, eye, step, max_range_m, buffer_cells * cell);
  // r.horizon's projection and its latitude/longitude: GRASS 8.2 (on PROJ 6 or later) reaches an
  // Earth datum's latitude/longitude through its shift to WGS 84, so its directions are WGS 84's
  // (on NAD27 the datum's own meridians differ by ~1e-7 rad, enough to move a sample lying that
  // close to a cell boundary into the neighbouring cell); other bodies keep their own sphere.
  GDALAllRegister();
  GDALDataset* ds = GDALDataset::Open(grass_dem.c_str(), GDAL_OF_RASTER);
  ASSERT_NE(ds, nullptr) << grass_dem;
  ASSERT_NE(ds->GetSpatialRef(), nullptr) << grass_dem;
  OGRSpatialReference map_srs(*ds->GetSpatialRef());
  GDALClose(ds);
  std::unique_ptr<OGRSpatialReference> geo_srs(map_srs.CloneGeogCS());
  if (std::abs(map_srs.GetSemiMajor() - 6378137.0) < 10000) {
    ASSERT_EQ(geo_srs->importFromEPSG(4326), OGRERR_NONE);
  }
  map_srs.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  geo_srs->SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  std::unique_ptr<OGRCoordinateTransformation> to_geo(
      OGRCreateCoordinateTransformation(&map_srs, geo_srs.get()));
  std::unique_ptr<OGRCoordinateTransformation> to_map(
      OGRCreateCoordinateTransformation(geo_srs.get(), &map_srs));
  ASSERT_TRUE(to_geo && to_map) << name;

  HorizonRenderOptions o;
  o.body_radius_m =
      kEarthRadiusM;  // r.horizon's curvature (its radius is the Earth's, whatever the body)
  o.max_range_m = max_range_m;
  auto renderer = HorizonRenderer::Create(pyr, o, Backend::kCpuReference);
  Diffs all, far, replica;
  const double far_m = 10 * cell;
  for (size_t k = 0; k < pts.size(); ++k) {
    ASSERT_EQ(grass[k].az_el.size(), 360u) << name << " observer " << k << ": r.horizon gave "
                                           << grass[k].az_el.size() << " directions";
    const RHorizonRegion region = ReadRegion(*pyr, pts[k], buffer_cells, eye);
    const double xp = region.west + buffer_cells * cell, yp = region.south + buffer_cells * cell;
    // Per r.horizon direction: its grid direction (the replica's, and ours as an azimuth clockwise
    // from grid north), the replica's and our reference's horizon.
    const Observer ob{pyr->LocalX(pts[k].e), pyr->LocalY(pts[k].n), eye};
    std::vector<Observer> obs(grass[k].az_el.size(), ob);
    std::vector<double> az_rad;
    Diffs rep, d;
    for (size_t q = 0; q < grass[k].az_el.size(); ++q) {
      const auto [sn, cs] =
          GridDirection(*to_geo, *to_map, xp, yp, (step * kDeg) * grass[k].direction[q]);
      az_rad.push_back(std::atan2(cs, sn));
      rep.abs_deg.push_back(
          std::abs(RHorizonReplicaDeg(region, sn, cs, max_range_m) - grass[k].az_el[q].second));
    }
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<HorizonProfile> p = renderer->ProfilesOver(obs, az_rad, 0.0, 1);
    const double ours_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    for (size_t q = 0; q < grass[k].az_el.size(); ++q) {
      const double ours = p[q].elevation_rad[0] / kDeg, el = grass[k].az_el[q].second;
      if (std::isnan(ours)) continue;
      d.abs_deg.push_back(std::abs(ours - el));
      if (p[q].distance_m[0] >= far_m) far.abs_deg.push_back(std::abs(ours - el));
    }
    replica.abs_deg.insert(replica.abs_deg.end(), rep.abs_deg.begin(), rep.abs_deg.end());
    all.abs_deg.insert(all.abs_deg.end(), d.abs_deg.begin(), d.abs_deg.end());
    std::printf(
        "[ r.horizon ] %s observer %zu (%.1f, %.1f): replica of r.horizon: median %.2e max %.2e "
        "deg; "
        "bilinear reference: mean %.3f median %.3f max %.3f deg over %zu azimuths; r.horizon %.0f "
        "ms, ours %.1f ms\n",
        name.c_str(), k, pts[k].e, pts[k].n, rep.Median(), rep.Max(), d.Mean(), d.Median(), d.Max(),
        d.abs_deg.size(), grass[k].seconds * 1000, ours_ms);
  }
  std::printf(
      "[ r.horizon ] %s replica of r.horizon's sampler: median %.2e max %.2e deg over %zu "
      "directions\n",
      name.c_str(), replica.Median(), replica.Max(), replica.abs_deg.size());
  std::printf(
      "[ r.horizon ] %s bilinear reference, all: mean %.3f median %.3f max %.3f deg (%zu "
      "azimuths)\n",
      name.c_str(), all.Mean(), all.Median(), all.Max(), all.abs_deg.size());
  std::printf(
      "[ r.horizon ] %s bilinear reference, horizon >= 10 posts away: mean %.3f median %.3f max "
      "%.3f deg "
      "(%zu azimuths)\n",
      name.c_str(), far.Mean(), far.Median(), far.Max(), far.abs_deg.size());
  EXPECT_LE(replica.Max(), testing::kRHorizonReplicaDeg) << name << ": every direction";
  // Our sampler differs from r.horizon's (bilinear heights at half a post against the nearest
  // cell at each cell): on smooth terrain the two agree (kRHorizonSmoothBilinearDeg); on rough
  // real terrain they differ by degrees where one catches a ridge the other steps over, so there
  // the numbers above are information only.
  if (std::isfinite(bilinear_median_bound_deg)) {
    ASSERT_GE(far.abs_deg.size(), 20u) << name;
    EXPECT_LT(far.Median(), bilinear_median_bound_deg) << name;
  }
}

class RHorizonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::DataDir().empty())
      GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data";
    if (!HaveGrass())
      GTEST_SKIP()
          << "GRASS GIS not installed (apt-get install grass-core): r.horizon comparison skipped";
  }
};

// The harness and both tools on smooth terrain with a known horizon: Gaussian ridges 500 m east
// (100 m high) and 1200 m north (50 m high) of the observer, 10 m posts.
TEST_F(RHorizonTest, SmoothSyntheticRidgesAgree) {
  const std::string dir = testing::TempDir();
  const double sigma2 = 10000.0;
  const auto h = [&](double x, double y) {
    return 100.0 * std::exp(-(x - 500) * (x - 500) / (2 * sigma2)) +
           50.0 * std::exp(-(y - 1200) * (y - 1200) / (2 * sigma2));
  };
  const int n = 401;  // +-2000 m
  Image<float> img(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      img(i, j) = static_cast<float>(h(-2000 + 10.0 * i, 2000 - 10.0 * j));
  auto pyr = terrain::TilePyramid::FromImage(img, 10, -2000, 2000, 256, {}, "", 500000, 5700000);
  // A GeoTIFF of the same posts for GRASS (UTM 32N, pixel centres on the posts).
  const std::string tif = dir + "/ridges.tif";
  WriteFloatTiffWithGeo(tif, img, 500000 - 2000 - 5, 5700000 + 2000 + 5, 10, 32632);
  Compare("synthetic-ridges", pyr, tif, 1900, {{0.5, 0.5}, {0.45, 0.55}},
          testing::kRHorizonSmoothBilinearDeg);
}

TEST_F(RHorizonTest, MountStHelens) {
  const std::string dem = testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem";
  Compare("st-helens", terrain::TilePyramid::FromDem(dem), dem, 10000,
          {{0.45, 0.5}, {0.3, 0.3}, {0.7, 0.75}});
}

TEST_F(RHorizonTest, VestfoldHills) {
  const std::string dem = testing::DataDir() + "/geotiff-test-data-dems/vestfold.tif";
  Compare("vestfold", terrain::TilePyramid::FromDem(dem), dem, 10000, {{0.5, 0.5}, {0.3, 0.6}});
}

TEST_F(RHorizonTest, Nrw1mSurfaceModel) {
  const std::string dem =
      testing::DataDir() + "/geotiff-test-data-dems/dom1_32_356_5699_1_nw_2020.tif";
  Compare("nrw-1m", terrain::TilePyramid::FromDem(dem), dem, 1500, {{0.5, 0.5}, {0.25, 0.7}});
}

TEST_F(RHorizonTest, MoonThroughTilePyramid) {
  const std::string lbl = testing::DataDir() + "/lro-lola-ldem4-moon/LDEM_4.LBL";
  const std::string dir = testing::TempDir();
  terrain::TilePyramidBuildOptions bo;
  bo.dem_paths = {lbl};
  // 30 W, 10 S in the source's simple cylindrical metres (longitude origin 180).
  bo.has_origin = true;
  bo.origin_e = (-30.0 - 180.0 + 360.0) * kDeg * 1737400;
  bo.origin_n = -10.0 * kDeg * 1737400;
  bo.resolution_m = 7580;
  bo.tile_size = 256;
  bo.max_levels = 1;
  terrain::BuildTilePyramid(bo, dir + "/moon");
  auto pyr = terrain::TilePyramid::Open(dir + "/moon");
  // r.horizon reads the same level-0 GeoTIFF (heights on the pyramid's own posts).
  Compare("moon", pyr, dir + "/moon/level_0.tif", 300000, {{0.5, 0.5}, {0.53, 0.46}});
}

}  // namespace
}  // namespace terranav::horizon
