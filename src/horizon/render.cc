// HorizonRenderer: options, observers, batches and the CPU renderers (the plain reference march
// and the fast one with skipping; render_cpu.cc).
#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "horizon/internal/render_stages.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/core/thread_pool.h"
#include "terranav/gpu/context.h"

namespace terranav::horizon {

double ParseBodyRadius(std::string_view text, std::string_view field) {
  if (text == "mars") return kMarsRadiusM;
  if (text == "moon") return kMoonRadiusM;
  if (text == "earth") return kEarthRadiusM;
  if (text == "none" || text == "flat") return 0.0;
  double v = 0;
  const auto res = std::from_chars(text.data(), text.data() + text.size(), v);
  TN_CHECK(
      res.ec == std::errc() && res.ptr == text.data() + text.size() && std::isfinite(v) && v > 0,
      InvalidArgument,
      field << "=" << text << ": must be mars, moon, earth, none or a radius in metres > 0");
  return v;
}

void HorizonRenderOptions::Validate() const {
  TN_OPTIONS_SCOPE("HorizonRenderOptions");
  // Degree bounds with a relative slack of 1e-12, so that a value converted from the CLI's
  // degrees as deg * M_PI / 180 passes at the ends.
  constexpr double kDeg = M_PI / 180.0, kSlack = 1e-12;
  TN_CHECK(std::isfinite(azimuth_step_rad) && azimuth_step_rad >= 0.001 * kDeg * (1 - kSlack) &&
               azimuth_step_rad <= 90 * kDeg * (1 + kSlack),
           InvalidArgument,
           "HorizonRenderOptions.azimuth_step_rad="
               << azimuth_step_rad << ": must be in [0.001, 90] degrees (1.745e-5 to 1.5708 rad)");
  TN_CHECK_OPTION_GT(max_range_m, 0);
  TN_CHECK_OPTION_LE(max_range_m, kMaxRangeM);
  TN_CHECK(
      std::isfinite(body_radius_m) && body_radius_m >= 0 &&
          (body_radius_m == 0 || body_radius_m > 1000),
      InvalidArgument,
      "HorizonRenderOptions.body_radius_m=" << body_radius_m << ": must be 0 (flat) or > 1000 m");
  TN_CHECK(std::isfinite(step_fraction) && step_fraction > 0 && step_fraction <= 1, InvalidArgument,
           "HorizonRenderOptions.step_fraction=" << step_fraction << ": must be in (0, 1]");
  TN_CHECK(
      std::isfinite(fixed_step_m) && fixed_step_m >= 0, InvalidArgument,
      "HorizonRenderOptions.fixed_step_m=" << fixed_step_m << ": must be >= 0 (0: step_fraction)");
  TN_CHECK(std::isfinite(lod_error_rad) && lod_error_rad > 0 &&
               lod_error_rad <= 10 * kDeg * (1 + kSlack),
           InvalidArgument,
           "HorizonRenderOptions.lod_error_rad="
               << lod_error_rad << ": must be in (0, 10] degrees (0 to 0.1745 rad)");
}

void CameraPose::Validate(const std::string& name) const {
  for (const auto& [field, v] :
       {std::pair{"position.x_m", position.x_m}, std::pair{"position.y_m", position.y_m},
        std::pair{"position.height_m", position.height_m}, std::pair{"heading_rad", heading_rad},
        std::pair{"pitch_rad", pitch_rad}, std::pair{"roll_rad", roll_rad}}) {
    TN_CHECK(std::isfinite(v), InvalidArgument,
             name << "." << field << "=" << v << ": must be finite");
  }
}

double HorizonRenderer::EyeHeight(const Observer& ob) const {
  TN_CHECK(std::isfinite(ob.x_m) && std::isfinite(ob.y_m) && std::isfinite(ob.height_m),
           InvalidArgument,
           "Observer (" << ob.x_m << ", " << ob.y_m << ", " << ob.height_m << "): must be finite");
  const double ground = terrain_->HeightAt(ob.x_m, ob.y_m);
  TN_CHECK(!std::isnan(ground), InvalidArgument,
           "Observer at local (" << ob.x_m << ", " << ob.y_m << ") m (map "
                                 << ob.x_m + terrain_->index().origin_e << ", "
                                 << ob.y_m + terrain_->index().origin_n
                                 << "): outside the terrain or over no data");
  if (ob.height_above_ground) {
    TN_CHECK(ob.height_m >= 0, InvalidArgument,
             "Observer.height_m=" << ob.height_m << ": height above ground must be >= 0");
    return ground + ob.height_m;
  }
  TN_CHECK(ob.height_m >= ground, InvalidArgument,
           "Observer at local (" << ob.x_m << ", " << ob.y_m << ") m: z=" << ob.height_m
                                 << " m is under the terrain (ground " << ground << " m)");
  return ob.height_m;
}

HorizonProfile HorizonRenderer::Profile(const Observer& observer) {
  return Profiles(std::span<const Observer>(&observer, 1)).at(0);
}

std::vector<HorizonProfile> HorizonRenderer::Profiles(std::span<const Observer> observers) {
  const double step = options_.azimuth_step_rad;
  const int count = std::max(1, static_cast<int>(std::ceil(2 * M_PI / step - 1e-9)));
  const std::vector<double> starts(observers.size(), 0.0);
  return ProfilesOver(observers, starts, step, count);
}

std::vector<HorizonProfile> HorizonRenderer::ProfilesOver(std::span<const Observer> observers,
                                                          std::span<const double> starts,
                                                          double step_rad, int count) {
  TN_CHECK(starts.size() == observers.size(), InvalidArgument,
           "HorizonRenderer::ProfilesOver: " << starts.size() << " start azimuths for "
                                             << observers.size() << " observers");
  TN_CHECK(count >= 1 && std::isfinite(step_rad), InvalidArgument,
           "HorizonRenderer::ProfilesOver: count=" << count << ", step_rad=" << step_rad
                                                   << ": need count >= 1");
  std::vector<double> eye_z_m;
  eye_z_m.reserve(observers.size());
  for (const Observer& o : observers) eye_z_m.push_back(EyeHeight(o));  // throws for a bad observer
  timing_.Clear();
  return DoProfilesOver(observers, eye_z_m, starts, step_rad, count);
}

HorizonCurve HorizonRenderer::CameraCurve(const PinholeCamera& camera, const CameraPose& pose) {
  return CameraCurves(camera, std::span<const CameraPose>(&pose, 1)).at(0);
}

std::vector<HorizonCurve> HorizonRenderer::CameraCurves(const PinholeCamera& camera,
                                                        std::span<const CameraPose> poses) {
  camera.Validate("camera");
  for (size_t i = 0; i < poses.size(); ++i) poses[i].Validate("poses[" + std::to_string(i) + "]");
  // Profiles at half a pixel (or the option's step, if finer) over each camera's azimuths; one
  // batched call per distinct fan keeps the tiles resident for all of them.
  const double pixel_rad = 1.0 / std::max(camera.fx, camera.fy);
  const double max_step = std::min(options_.azimuth_step_rad, 0.5 * pixel_rad);
  std::vector<internal::CameraFan> fans;
  std::vector<Observer> obs;
  std::vector<double> starts;
  int count = 1;
  for (const CameraPose& pose : poses) {
    fans.push_back(internal::CameraAzimuthFan(camera, pose, max_step));
    obs.push_back(pose.position);
    starts.push_back(fans.back().start_azimuth_rad);
    count = std::max(count, fans.back().count);
  }
  std::vector<HorizonProfile> profiles = ProfilesOver(obs, starts, max_step, count);
  std::vector<HorizonCurve> out(poses.size());
  ScopedStageTimer timer(timing_, "curve");
  for (size_t i = 0; i < poses.size(); ++i)
    out[i] = internal::CurveFromProfile(camera, poses[i], profiles[i]);
  return out;
}

namespace {

class CpuHorizonRenderer final : public HorizonRenderer {
 public:
  CpuHorizonRenderer(std::shared_ptr<const terrain::TilePyramid> terrain,
                     const HorizonRenderOptions& options, bool reference)
      : HorizonRenderer(std::move(terrain), options), reference_(reference) {
    table_ = internal::BuildMarchTable(terrain_->index(), options_);
  }
  Backend backend() const override { return reference_ ? Backend::kCpuReference : Backend::kCpu; }

