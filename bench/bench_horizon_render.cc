// Horizon rendering: GRASS r.horizon (whole command, as users run it), the CPU reference, the
// fast CPU path and Vulkan, in one process on the same DEMs and observers.
//  - "nrw": the 1000x1000 NRW 1 m surface model, as one level (r.horizon's input too);
//  - "twolevel": the rover-localization paper's setup from real data: the central 800 x 800 m of
//  the
//    NRW 1 m model inside a 10 x 10 km, 9 m model made from the Vestfold Hills DEM (32 m,
//    resampled, placed around the NRW tile and offset to its mean height), built with
//    BuildTilePyramid (tile 256).
// Profiles: 360 degrees at 0.1, 10 km, Mars curvature; camera curves: 1388 x 1038, 3.5 mm lens
// (fx = 543 px), poses around the centre. Ratios are printed at the end.
#include <benchmark/benchmark.h>
#include <gdal_priv.h>
#include <gdal_utils.h>
#include <ogr_spatialref.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>

#include "bench_common.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/horizon/render.h"
#ifdef TERRANAV_HORIZON_RASTER
#include "terranav/horizon/render_raster.h"
#endif
#include "terranav/terrain/tile_pyramid.h"

namespace terranav {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::string DataDir() {
  if (const char* e = std::getenv("TERRANAV_DATA_DIR")) return e;
  return std::string(TERRANAV_SOURCE_DIR) + "/../shared/data";
}
std::string WorkDir() {
  static std::string dir = [] {
    const std::string d = (std::filesystem::temp_directory_path() /
                           ("terranav-bench-horizon-" + std::to_string(::getpid())))
                              .string();
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}
std::string NrwPath() {
  return DataDir() + "/geotiff-test-data-dems/dom1_32_356_5699_1_nw_2020.tif";
}

std::map<std::string, double>& Results() {
  static std::map<std::string, double> r;
  return r;
}

// The two-level pyramid directory (built once).
std::string TwoLevelDir() {
  static std::string dir;
  if (!dir.empty()) return dir;
  GDALAllRegister();
  const std::string work = WorkDir();
  // Fine: central 800 x 800 posts of the NRW tile.
  {
    const char* argv[] = {"-srcwin", "100", "100", "800", "800", "-q", nullptr};
    GDALTranslateOptions* o = GDALTranslateOptionsNew(const_cast<char**>(argv), nullptr);
    GDALDatasetH src = GDALOpen(NrwPath().c_str(), GA_ReadOnly);
    GDALDatasetH out = GDALTranslate((work + "/fine.tif").c_str(), src, o, nullptr);
    GDALClose(out);
    GDALClose(src);
    GDALTranslateOptionsFree(o);
  }
  // Coarse: 320 x 320 Vestfold pixels (32 m), re-georeferenced around the NRW tile in EPSG:25832
  // and offset to NRW's mean height, then warped to 9 m over 10 x 10 km.
  {
    GDALDataset* v = GDALDataset::Open((DataDir() + "/geotiff-test-data-dems/vestfold.tif").c_str(),
                                       GDAL_OF_RASTER);
    std::vector<float> h(320 * 320);
    if (v->GetRasterBand(1)->RasterIO(GF_Read, 300, 280, 320, 320, h.data(), 320, 320, GDT_Float32,
                                      0, 0, nullptr) != CE_None)
      std::abort();
    GDALClose(v);
    double sum = 0;
    int n = 0;
    for (float x : h)
      if (std::isfinite(x) && std::abs(x) < 1e30f) sum += x, ++n;
    const double shift = 60.0 - (n ? sum / n : 0.0);
    for (float& x : h)
      x = std::isfinite(x) && std::abs(x) < 1e30f ? static_cast<float>(x + shift) : std::nanf("");
    GDALDataset* ds = GetGDALDriverManager()->GetDriverByName("GTiff")->Create(
        (work + "/coarse32.tif").c_str(), 320, 320, 1, GDT_Float32, nullptr);
    const double cx = 356500, cy = 5699500;
    double gt[6] = {cx - 160 * 32.0, 32, 0, cy + 160 * 32.0, 0, -32};
    ds->SetGeoTransform(gt);
    OGRSpatialReference srs;
    srs.importFromEPSG(25832);
    ds->SetSpatialRef(&srs);
    ds->GetRasterBand(1)->SetNoDataValue(std::nan(""));
    if (ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, 320, 320, h.data(), 320, 320, GDT_Float32, 0,
                                       0, nullptr) != CE_None)
      std::abort();
    GDALClose(ds);
    const char* argv[] = {"-tr",    "9",       "9",  "-te",   "351500", "5694500",
                          "361500", "5704500", "-r", "cubic", "-q",     nullptr};
    GDALWarpAppOptions* o = GDALWarpAppOptionsNew(const_cast<char**>(argv), nullptr);
    GDALDatasetH src = GDALOpen((work + "/coarse32.tif").c_str(), GA_ReadOnly);
    GDALDatasetH out = GDALWarp((work + "/coarse9.tif").c_str(), nullptr, 1, &src, o, nullptr);
    GDALClose(out);
    GDALClose(src);
    GDALWarpAppOptionsFree(o);
  }
  terrain::TilePyramidBuildOptions bo;
  bo.dem_paths = {work + "/fine.tif", work + "/coarse9.tif"};
  bo.has_origin = true;
  bo.origin_e = 356500;
  bo.origin_n = 5699500;
  bo.tile_size = 256;
  terrain::BuildTilePyramid(bo, work + "/twolevel");
  dir = work + "/twolevel";
  return dir;
}

std::shared_ptr<terrain::TilePyramid> Terrain(const std::string& which) {
  static std::map<std::string, std::shared_ptr<terrain::TilePyramid>> cache;
  auto& p = cache[which];
  if (!p)
    p = which == "nrw" ? terrain::TilePyramid::FromDem(NrwPath())
                       : terrain::TilePyramid::Open(TwoLevelDir());
  return p;
}

double g_lod_deg = 0.01;

horizon::HorizonRenderOptions ProfileOptions() {
  horizon::HorizonRenderOptions o;
  o.lod_error_rad = g_lod_deg * M_PI / 180.0;
  o.azimuth_step_rad = 0.1 * M_PI / 180.0;
  o.max_range_m = 10000;
  o.body_radius_m = horizon::kMarsRadiusM;
  return o;
}

horizon::Observer CentreObserver(const terrain::TilePyramid& p) {
  return {p.LocalX(356500.5), p.LocalY(5699500.5), 1.5};
}

void BM_Profile(benchmark::State& state, std::string which, Backend backend,
                double lod_deg = 0.01) {
  g_lod_deg = lod_deg;
  auto pyr = Terrain(which);
  std::shared_ptr<gpu::Context> ctx = backend == Backend::kVulkan ? bench::BenchContext() : nullptr;
  if (backend == Backend::kVulkan && !ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  auto r = horizon::HorizonRenderer::Create(pyr, ProfileOptions(), backend, ctx);
  const horizon::Observer ob = CentreObserver(*pyr);
  r->Profile(ob);  // warm-up: tiles, pipeline JIT
  double total = 0;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r->Profile(ob));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    total += s;
    ++n;
    if (backend == Backend::kVulkan && r->last_timing().Get("raycast") > 0) {
      state.SetIterationTime(r->last_timing().Get("raycast") / 1000.0);
    } else {
      state.SetIterationTime(s);
    }
  }
  const std::string key = which + "/" + std::string(BackendName(backend)) +
                          (lod_deg != 0.01 ? "/lod" + std::to_string(lod_deg).substr(0, 3) : "");
  g_lod_deg = 0.01;
  Results()[key] = total / std::max(n, 1) * 1000.0;
  state.SetLabel(bench::DeviceLabel(backend == Backend::kVulkan) +
                 (backend == Backend::kVulkan ? " (GPU timestamps)" : ""));
}

