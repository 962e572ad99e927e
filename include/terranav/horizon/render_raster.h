// Horizon camera curves by rasterisation, as the rover-localization paper does:
// the tile meshes of one pyramid level around the camera are drawn through EGL/OpenGL
// (render::HeightfieldRenderer, planet curvature as a d^2 / (2 R) drop about the camera) and the
// boundary of the rendered surface, the top of the ground in each column of the sky mask, is the
// horizon. The ray-cast HorizonRenderer (render.h) is the reference it is held against.
//
// Sub-pixel rows: the view is rendered with `row_supersampling` rows per image row (fy and cy
// scaled, so distortion models stay valid); the first ground sample from the top of a column
// gives the row to 1 / (2 * row_supersampling) px. Output: HorizonCurve (horizon_curve.h), in
// pixel-centre rows with its sentinels and angles, as HorizonRenderer::CameraCurve.
//
// Range: posts farther than HorizonRenderOptions::max_range_m (map distance) from the camera,
// and posts without data, are lowered far below the terrain, so they never reach the horizon
// (a cliff down to that sink is drawn instead; it lies below the horizon of any camera above
// the terrain). Level of detail: one level (RasterHorizonOptions::level) for the whole view,
// drawn with the renderer's chunked LOD at lod_error_px.
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/timing.h"
#include "terranav/horizon/render.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::render {
class EglContext;
class HeightfieldRenderer;
}  // namespace terranav::render

namespace terranav::horizon {

struct RasterHorizonOptions {
  int level = 0;               // pyramid level drawn, in [0, num_levels)
  int row_supersampling = 4;   // rendered rows per image row, in [1, 16]
  double lod_error_px = 0.25;  // renderer chunk LOD screen-space error [px], > 0
  // Largest window of posts uploaded per side; a range that needs more throws InvalidArgument
  // (choose a coarser level or a shorter range).
  int max_window_posts = 8192;
  void Validate() const;  // throws InvalidArgument naming field, value and rule
};

class RasterHorizonRenderer {
 public:
  // Creates an EGL context when `context` is null; throws DeviceUnavailableError when none can
  // be made (no EGL / OpenGL 4.5 on this machine), InvalidArgument on bad options.
  static std::unique_ptr<RasterHorizonRenderer> Create(
      std::shared_ptr<const terrain::TilePyramid> terrain, const HorizonRenderOptions& options,
      const RasterHorizonOptions& raster = {},
      std::shared_ptr<render::EglContext> context = nullptr);
  ~RasterHorizonRenderer();
  RasterHorizonRenderer(const RasterHorizonRenderer&) = delete;
  RasterHorizonRenderer& operator=(const RasterHorizonRenderer&) = delete;

  // Throws InvalidArgument when the camera lies outside the terrain, over no data or under it.
  HorizonCurve CameraCurve(const PinholeCamera& camera, const CameraPose& pose);
  // Poses at the same map position share one upload of the terrain window.
  std::vector<HorizonCurve> CameraCurves(const PinholeCamera& camera,
                                         std::span<const CameraPose> poses);

  const TimingReport& last_timing() const { return timing_; }
  const HorizonRenderOptions& options() const { return options_; }
  const RasterHorizonOptions& raster_options() const { return raster_; }

 private:
  RasterHorizonRenderer() = default;
  double EyeHeight(const Observer& observer) const;
  void UploadWindow(double x_m, double y_m);

  std::shared_ptr<const terrain::TilePyramid> terrain_;
  HorizonRenderOptions options_;
  RasterHorizonOptions raster_;
  std::shared_ptr<render::EglContext> context_;
  std::unique_ptr<render::HeightfieldRenderer> renderer_;
  bool have_window_ = false;
  double window_x_m_ = 0, window_y_m_ = 0;
  TimingReport timing_;
};

}  // namespace terranav::horizon
