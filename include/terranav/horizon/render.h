// Horizon rendering from a tiled orbital DEM (the rover-localization paper): per azimuth
// the highest elevation angle of the terrain seen from an observer, by ray marching the bilinear
// surface with the level chosen by distance, and per image column of a posed camera the row
// where sky meets ground. Empty-space skipping with maximum mipmaps (Tevs, Ihrke & Seidel 2008,
// "Maximum mipmaps for fast, accurate, and scalable dynamic height field rendering").
//
// Conventions (ARCHITECTURE.md): local frame x east, y north, z up [m]; azimuth clockwise from
// north
// (+y); elevation above the local horizontal. Curvature: the map plane is taken as the tangent
// plane with map distance = arc length on a sphere of radius R, so a point at map distance d and
// height h lies at elevation atan2((R+h) cos(d/R) - (R+z0), (R+h) sin(d/R)) from an eye at z0.
#pragma once

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/horizon/horizon_curve.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::horizon {

inline constexpr double kMarsRadiusM = 3389500.0;
inline constexpr double kMoonRadiusM = 1737400.0;
inline constexpr double kEarthRadiusM = 6371000.0;
// "mars", "moon", "earth", "none" (0: no curvature) or a radius in metres; throws InvalidArgument.
double ParseBodyRadius(std::string_view text, std::string_view field = "body");

struct HorizonRenderOptions {
  // Profile azimuth step [rad], in [0.001, 90] degrees (1.75e-5 to pi / 2); default 0.1 degree.
  double azimuth_step_rad = 0.1 * M_PI / 180.0;
  // Ray length [m], in (0, kMaxRangeM]: 1e7 m is past the geometric horizon of any summit of
  // any body (Olympus Mons' 22 km see about 400 km on Mars), and bounds the march.
  static constexpr double kMaxRangeM = 1e7;
  double max_range_m = 10000;
  double body_radius_m = kMarsRadiusM;  // sphere radius [m]; 0: flat (no curvature)
  // Ray-march step as a fraction of the post spacing of the level in use, (0, 1].
  double step_fraction = 0.5;
  // Fixed step [m] for every level instead (0: use step_fraction). For level-seam tests.
  double fixed_step_m = 0;
  // Level of detail: level L is used from distance E_L / tan(lod_error_rad) on, E_L being the
  // level's height-error bound (LevelInfo::max_height_error_m). Every sample then differs from
  // the finest level's bilinear surface by at most lod_error_rad in elevation angle; the
  // horizon, a maximum over samples, inherits that bound (plus the step's sampling error).
  double lod_error_rad = 0.01 * M_PI / 180.0;  // (0, 10] degrees; default 0.01 degree
  // Vulkan: memory budget of the GPU tile atlas [bytes] (also capped by the device's
  // maxStorageBufferRange); batches whose tiles exceed it are split, LRU slots reused.
  size_t gpu_tile_budget_bytes = size_t(1) << 30;
  void Validate() const;  // throws InvalidArgument naming field, value and rule
};

// An observer: map position in the pyramid's local frame, eye height above ground (or absolute).
struct Observer {
  double x_m = 0, y_m = 0;
  double height_m = 1.5;  // above the ground when height_above_ground, else absolute z
  bool height_above_ground = true;
};

struct HorizonProfile {
  double start_azimuth_rad = 0;  // azimuth of sample 0
  double azimuth_step_rad = 0;
  double eye_z_m = 0;                // absolute eye height used
  std::vector<float> elevation_rad;  // per azimuth; NaN where no terrain lies within range
  std::vector<float> distance_m;     // map distance of the horizon point; NaN as above
  size_t size() const { return elevation_rad.size(); }
};

// The camera pose of horizon rendering: position as an Observer (its eye height may be relative
// to the ground, known once the terrain is read), orientation by heading (azimuth of the optical
// axis, clockwise from north), pitch (its elevation, up positive) and roll (about the optical
// axis, positive turning the camera's x axis towards its y axis) [rad], as the one builder
// WorldFromCameraRotation (core/transform.h) takes them.
struct CameraPose {
  Observer position;
  double heading_rad = 0, pitch_rad = 0, roll_rad = 0;
  // Throws InvalidArgument naming `name`, the field and its value when a coordinate or an angle
  // is not finite (NaN angles would index the profile out of range).
  void Validate(const std::string& name = "CameraPose") const;
  Eigen::Matrix3d WorldFromCameraRotation() const {
    return terranav::WorldFromCameraRotation(heading_rad, pitch_rad, roll_rad);
  }
  // world_from_camera with the eye at (position.x_m, position.y_m, eye_z_m).
  Rigid3d ToRigid(double eye_z_m) const {
    return Rigid3d(WorldFromCameraRotation(), Eigen::Vector3d(position.x_m, position.y_m, eye_z_m));
  }
};

class HorizonRenderer {
 public:
  // Backend::kCpuReference: plain ray march (the specification); kCpu: the same samples with
  // maximum-mipmap skipping and threads (bit-identical); kVulkan: compute ray casting through a
  // GPU tile atlas; kAuto: Vulkan if a device exists, else kCpu.
  static std::unique_ptr<HorizonRenderer> Create(
      std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
      Backend backend = Backend::kAuto, std::shared_ptr<gpu::Context> context = nullptr,
      const VulkanTuning& tuning = {});
  virtual ~HorizonRenderer() = default;

  // Full 360-degree profile from azimuth 0 at options.azimuth_step_rad. Throws InvalidArgument
  // when the observer lies outside the terrain, over no data, or under the terrain.
  HorizonProfile Profile(const Observer& observer);
  // Many observers in one call (tiles made resident once for all of them).
  std::vector<HorizonProfile> Profiles(std::span<const Observer> observers);
  // Per observer k a profile over `count` azimuths from start_azimuth_rad[k] at step_rad. Checks
  // the arguments and every observer (as Profile), clears the timing, then runs the backend.
  std::vector<HorizonProfile> ProfilesOver(std::span<const Observer> observers,
                                           std::span<const double> start_azimuth_rad,
                                           double step_rad, int count);

  // Horizon row per image column of a camera at a pose (pixel-centre rows, sentinels and angles
  // as horizon_curve.h; eye_z_m set); batch over many poses.
  HorizonCurve CameraCurve(const PinholeCamera& camera, const CameraPose& pose);
  std::vector<HorizonCurve> CameraCurves(const PinholeCamera& camera,
                                         std::span<const CameraPose> poses);

  virtual Backend backend() const = 0;
  const HorizonRenderOptions& options() const { return options_; }
  const terrain::TilePyramid& terrain() const { return *terrain_; }
  // Absolute eye height of an observer (throws as Profile does).
  double EyeHeight(const Observer& observer) const;
  const TimingReport& last_timing() const { return timing_; }

 protected:
  HorizonRenderer(std::shared_ptr<const terrain::TilePyramid> terrain,
                  const HorizonRenderOptions& options)
      : terrain_(std::move(terrain)), options_(options) {}
  std::shared_ptr<const terrain::TilePyramid> terrain_;
  HorizonRenderOptions options_;
  TimingReport timing_;

 private:
  // The arguments are checked; eye_z_m[k] is EyeHeight(observers[k]).
  virtual std::vector<HorizonProfile> DoProfilesOver(std::span<const Observer> observers,
                                                     std::span<const double> eye_z_m,
                                                     std::span<const double> start_azimuth_rad,
                                                     double step_rad, int count) = 0;
};

}  // namespace terranav::horizon