// r.horizon on the NRW DEM, whole command per observer: `grass LOCATION --exec r.horizon ...`
// (GRASS session start included, as a user runs it), point mode, 0.1 degree step, 10 km.
void BM_RHorizon(benchmark::State& state) {
  if (std::system("command -v grass > /dev/null 2>&1") != 0) {
    state.SkipWithError("GRASS GIS not installed (apt-get install grass-core)");
    return;
  }
  const std::string work = WorkDir();
  const std::string loc = work + "/grassloc";
  if (!std::filesystem::exists(loc)) {
    const std::string setup = "grass -c '" + NrwPath() + "' -e '" + loc +
                              "' > /dev/null 2>&1 && grass '" + loc +
                              "/PERMANENT' --exec r.in.gdal -o --quiet input='" + NrwPath() +
                              "' output=dem > /dev/null 2>&1";
    if (std::system(setup.c_str()) != 0) {
      state.SkipWithError("GRASS location setup failed");
      return;
    }
  }
  const std::string cmd = "grass '" + loc +
                          "/PERMANENT' --exec r.horizon -d --quiet elevation=dem "
                          "coordinates=356500.5,5699500.5 step=0.1 "
                          "maxdistance=10000 file=- > /dev/null 2>&1";
  double total = 0;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    if (std::system(cmd.c_str()) != 0) {
      state.SkipWithError("r.horizon failed");
      return;
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    total += s;
    ++n;
  }
  // The GRASS session alone (g.version), to tell start-up from r.horizon's own work.
  const auto t0 = std::chrono::steady_clock::now();
  std::system(("grass '" + loc + "/PERMANENT' --exec g.version > /dev/null 2>&1").c_str());
  Results()["nrw/grass-session"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() * 1000.0;
  Results()["nrw/r.horizon"] = total / std::max(n, 1) * 1000.0;
  state.SetLabel("GRASS 8.2 r.horizon, whole command");
}

void BM_CameraCurves(benchmark::State& state, Backend backend) {
  auto pyr = Terrain("twolevel");
  std::shared_ptr<gpu::Context> ctx = backend == Backend::kVulkan ? bench::BenchContext() : nullptr;
  if (backend == Backend::kVulkan && !ctx) {
    state.SkipWithError("no Vulkan device");
    return;
  }
  horizon::HorizonRenderOptions o = ProfileOptions();
  auto r = horizon::HorizonRenderer::Create(pyr, o, backend, ctx);
  PinholeCamera cam;
  cam.width = 1388;
  cam.height = 1038;
  cam.fx = cam.fy = 543.0;  // 3.5 mm lens, 6.45 um pixels
  cam.cx = 693.5;
  cam.cy = 518.5;
  const int batch = static_cast<int>(state.range(0));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-300, 300), yaw(0, 2 * M_PI), tilt(-0.05, 0.05);
  std::vector<horizon::CameraPose> poses(batch);
  for (auto& p : poses) {
    p.position = {pos(rng), pos(rng), 1.5};
    p.heading_rad = yaw(rng);
    p.pitch_rad = tilt(rng);
    p.roll_rad = tilt(rng);
  }
  r->CameraCurves(cam, poses);  // warm-up
  double total = 0;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r->CameraCurves(cam, poses));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    total += s;
    ++n;
  }
  state.counters["curves_per_s"] =
      benchmark::Counter(static_cast<double>(batch) * n / std::max(total, 1e-9));
  Results()["curves/" + std::string(BackendName(backend))] =
      static_cast<double>(batch) * n / std::max(total, 1e-9);
  state.SetLabel(bench::DeviceLabel(backend == Backend::kVulkan) + ", wall");
}

