// Offscreen rasteriser of regular height grids (and small triangle meshes) for a pinhole camera at
// a pose: radiance (Lambert with a sun direction, cast shadows from a shadow map, Williams 1978),
// aerial perspective (haze) towards the horizon sky with range along the ray,
// depth along the optical axis, and a sky mask. Chunked level of detail with a screen-space
// geometric error bound and skirts against cracks (in the spirit of Ulrich 2002, "chunked LOD");
// planet curvature lowers terrain by d^2 / (2 R). EGL/OpenGL stay behind this header.
//
// Use (horizon rendering, simulator):
//   auto context = render::EglContext::Create();
//   auto renderer = render::HeightfieldRenderer::Create(context);
//   renderer->SetLayers({coarse_layer, fine_layer});          // coarse first, finer later
//   render::RenderedView v = renderer->Render(camera, world_from_camera, options);
//   // v.radiance (float), v.depth_m (+inf on sky), v.sky_mask (255 sky, 0 ground)
//   Image<uint8_t> img = render::ApplySensorModel(v.radiance, camera_sensor, seed);
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/render/egl_context.h"

namespace terranav::render {

// One regular height grid in the world (site) frame: x east, y north, z up, metres.
// Post (col, row) lies at x = origin_x_m + col * posting_m, y = origin_y_m - row * posting_m
// (row 0 is the northern edge, as in a north-up GeoTIFF).
struct HeightfieldLayer {
  ImageView<const float> height_m;  // finite heights, at least 2x2 posts
  double origin_x_m = 0;            // [m] x of column 0
  double origin_y_m = 0;            // [m] y of row 0
  double posting_m = 1;             // [m] > 0
  // Optional grey albedo (0..255 -> 0..1) spanning the grid from the first to the last post:
  // texel centres spread evenly over that rectangle, any size; empty: uniform `albedo`.
  ImageView<const uint8_t> albedo_texture;
  double albedo = 0.5;   // used when albedo_texture is empty, in [0, 1]
  int chunk_cells = 64;  // posts per chunk side minus one, power of two in [2, 256]
};

// A small triangle mesh (rover, lander, markers) in its own frame, placed by world_from_object.
struct MeshObject {
  std::vector<Eigen::Vector3f> vertices_m;
  std::vector<uint32_t> triangles;  // 3 indices per triangle
  Rigid3d world_from_object;
  double albedo = 0.7;
};
// An axis-aligned box [min, max] in the object frame, 12 triangles.
MeshObject MakeBox(const Eigen::Vector3f& min_m, const Eigen::Vector3f& max_m, double albedo);

struct RenderOptions {
  Eigen::Vector3d sun_direction_world{0.5, 0.3, 0.8};  // towards the sun, normalised inside
  double sun_irradiance = 1.0;  // radiance of a white surface facing the sun, >= 0
  double ambient = 0.08;        // radiance added everywhere on the ground (sky light), >= 0
  double sky_radiance = 0.55;   // radiance of sky pixels, >= 0
  // Brightening of the sky towards the horizon: sky_radiance * (1 + g * (1 - sin(elevation))).
  double sky_horizon_gain = 0.3;
  // Aerial perspective (haze): a surface at range d along the ray is seen as
  // L * exp(-d / V) + L_h * (1 - exp(-d / V)), L_h = sky_radiance * (1 + sky_horizon_gain) the
  // sky's radiance at the horizon. [m] V > 0; 0: no haze.
  double haze_visibility_m = 0;
  bool shadows = true;           // cast shadows from a shadow map around the camera
  int shadow_map_size = 2048;    // [texels] in [256, 8192]
  double shadow_radius_m = 100;  // [m] half-size of the shadowed square around the camera, > 0
  double body_radius_m = 0;      // [m] planet radius for the d^2/(2R) drop; 0: flat world
  Eigen::Vector2d curvature_centre_xy_m{0, 0};  // [m] where the drop is zero (tangent point)
  double lod_error_px = 0.5;     // [px] max screen-space height error of a chunk's level, > 0
  double near_m = 0.05;          // [m] near clip plane, > 0 (the far plane is at infinity)
  bool compute_radiance = true;  // false: depth and sky only (horizon rendering), faster
  void Validate() const;
};

struct RenderedView {
  Image<float> radiance;    // linear radiance per pixel (sky included)
  Image<float> depth_m;     // [m] camera-frame z of the surface, +inf on sky
  Image<uint8_t> sky_mask;  // 255 where no surface was hit, else 0
  long long triangles = 0;  // triangles submitted (LOD statistic)
};

// Camera sensor effects applied to radiance: DN = gain * radiance * falloff + noise, clamped and
// rounded to 8 bits. falloff = (1 - vignetting * r^2 / r_corner^2) * (1 + gradient_x * (x/(w-1) -
// 0.5)).
struct SensorOptions {
  double gain_dn = 255;       // DN per unit radiance, > 0
  double vignetting = 0;      // relative loss at the image corners, [0, 1)
  double gradient_x = 0;      // relative intensity change from the left to the right edge, (-1, 1)
  double noise_sigma_dn = 0;  // Gaussian read noise [DN], >= 0
  void Validate() const;
};
// Deterministic for a given seed (own Box-Muller on a 64-bit SplitMix stream).
Image<uint8_t> ApplySensorModel(ImageView<const float> radiance, const SensorOptions& options,
                                uint64_t seed);

class HeightfieldRenderer {
 public:
  static std::unique_ptr<HeightfieldRenderer> Create(std::shared_ptr<EglContext> context);
  virtual ~HeightfieldRenderer() = default;

  // Uploads the layers (copies them; the views may be freed afterwards). Layers are ordered from
  // coarse to fine: a layer is not drawn where the next layer covers the ground (minus one of its
  // postings), so a fine local model can sit inside a wide coarse one. Throws InvalidArgument.
  virtual void SetLayers(const std::vector<HeightfieldLayer>& layers) = 0;
  virtual void SetObjects(const std::vector<MeshObject>& objects) = 0;

  // Renders one view. Distortion of `camera` is honoured by rendering an undistorted view that
  // covers it and resampling (radiance bilinear; depth and sky nearest). Throws InvalidArgument.
  virtual RenderedView Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                              const RenderOptions& options) = 0;
  virtual const TimingReport& last_timing() const = 0;
};

}  // namespace terranav::render
