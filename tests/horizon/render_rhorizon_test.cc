// Horizon profiles of real DEMs against GRASS GIS r.horizon: Mt St Helens (USGS DEM,
// 30 m), Vestfold Hills (32 m), NRW 1 m surface model, and the Moon (LOLA LDEM_4 through the
// tile pyramid's local frame, 7.6 km posts). Several observers each, curvature off in both,
// observers on post centres at ground level (r.horizon's observer is the cell's elevation).
// GRASS runs in batch mode (grass --tmp-location / --exec); the test skips visibly without it.
// Prints mean / median / max absolute differences per DEM; asserts bounds that follow from the
// two samplers (see the comment at the assertions).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include "testing/data.h"
#include "terranav/horizon/render.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::horizon {
namespace {

constexpr double kDeg = M_PI / 180.0;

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
// a one-cell region at the observer with a buffer of the maximum distance. r.horizon has no
// observer height: the observer's cell is raised by eye_height_m (r.mapcalc), which moves
// r.horizon's eye (the cell's elevation) and nothing else it samples.
struct GrassResult {
  std::vector<std::pair<double, double>> az_el;
  double seconds = 0;
};
std::vector<GrassResult> RHorizon(const std::string& dem, const std::vector<MapPoint>& pts, double res,
                                  double eye_height_m, double step_deg, double max_dist_m) {
  const std::string dir = testing::TempDir();
  std::ostringstream script;
  script << "#!/bin/sh\nset -e\nr.in.gdal -o --quiet input='" << dem << "' output=dem\n";
  for (size_t k = 0; k < pts.size(); ++k) {
    char c[2048];
    const double e = pts[k].e, n = pts[k].n, h = res / 2;
    std::snprintf(c, sizeof(c),
                  "g.region raster=dem\n"
                  "r.mapcalc --quiet --overwrite expression='obs = if(abs(x() - %.6f) < %.6f && abs(y() - %.6f) < %.6f, dem + %g, dem)'\n"
                  "g.region n=%.6f s=%.6f e=%.6f w=%.6f\n"
                  "t0=$(date +%%s.%%N)\n"
                  "r.horizon -d --quiet --overwrite elevation=obs step=%g bufferzone=%g maxdistance=%g output=hz\n"
                  "t1=$(date +%%s.%%N)\n"
                  "echo \"@@ %zu $t0 $t1\"\n"
                  "r.what map=$(g.list raster pattern='hz_*' sep=,) coordinates=%.6f,%.6f\n"
                  "g.remove -f --quiet type=raster pattern='hz_*'\n",
                  e, h, n, h, eye_height_m, n + h, n - h, e + h, e - h, step_deg, max_dist_m, max_dist_m, k, e, n);
    script << c;
  }
  const std::string sp = dir + "/run.sh";
  std::ofstream(sp) << script.str();
  std::filesystem::permissions(sp, std::filesystem::perms::owner_all);
  const std::string cmd = "cd '" + dir + "' && grass -c '" + dem + "' -e '" + dir + "/loc' > /dev/null 2>&1 && grass '" +
                          dir + "/loc/PERMANENT' --exec '" + sp + "' 2>/dev/null";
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
    }
    cur = -1;
  }
  return res_out;
}

void WriteFloatTiffWithGeo(const std::string& path, const Image<float>& img, double west, double north, double res,
                           int epsg) {
  GDALAllRegister();
  GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(path.c_str(), img.width(), img.height(), 1,
                                                                           GDT_Float32, nullptr);
  ASSERT_NE(ds, nullptr);
  double gt[6] = {west, res, 0, north, 0, -res};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(epsg);
  ds->SetSpatialRef(&srs);
  ASSERT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, img.width(), img.height(), const_cast<float*>(img.data()),
                                           img.width(), img.height(), GDT_Float32, 0, 0, nullptr),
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
  double Max() const { return abs_deg.empty() ? NAN : *std::max_element(abs_deg.begin(), abs_deg.end()); }
};

