// Simulator: frames per second of the EGL/OpenGL renderer for the lander's 1024x1024 stereo pair
// and the rover's 1388x1038 stereo frame, the rover paper's 10 x 10 km + 0.8 km horizon setup
// with LOD, the CPU ray cast of the same view (the test oracle) as a peer, and the time to
// generate a 100 m terrain at 0.02 m posting. Run: build/release/bench/bench_sim
#include <cmath>

#include "bench_common.h"
#include "terranav/render/egl_context.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"

namespace terranav::bench {
namespace {

std::shared_ptr<render::EglContext> Egl() {
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  return ctx;
}

const sim::Terrain& SiteTerrain() {
  static const sim::Terrain t = [] {
    sim::TerrainGenOptions o;
    o.extent_m = 48;
    o.posting_m = 0.04;
    o.seed = 1;
    return sim::GenerateTerrain(o);
  }();
  return t;
}

Rigid3d Look(const Eigen::Vector3d& eye, double azimuth, double elevation) {
  const Eigen::Vector3d z(std::sin(azimuth) * std::cos(elevation),
                          std::cos(azimuth) * std::cos(elevation), std::sin(elevation));
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, eye);
}

void Fps(benchmark::State& state, int views) {
  state.counters["fps"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["views"] = views;
  state.SetLabel(Egl() ? Egl()->renderer() : "no EGL");
}

// The lander head: 1024x1024, 23 deg, 0.5 m baseline, second ring, shadows on; raw pair only.
void BM_LanderStereoPair1024(benchmark::State& state) {
  if (!Egl()) return state.SkipWithError("no EGL context");
  sim::Scene scene(Egl(), SiteTerrain());
  sim::LanderOptions lo;
  StereoRig rig;
  rig.left = rig.right = PinholeCamera::FromFov(1024, 1024, lo.fov_rad);
  rig.right_from_left = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-0.5, 0, 0));
  sim::StereoRenderOptions o = lo.stereo;
  o.rectified = false;
  const Rigid3d pose = Look(Eigen::Vector3d(-0.25, 0.1, 1.5), 0.4, -0.3);
  sim::RenderStereo(scene, rig, pose, o, 0);  // warm-up (shader JIT)
  for (auto _ : state) benchmark::DoNotOptimize(sim::RenderStereo(scene, rig, pose, o, 0));
  Fps(state, 2);
}

// The rover camera: 1388x1038, f = 543 px, 0.30 m baseline, mast 1.2 m, looking 15 deg down.
void BM_RoverStereoFrame1388(benchmark::State& state) {
  if (!Egl()) return state.SkipWithError("no EGL context");
  sim::Scene scene(Egl(), SiteTerrain());
  sim::RoverOptions ro;
  const StereoRig rig = sim::RoverRig(ro);
  const Rigid3d pose =
      sim::SettleRover(SiteTerrain(), 2, -6, 1.3, ro) * sim::RoverFromLeftCamera(ro);
  sim::StereoRenderOptions o = ro.stereo;
  sim::RenderStereo(scene, rig, pose, o, 0);
  for (auto _ : state) benchmark::DoNotOptimize(sim::RenderStereo(scene, rig, pose, o, 0));
  Fps(state, 2);
}

// Rover paper horizon setup: 10 x 10 km at 9 m around 0.8 x 0.8 km at 1 m, curvature on, one
// 1388x1038 view; state.range(0): 1 = radiance and shadows, 0 = depth and sky only.
void BM_HorizonLod10km(benchmark::State& state) {
  if (!Egl()) return state.SkipWithError("no EGL context");
  static const sim::Terrain coarse = [] {
    sim::TerrainGenOptions o;
    o.extent_m = 9999;
    o.posting_m = 9;
    o.relief_amplitude_m = 120;
    o.relief_wavelength_m = 3000;
    o.crater_sfd_a = 0.00002;
    o.crater_min_diameter_m = 60;
    o.rock_k = 0;
    o.albedo_oversample = 1;
    return sim::GenerateTerrain(o);
  }();
  static const sim::Terrain fine = [] {
    sim::TerrainGenOptions o;
    o.extent_m = 800;
    o.posting_m = 1;
    o.relief_amplitude_m = 120;
    o.relief_wavelength_m = 3000;
    o.crater_sfd_a = 0.002;
    o.crater_min_diameter_m = 5;
    o.rock_k = 0;
    o.albedo_oversample = 1;
    return sim::GenerateTerrain(o);
  }();
  sim::Scene scene(Egl(), fine, &coarse);
  sim::RoverOptions ro;
  const StereoRig rig = sim::RoverRig(ro);
  const Rigid3d pose = Look(Eigen::Vector3d(10, 20, fine.HeightAt(10, 20) + 1.5), 2.0, 0.0);
  render::RenderOptions o;
  o.body_radius_m = 3389500;
  o.compute_radiance = state.range(0) != 0;
  o.shadows = o.compute_radiance;
  o.shadow_radius_m = 400;
  long long tris = scene.Render(rig.left, pose, o).triangles;
  for (auto _ : state) benchmark::DoNotOptimize(scene.Render(rig.left, pose, o));
  Fps(state, 1);
  state.counters["triangles"] = static_cast<double>(tris);
  state.counters["full_res_triangles"] = 2.0 * (1111 * 1111 + 800 * 800);
}