  std::vector<HorizonProfile> DoProfilesOver(std::span<const Observer> observers,
                                             std::span<const double> eye_z_m,
                                             std::span<const double> starts, double step_rad,
                                             int count) override {
    std::vector<double> xs, ys;
    const std::span<const double> zs = eye_z_m;
    for (const Observer& o : observers) {
      xs.push_back(o.x_m);
      ys.push_back(o.y_m);
    }
    internal::ResidentTerrain rt;
    {
      ScopedStageTimer t(timing_, "residency");
      rt = internal::PinTiles(*terrain_, table_, xs, ys);
    }
    std::vector<HorizonProfile> out(observers.size());
    std::vector<internal::Ray> rays(observers.size() * static_cast<size_t>(count));
    for (size_t k = 0; k < observers.size(); ++k) {
      out[k].start_azimuth_rad = starts[k];
      out[k].azimuth_step_rad = step_rad;
      out[k].eye_z_m = zs[k];
      out[k].elevation_rad.resize(static_cast<size_t>(count));
      out[k].distance_m.resize(static_cast<size_t>(count));
      for (int a = 0; a < count; ++a) {
        rays[k * count + a] = {xs[k], ys[k], zs[k], starts[k] + a * step_rad};
      }
    }
    std::vector<float> elev(rays.size()), dist(rays.size());
    {
      ScopedStageTimer t(timing_, "march");
      // Rays are independent: the split never changes a result.
      const int nthreads = reference_ ? 1 : NumThreads();
      if (nthreads <= 1 || rays.size() < 64) {
        if (reference_) {
          internal::ref::MarchRays(rt, table_, rays, elev.data(), dist.data());
        } else {
          internal::fast::MarchRays(rt, table_, rays, elev.data(), dist.data());
        }
      } else {
        const size_t chunk = (rays.size() + nthreads - 1) / nthreads;
        const int64_t chunks = static_cast<int64_t>((rays.size() + chunk - 1) / chunk);
        ParallelFor(
            0, chunks,
            [&](int64_t w, int) {
              const size_t b = static_cast<size_t>(w) * chunk, e = std::min(rays.size(), b + chunk);
              internal::fast::MarchRays(rt, table_,
                                        std::span<const internal::Ray>(rays.data() + b, e - b),
                                        elev.data() + b, dist.data() + b);
            },
            nthreads);
      }
    }
    for (size_t k = 0; k < observers.size(); ++k) {
      std::copy(elev.begin() + k * count, elev.begin() + (k + 1) * count,
                out[k].elevation_rad.begin());
      std::copy(dist.begin() + k * count, dist.begin() + (k + 1) * count,
                out[k].distance_m.begin());
    }
    return out;
  }

 private:
  bool reference_;
  internal::MarchTable table_;
};

}  // namespace

namespace internal {
// Defined in render_vk.cc.
std::unique_ptr<HorizonRenderer> CreateVulkanRenderer(
    std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
    std::shared_ptr<gpu::Context> context, const VulkanTuning& tuning);
}  // namespace internal

std::unique_ptr<HorizonRenderer> HorizonRenderer::Create(
    std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
    Backend backend, std::shared_ptr<gpu::Context> context, const VulkanTuning& tuning) {
  TN_CHECK(terrain != nullptr, InvalidArgument, "HorizonRenderer::Create: terrain is null");
  options.Validate();
  const Backend b = gpu::ResolveBackend(backend, &context);
  if (b == Backend::kVulkan)
    return internal::CreateVulkanRenderer(std::move(terrain), options, std::move(context), tuning);
  return std::make_unique<CpuHorizonRenderer>(std::move(terrain), options,
                                              b == Backend::kCpuReference);
}

}  // namespace terranav::horizon