// Observers at grid fractions, snapped to post centres with data.
std::vector<MapPoint> Observers(const terrain::TilePyramid& pyr, std::initializer_list<std::pair<double, double>> fr) {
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

void Compare(const std::string& name, std::shared_ptr<terrain::TilePyramid> pyr, const std::string& grass_dem,
             double max_range_m, std::initializer_list<std::pair<double, double>> fractions, double median_bound_deg) {
  const std::vector<MapPoint> pts = Observers(*pyr, fractions);
  ASSERT_GE(pts.size(), 2u) << name;
  const double step = 1.0, eye = 1.5;
  const auto grass = RHorizon(grass_dem, pts, pyr->level(0).spacing_m, eye, step, max_range_m);
  HorizonRenderOptions o;
  o.body_radius_m = 0;
  o.max_range_m = max_range_m;
  o.azimuth_step_rad = step * M_PI / 180.0;
  auto renderer = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  Diffs all, far;
  int below = 0, below_ok = 0;
  const double far_m = 10 * pyr->level(0).spacing_m;
  for (size_t k = 0; k < pts.size(); ++k) {
    ASSERT_EQ(grass[k].az_el.size(), 360u) << name << " observer " << k << ": r.horizon gave " << grass[k].az_el.size()
                                           << " directions";
    const auto t0 = std::chrono::steady_clock::now();
    const HorizonProfile p = renderer->Profile({pyr->LocalX(pts[k].e), pyr->LocalY(pts[k].n), eye});
    const double ours_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    Diffs d;
    for (auto [az, el] : grass[k].az_el) {
      const int i = static_cast<int>(std::lround(az / step)) % 360;
      const double ours = p.elevation_rad[i] / kDeg;
      if (std::isnan(ours)) continue;
      // r.horizon reports no horizon below the horizontal (it starts its search at 0 degrees):
      // there, only check that ours is below it too.
      if (el < 0.01) {
        ++below;
        if (ours < 0.05 + median_bound_deg) ++below_ok;
        continue;
      }
      d.abs_deg.push_back(std::abs(ours - el));
      if (p.distance_m[i] >= far_m) far.abs_deg.push_back(std::abs(ours - el));
    }
    all.abs_deg.insert(all.abs_deg.end(), d.abs_deg.begin(), d.abs_deg.end());
    std::printf("[ r.horizon ] %s observer %zu (%.1f, %.1f): mean %.3f median %.3f max %.3f deg over %zu azimuths; "
                "r.horizon %.0f ms, ours %.1f ms\n",
                name.c_str(), k, pts[k].e, pts[k].n, d.Mean(), d.Median(), d.Max(), d.abs_deg.size(),
                grass[k].seconds * 1000, ours_ms);
  }
  std::printf("[ r.horizon ] %s all: mean %.3f median %.3f max %.3f deg (%zu azimuths above 0; %d of %d below 0 agree)\n",
              name.c_str(), all.Mean(), all.Median(), all.Max(), all.abs_deg.size(), below_ok, below);
  std::printf("[ r.horizon ] %s horizon >= 10 posts away: mean %.3f median %.3f max %.3f deg (%zu azimuths)\n",
              name.c_str(), far.Mean(), far.Median(), far.Max(), far.abs_deg.size());
  // r.horizon steps from the cell centre one cell at a time (nearest-cell heights); we march
  // bilinear heights at half a post. The typical (median) difference is a fraction of the angle
  // one post subtends at the horizon's distance; outliers (max) come from near ridges that one
  // sampler catches and the other steps over.
  // On rough real terrain the two samplers differ by degrees (see the report): the bound is a
  // coarse sanity check on horizons at least 10 posts away; the tight check of the harness and
  // of both tools is the smooth synthetic terrain below.
  if (far.abs_deg.size() >= 20) {
    EXPECT_LT(far.Median(), median_bound_deg) << name;
  }
  EXPECT_GE(below_ok, below * 9 / 10) << name;
}

class RHorizonTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (testing::DataDir().empty()) GTEST_SKIP() << "real data not found: set TERRANAV_DATA_DIR or provide ../shared/data";
    if (!HaveGrass()) GTEST_SKIP() << "GRASS GIS not installed (apt-get install grass-core): r.horizon comparison skipped";
  }
};

// The harness and both tools on smooth terrain with a known horizon: Gaussian ridges 500 m east
// (100 m high) and 1200 m north (50 m high) of the observer, 10 m posts.
TEST_F(RHorizonTest, SmoothSyntheticRidgesAgree) {
  const std::string dir = testing::TempDir();
  const double sigma2 = 10000.0;
  const auto h = [&](double x, double y) {
    return 100.0 * std::exp(-(x - 500) * (x - 500) / (2 * sigma2)) + 50.0 * std::exp(-(y - 1200) * (y - 1200) / (2 * sigma2));
  };
  const int n = 401;  // +-2000 m
  Image<float> img(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) img(i, j) = static_cast<float>(h(-2000 + 10.0 * i, 2000 - 10.0 * j));
  auto pyr = terrain::TilePyramid::FromImage(img, 10, -2000, 2000, 256, {}, "", 500000, 5700000);
  // A GeoTIFF of the same posts for GRASS (UTM 32N, pixel centres on the posts).
  const std::string tif = dir + "/ridges.tif";
  WriteFloatTiffWithGeo(tif, img, 500000 - 2000 - 5, 5700000 + 2000 + 5, 10, 32632);
  Compare("synthetic-ridges", pyr, tif, 1900, {{0.5, 0.5}, {0.45, 0.55}}, 0.05);
}

TEST_F(RHorizonTest, MountStHelens) {
  const std::string dem = testing::DataDir() + "/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem";
  Compare("st-helens", terrain::TilePyramid::FromDem(dem), dem, 10000, {{0.45, 0.5}, {0.3, 0.3}, {0.7, 0.75}}, 2.5);
}

TEST_F(RHorizonTest, VestfoldHills) {
  const std::string dem = testing::DataDir() + "/geotiff-test-data-dems/vestfold.tif";
  Compare("vestfold", terrain::TilePyramid::FromDem(dem), dem, 10000, {{0.5, 0.5}, {0.3, 0.6}}, 2.5);
}

TEST_F(RHorizonTest, Nrw1mSurfaceModel) {
  const std::string dem = testing::DataDir() + "/geotiff-test-data-dems/dom1_32_356_5699_1_nw_2020.tif";
  Compare("nrw-1m", terrain::TilePyramid::FromDem(dem), dem, 1500, {{0.5, 0.5}, {0.25, 0.7}}, 2.5);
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
  Compare("moon", pyr, dir + "/moon/level_0.tif", 300000, {{0.5, 0.5}, {0.53, 0.46}}, 2.5);
}

}  // namespace
}  // namespace terranav::horizon
