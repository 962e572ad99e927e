// Stages of horizon rendering (render.h), shared by the CPU reference, the fast CPU path and the
// Vulkan kernel (shaders/horizon/render_raycast.comp).
//
// Contract of a ray (observer local (ox, oy), eye z0, azimuth a, direction (sin a, cos a)):
//  1. Samples: a table common to every ray (MarchTable). Band b uses level L_b from distance D_b
//     (D_0 = 0; D_L = max(D_{L-1}, E_L / tan(lod_error))) at step s_b (fixed_step_m or
//     step_fraction * spacing_L); sample k of band b is at t = D_b + k * s_b (band 0: k >= 1),
//     t < D_{b+1} and t <= max_range.
//     1b. (Not with fixed_step_m.) Where the band's level and every level down to the one that
//     supplies the height are absent over the band level's tile footprint, only samples with
//     k a multiple of 2^(supplying - band level) are evaluated: coarse data at its own step. The
//     rule holds sample by sample (the supplying level can change inside one tile).
//  2. Height at a sample: bilinear in the first level >= L_b whose tile there is resident and
//     whose four posts are valid; a sample outside the coarsest level ends the ray; a sample
//     without valid posts is skipped.
//  3. With curvature (R > 0, phi = t / R): num = (h - z0) cos phi - (R + z0)(1 - cos phi),
//     den = (R + h) sin phi; flat: num = h - z0, den = t. The horizon is the sample with the
//     largest num / den (the first one on ties); elevation = atan(num / den), distance = t.
//  4. Skipping (fast CPU and Vulkan): a run of samples inside a maximum-mipmap block whose
//     maximum M is below the least height that could beat the current best, minus a 1 mm
//     margin, is not evaluated. The bound is conservative, so results equal the reference.
#pragma once

#include <memory>
#include <vector>

#include "terranav/horizon/render.h"

namespace terranav::horizon::internal {

struct MarchBand {
  int level = 0;
  double start_m = 0;  // D_b
  double end_m = 0;    // D_{b+1} (exclusive) or max range
  double step_m = 0;
  int first = 0;  // index of the band's first sample in the table
  int count = 0;
  int k0 = 0;  // k of the first sample (1 for band 0, else 0)
};

struct MarchTable {
  double radius_m = 0;  // 0: flat
  bool coarsen = true;  // contract 1b (false with a fixed step)
  std::vector<MarchBand> bands;
  std::vector<double> t_m;            // per sample
  std::vector<double> cos_phi;        // per sample (1 when flat)
  std::vector<double> one_minus_cos;  // 2 sin^2(phi / 2) (0 when flat)
  std::vector<double> sin_phi;        // (t when flat: den = t)
  std::vector<int> band_of;           // per sample
  size_t size() const { return t_m.size(); }
};

MarchTable BuildMarchTable(const terrain::PyramidIndex& index, const HorizonRenderOptions& options);

// Tiles resident for a set of observers: per level a dense grid of tile pointers (null where
// absent or outside the pinned area), holding the tiles alive while a batch runs.
struct ResidentTerrain {
  struct Level {
    double spacing_m = 0, inv_spacing = 0;
    int width = 0, height = 0, tiles_x = 0, tiles_y = 0;
    std::vector<const terrain::Tile*> tiles;
  };
  int tile_size = 0, tile_shift = 0;
  double x0_m = 0, y0_m = 0;
  std::vector<Level> levels;
  std::vector<std::shared_ptr<const terrain::Tile>> keep;
};

// Pins every present tile of level L within max(band end of the last band using levels <= L)
// of any observer (plus one tile), loading it through the pyramid's cache.
ResidentTerrain PinTiles(const terrain::TilePyramid& pyramid, const MarchTable& table,
                         std::span<const double> xs, std::span<const double> ys);

struct Ray {
  double ox = 0, oy = 0, z0 = 0;
  double azimuth_rad = 0;
};

// Marches rays[i] into elevation_rad[i], distance_m[i] (NaN when no sample had data).
// ref:: the plain march (Backend::kCpuReference): every sample of the table decided on its own.
namespace ref {
void MarchRays(const ResidentTerrain& terrain, const MarchTable& table, std::span<const Ray> rays,
               float* elevation_rad, float* distance_m);
}  // namespace ref
// fast:: (Backend::kCpu): maximum-mipmap skipping (4);
// bit-exact with ref:: (kHorizonFastExact, render_test.cc). vk:: is render_vk.cc.
namespace fast {
void MarchRays(const ResidentTerrain& terrain, const MarchTable& table, std::span<const Ray> rays,
               float* elevation_rad, float* distance_m);
}  // namespace fast

// Camera curve from a profile that covers the camera's azimuths (shared by every backend).
struct CameraFan {
  double start_azimuth_rad = 0, step_rad = 0;
  int count = 0;
};
CameraFan CameraAzimuthFan(const PinholeCamera& camera, const CameraPose& pose,
                           double max_step_rad);
HorizonCurve CurveFromProfile(const PinholeCamera& camera, const CameraPose& pose,
                              const HorizonProfile& profile);

}  // namespace terranav::horizon::internal