// Peer: the CPU ray cast (the tests' oracle) of the lander view at 128x128 pixels.
void BM_RayCastDepthCpu128(benchmark::State& state) {
  const sim::Terrain& t = SiteTerrain();
  const PinholeCamera cam = PinholeCamera::FromFov(128, 128, 23 * M_PI / 180);
  const Rigid3d pose = Look(Eigen::Vector3d(-0.25, 0.1, 1.5), 0.4, -0.3);
  for (auto _ : state) {
    double sum = 0;
    for (int y = 0; y < 128; ++y) {
      for (int x = 0; x < 128; ++x) {
        const double r = sim::RayCastTerrain(
            t, pose.translation(), pose.rotation() * cam.Unproject({double(x), double(y)}), 30);
        if (std::isfinite(r)) sum += r;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["pixels_per_s"] =
      benchmark::Counter(128.0 * 128 * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(DeviceLabel(false));
}

void BM_RenderPixelsPerSecond128(benchmark::State& state) {
  if (!Egl()) return state.SkipWithError("no EGL context");
  sim::Scene scene(Egl(), SiteTerrain());
  const PinholeCamera cam = PinholeCamera::FromFov(128, 128, 23 * M_PI / 180);
  const Rigid3d pose = Look(Eigen::Vector3d(-0.25, 0.1, 1.5), 0.4, -0.3);
  render::RenderOptions o;
  o.shadows = false;
  scene.Render(cam, pose, o);
  for (auto _ : state) benchmark::DoNotOptimize(scene.Render(cam, pose, o));
  state.counters["pixels_per_s"] =
      benchmark::Counter(128.0 * 128 * state.iterations(), benchmark::Counter::kIsRate);
  state.SetLabel(Egl()->renderer());
}

// 100 m at 0.02 m (5001 x 5001 posts) with craters and rocks; albedo at the posting.
void BM_GenerateTerrain100m(benchmark::State& state) {
  sim::TerrainGenOptions o;
  o.extent_m = 100;
  o.posting_m = 0.02;
  o.albedo_oversample = 1;
  sim::TerrainGenStats stats;
  for (auto _ : state) benchmark::DoNotOptimize(sim::GenerateTerrain(o, &stats));
  state.counters["craters"] = stats.craters;
  state.counters["rocks"] = stats.rocks;
  state.counters["posts"] = 5001.0 * 5001;
  state.SetLabel(DeviceLabel(false));
}

BENCHMARK(BM_LanderStereoPair1024)->Unit(benchmark::kMillisecond)->MinTime(2)->UseRealTime();
BENCHMARK(BM_RoverStereoFrame1388)->Unit(benchmark::kMillisecond)->MinTime(2)->UseRealTime();
BENCHMARK(BM_HorizonLod10km)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2)
    ->UseRealTime();
BENCHMARK(BM_RayCastDepthCpu128)->Unit(benchmark::kMillisecond)->Iterations(2)->UseRealTime();
BENCHMARK(BM_RenderPixelsPerSecond128)->Unit(benchmark::kMillisecond)->MinTime(1)->UseRealTime();
BENCHMARK(BM_GenerateTerrain100m)->Unit(benchmark::kMillisecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace terranav::bench

BENCHMARK_MAIN();