#ifdef TERRANAV_HORIZON_RASTER
// The raster method (render_raster.h) on the same poses, drawing pyramid level 3 (8 m posts, near
// the paper's 9 m wide model) through EGL (llvmpipe here): one terrain upload per pose position.
void BM_CameraCurvesRaster(benchmark::State& state) {
  auto pyr = Terrain("twolevel");
  std::unique_ptr<horizon::RasterHorizonRenderer> r;
  horizon::RasterHorizonOptions ro;
  ro.level = std::min(3, pyr->num_levels() - 1);
  try {
    r = horizon::RasterHorizonRenderer::Create(pyr, ProfileOptions(), ro);
  } catch (const DeviceUnavailableError& e) {
    state.SkipWithError(e.what());
    return;
  }
  PinholeCamera cam;
  cam.width = 1388;
  cam.height = 1038;
  cam.fx = cam.fy = 543.0;
  cam.cx = 693.5;
  cam.cy = 518.5;
  const int batch = static_cast<int>(state.range(0));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> pos(-300, 300), yaw(0, 2 * M_PI), tilt(-0.05, 0.05);
  std::vector<horizon::CameraPose> poses(batch);
  for (auto& p : poses) {
    p.position = {pos(rng), pos(rng), 1.5};
    p.heading_rad = yaw(rng);
    p.pitch_rad = tilt(rng);
    p.roll_rad = tilt(rng);
  }
  r->CameraCurves(cam, poses);  // warm-up
  double total = 0;
  int n = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(r->CameraCurves(cam, poses));
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    total += s;
    ++n;
  }
  state.counters["curves_per_s"] =
      benchmark::Counter(static_cast<double>(batch) * n / std::max(total, 1e-9));
  Results()["curves/raster"] = static_cast<double>(batch) * n / std::max(total, 1e-9);
  state.SetLabel("EGL raster, level " + std::to_string(ro.level) + ", wall");
}
BENCHMARK(BM_CameraCurvesRaster)
    ->Name("BM_CameraCurves/raster")
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
#endif

