// Raster horizon camera curves: one pyramid level around the camera drawn through
// render::HeightfieldRenderer, the horizon read off the sky mask (render_raster.h).
#include "terranav/horizon/render_raster.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "terranav/core/error.h"
#include "terranav/render/egl_context.h"
#include "terranav/render/heightfield_renderer.h"

namespace terranav::horizon {

void RasterHorizonOptions::Validate() const {
  TN_OPTIONS_SCOPE("RasterHorizonOptions");
  TN_CHECK_OPTION_GE(level, 0);
  TN_CHECK_OPTION_IN(row_supersampling, 1, 16);
  TN_CHECK_OPTION_GT(lod_error_px, 0);
  TN_CHECK_OPTION_GE(max_window_posts, 2);
}

std::unique_ptr<RasterHorizonRenderer> RasterHorizonRenderer::Create(
    std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
    const RasterHorizonOptions& raster, std::shared_ptr<render::EglContext> context) {
  TN_CHECK(terrain != nullptr, InvalidArgument, "RasterHorizonRenderer::Create: terrain is null");
  options.Validate();
  raster.Validate();
  TN_CHECK(raster.level < terrain->num_levels(), InvalidArgument,
           "RasterHorizonOptions.level=" << raster.level << ": the pyramid has "
                                         << terrain->num_levels() << " level(s)");
  if (!context) {
    try {
      context = render::EglContext::Create();
    } catch (const DeviceUnavailableError& e) {
      TN_THROW(DeviceUnavailableError,
               "horizon raster method: no EGL/OpenGL 4.5 context on this machine ("
                   << e.what() << "); use the ray-cast method");
    }
  }
  std::unique_ptr<RasterHorizonRenderer> r(new RasterHorizonRenderer());
  r->terrain_ = std::move(terrain);
  r->options_ = options;
  r->raster_ = raster;
  r->context_ = context;
  r->renderer_ = render::HeightfieldRenderer::Create(context);
  return r;
}

RasterHorizonRenderer::~RasterHorizonRenderer() = default;

double RasterHorizonRenderer::EyeHeight(const Observer& ob) const {
  TN_CHECK(std::isfinite(ob.x_m) && std::isfinite(ob.y_m) && std::isfinite(ob.height_m),
           InvalidArgument,
           "Observer (" << ob.x_m << ", " << ob.y_m << ", " << ob.height_m << "): must be finite");
  const double ground = terrain_->HeightAt(ob.x_m, ob.y_m);
  TN_CHECK(!std::isnan(ground), InvalidArgument,
           "Observer at local (" << ob.x_m << ", " << ob.y_m
                                 << ") m: outside the terrain or over no data");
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

// The level's posts within max_range_m of (x, y) (square window, posts beyond the disk and
// without data lowered to a sink far below the terrain).
void RasterHorizonRenderer::UploadWindow(double x_m, double y_m) {
  if (have_window_ && window_x_m_ == x_m && window_y_m_ == y_m) return;
  ScopedStageTimer timer(timing_, "upload");
  const terrain::PyramidIndex& idx = terrain_->index();
  const terrain::LevelInfo& lv = terrain_->level(raster_.level);
  const double s = lv.spacing_m, range = options_.max_range_m;
  const int T = terrain_->tile_size();
  const int i0 = std::max(0, static_cast<int>(std::floor((x_m - range - idx.x0_m) / s)) - 1);
  const int i1 =
      std::min(lv.width - 1, static_cast<int>(std::ceil((x_m + range - idx.x0_m) / s)) + 1);
  const int j0 = std::max(0, static_cast<int>(std::floor((idx.y0_m - (y_m + range)) / s)) - 1);
  const int j1 =
      std::min(lv.height - 1, static_cast<int>(std::ceil((idx.y0_m - (y_m - range)) / s)) + 1);
  TN_CHECK(i1 > i0 && j1 > j0, InvalidArgument,
           "horizon raster: level " << raster_.level << " has fewer than 2x2 posts around (" << x_m
                                    << ", " << y_m << ")");
  const int w = i1 - i0 + 1, h = j1 - j0 + 1;
  TN_CHECK(w <= raster_.max_window_posts && h <= raster_.max_window_posts, InvalidArgument,
           "horizon raster: max_range_m="
               << range << " at level " << raster_.level << " needs " << w << "x" << h
               << " posts, more than RasterHorizonOptions.max_window_posts="
               << raster_.max_window_posts << "; use a coarser level or a shorter range");
  const double relief = std::max(1.0, static_cast<double>(idx.max_height_m) - idx.min_height_m);
  const float sink = static_cast<float>(idx.min_height_m - 10 * relief - 1000);
  Image<float> heights(w, h, 1, sink);
  const double r2 = range * range;
  for (int ty = j0 / T; ty <= j1 / T; ++ty) {
    for (int tx = i0 / T; tx <= i1 / T; ++tx) {
      const std::shared_ptr<const terrain::Tile> tile = terrain_->GetTile(raster_.level, tx, ty);
      if (!tile) continue;
      const int ja = std::max(j0, ty * T), jb = std::min(j1, ty * T + T - 1);
      const int ia = std::max(i0, tx * T), ib = std::min(i1, tx * T + T - 1);
      for (int j = ja; j <= jb; ++j) {
        const double dy = idx.y0_m - j * s - y_m;
        for (int i = ia; i <= ib; ++i) {
          const double dx = idx.x0_m + i * s - x_m;
          if (dx * dx + dy * dy > r2) continue;
          const float v = tile->heights[static_cast<size_t>(j - ty * T) * (T + 1) + (i - tx * T)];
          if (std::isfinite(v)) heights(i - i0, j - j0) = v;
        }
      }
    }
  }
  render::HeightfieldLayer layer;
  layer.height_m = heights.view();
  layer.origin_x_m = idx.x0_m + i0 * s;
  layer.origin_y_m = idx.y0_m - j0 * s;
  layer.posting_m = s;
  renderer_->SetLayers({layer});
  have_window_ = true;
  window_x_m_ = x_m;
  window_y_m_ = y_m;
}

HorizonCurve RasterHorizonRenderer::CameraCurve(const PinholeCamera& camera,
                                                const CameraPose& pose) {
  return CameraCurves(camera, std::span<const CameraPose>(&pose, 1)).at(0);
}

std::vector<HorizonCurve> RasterHorizonRenderer::CameraCurves(const PinholeCamera& camera,
                                                              std::span<const CameraPose> poses) {
  camera.Validate("camera");
  for (size_t i = 0; i < poses.size(); ++i) poses[i].Validate("poses[" + std::to_string(i) + "]");
  timing_.Clear();
  const int ss = raster_.row_supersampling;
  TN_CHECK(static_cast<long long>(camera.height) * ss <= context_->max_texture_size(),
           InvalidArgument,
           "horizon raster: camera height " << camera.height << " x row_supersampling " << ss
                                            << " exceeds the GL texture limit "
                                            << context_->max_texture_size());
  // Rows scaled by ss: sample v' sees the direction of image row (v' - (ss - 1) / 2) / ss.
  PinholeCamera tall = camera;
  tall.height = camera.height * ss;
  tall.fy = camera.fy * ss;
  tall.cy = ss * (camera.cy + 0.5) - 0.5;
  render::RenderOptions ro;
  ro.compute_radiance = false;
  ro.shadows = false;
  ro.body_radius_m = options_.body_radius_m;
  ro.lod_error_px = raster_.lod_error_px;

  std::vector<HorizonCurve> out(poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    const CameraPose& pose = poses[k];
    const double z = EyeHeight(pose.position);
    UploadWindow(pose.position.x_m, pose.position.y_m);
    ro.curvature_centre_xy_m = Eigen::Vector2d(pose.position.x_m, pose.position.y_m);
    const Rigid3d world_from_camera(pose.WorldFromCameraRotation(),
                                    Eigen::Vector3d(pose.position.x_m, pose.position.y_m, z));
    render::RenderedView view;
    {
      ScopedStageTimer timer(timing_, "render");
      view = renderer_->Render(tall, world_from_camera, ro);
    }
    ScopedStageTimer timer(timing_, "curve");
    HorizonCurve& c = out[k];
    c.width = camera.width;
    c.height = camera.height;
    c.eye_z_m = z;
    c.row_px.resize(static_cast<size_t>(camera.width));
    const int H = camera.height;
    for (int u = 0; u < camera.width; ++u) {
      int first_ground = tall.height;
      for (int v = 0; v < tall.height; ++v) {
        if (view.sky_mask(u, v) == 0) {
          first_ground = v;
          break;
        }
      }
      float row = HorizonCurve::kNoGround;
      if (first_ground < tall.height) {
        // The boundary lies between samples first_ground - 1 and first_ground: take the middle.
        const double r = static_cast<double>(first_ground) / ss - 0.5;
        row = r <= 0      ? HorizonCurve::kNoSky
              : r > H - 1 ? HorizonCurve::kNoGround
                          : static_cast<float>(r);
      }
      c.row_px[static_cast<size_t>(u)] = row;
    }
    SetCurveAngles(c, camera, world_from_camera);
  }
  return out;
}

}  // namespace terranav::horizon