BENCHMARK(BM_RHorizon)
    ->Name("BM_RHorizon/nrw")
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, nrw_cpu_reference, "nrw", Backend::kCpuReference)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, nrw_cpu, "nrw", Backend::kCpu)
    ->UseManualTime()
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, nrw_vulkan, "nrw", Backend::kVulkan)
    ->UseManualTime()
    ->Iterations(5)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, twolevel_cpu_reference, "twolevel", Backend::kCpuReference)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, twolevel_cpu, "twolevel", Backend::kCpu)
    ->UseManualTime()
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, twolevel_vulkan, "twolevel", Backend::kVulkan)
    ->UseManualTime()
    ->Iterations(5)
    ->Unit(benchmark::kMillisecond);
// The level-of-detail budget traded for speed: 1 degree lets the 8-16 m levels take over
// within a few hundred metres on this terrain (bound E_L / tan(lod)).
BENCHMARK_CAPTURE(BM_Profile, twolevel_cpu_lod1deg, "twolevel", Backend::kCpu, 1.0)
    ->UseManualTime()
    ->Iterations(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Profile, twolevel_vulkan_lod1deg, "twolevel", Backend::kVulkan, 1.0)
    ->UseManualTime()
    ->Iterations(5)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraCurves, cpu, Backend::kCpu)
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraCurves, vulkan, Backend::kVulkan)
    ->Arg(8)
    ->UseManualTime()
    ->Iterations(3)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace terranav

int main(int argc, char** argv) {
  terranav::SetLogLevel(terranav::LogLevel::kWarning);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  auto& r = terranav::Results();
  auto get = [&](const std::string& k) { return r.count(k) ? r[k] : NAN; };
  std::printf("\nhorizon render, mean wall ms per 360-degree profile (0.1 deg, 10 km):\n");
  for (const char* k : {"nrw/r.horizon", "nrw/grass-session", "nrw/cpu-reference", "nrw/cpu",
                        "nrw/vulkan", "twolevel/cpu-reference", "twolevel/cpu", "twolevel/vulkan",
                        "twolevel/cpu/lod1.0", "twolevel/vulkan/lod1.0"}) {
    std::printf("  %-24s %10.2f\n", k, get(k));
  }
  std::printf(
      "ratios: r.horizon / cpu (nrw) %.1fx, r.horizon / vulkan (nrw) %.1fx, reference / cpu "
      "(twolevel) %.1fx, "
      "cpu / vulkan (twolevel) %.2fx\n",
      get("nrw/r.horizon") / get("nrw/cpu"), get("nrw/r.horizon") / get("nrw/vulkan"),
      get("twolevel/cpu-reference") / get("twolevel/cpu"),
      get("twolevel/cpu") / get("twolevel/vulkan"));
  std::printf("camera curves (1388 columns) per second: cpu %.1f, vulkan %.1f, raster %.1f\n",
              get("curves/cpu"), get("curves/vulkan"), get("curves/raster"));
  std::error_code ec;
  std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                                  ("terranav-bench-horizon-" + std::to_string(::getpid())),
                              ec);
  return 0;
}
