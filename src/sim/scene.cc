// Scene upload, rectification and stereo rendering with ground-truth disparity.
#include <cmath>

#include "terranav/core/error.h"
#include "terranav/sim/scenario.h"
#include "terranav/stereo/rectify.h"

namespace terranav::sim {

Eigen::Vector3d SunDirection(double az, double el) {
  return Eigen::Vector3d(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
}

namespace {
render::HeightfieldLayer LayerOf(const Terrain& t) {
  render::HeightfieldLayer l;
  l.height_m = t.height_m.view();
  l.origin_x_m = t.origin_x_m;
  l.origin_y_m = t.origin_y_m;
  l.posting_m = t.posting_m;
  if (!t.albedo.empty()) l.albedo_texture = t.albedo.view();
  return l;
}
}  // namespace

Scene::Scene(std::shared_ptr<render::EglContext> context, const Terrain& fine,
             const Terrain* coarse)
    : fine_(fine), renderer_(render::HeightfieldRenderer::Create(std::move(context))) {
  fine.Validate("Scene terrain");
  std::vector<render::HeightfieldLayer> layers;
  xmin_ = fine.XMin();
  xmax_ = fine.XMax();
  ymin_ = fine.YMin();
  ymax_ = fine.YMax();
  if (coarse != nullptr) {
    coarse->Validate("Scene coarse terrain");
    layers.push_back(LayerOf(*coarse));
    xmin_ = std::min(xmin_, coarse->XMin());
    xmax_ = std::max(xmax_, coarse->XMax());
    ymin_ = std::min(ymin_, coarse->YMin());
    ymax_ = std::max(ymax_, coarse->YMax());
  }
  layers.push_back(LayerOf(fine));
  renderer_->SetLayers(layers);
}

render::RenderedView Scene::Render(const PinholeCamera& camera, const Rigid3d& site_from_camera,
                                   const render::RenderOptions& options) {
  const Eigen::Vector3d c = site_from_camera.translation();
  TN_CHECK(c.x() >= xmin_ && c.x() <= xmax_ && c.y() >= ymin_ && c.y() <= ymax_, InvalidArgument,
           "camera at (" << c.x() << ", " << c.y() << ", " << c.z()
                         << ") m is outside the terrain [" << xmin_ << ", " << xmax_ << "] x ["
                         << ymin_ << ", " << ymax_ << "] m");
  const double h = fine_.HeightAt(c.x(), c.y());
  TN_CHECK(std::isnan(h) || c.z() > h, InvalidArgument,
           "camera at (" << c.x() << ", " << c.y() << ", " << c.z()
                         << ") m is below the terrain surface (" << h << " m)");
  return renderer_->Render(camera, site_from_camera, options);
}

// The matcher's rectification (stereo::ComputeRectifiedRig, Bouguet's method), so that the
// simulator's rectified views and ground-truth disparity are exactly what StereoRectifier makes of
// the raw pair; the views are rendered with it directly rather than resampled.
Rectification ComputeRectification(const StereoRig& rig) {
  const stereo::RectifiedRig r = stereo::ComputeRectifiedRig(rig);
  Rectification out;
  PinholeCamera c;
  c.width = r.width;
  c.height = r.height;
  c.fx = c.fy = r.f_px;
  // One camera for both views: Bouguet's principal points are equal (CALIB_ZERO_DISPARITY); a
  // passthrough rig with different cx gets the left one for both (its views are re-rendered).
  c.cx = r.cx_left_px;
  c.cy = r.cy_px;
  out.camera = c;
  out.baseline_m = r.baseline_m;
  const Eigen::Matrix3d left_from_rect = r.rectified_from_left.transpose();
  out.left_from_rect_left = Rigid3d(left_from_rect, Eigen::Vector3d::Zero());
  out.right_from_rect_right =
      Rigid3d(Eigen::Matrix3d(rig.right_from_left.RotationMatrix() * left_from_rect),
              Eigen::Vector3d::Zero());
  return out;
}

namespace {
Image<float> DisparityFromDepth(const render::RenderedView& v, double f, double baseline) {
  Image<float> d(v.depth_m.width(), v.depth_m.height());
  for (int y = 0; y < d.height(); ++y) {
    for (int x = 0; x < d.width(); ++x) {
      const float z = v.depth_m(x, y);
      d(x, y) = std::isfinite(z) && z > 0 ? static_cast<float>(f * baseline / z) : 0.f;
    }
  }
  return d;
}
}  // namespace

StereoFrame RenderStereo(Scene& scene, const StereoRig& rig, const Rigid3d& site_from_left,
                         const StereoRenderOptions& o, uint64_t seed) {
  rig.Validate("RenderStereo rig");
  StereoFrame f;
  const Rigid3d site_from_right = site_from_left * rig.right_from_left.Inverse();
  f.left = scene.Render(rig.left, site_from_left, o.render);
  f.right = scene.Render(rig.right, site_from_right, o.render);
  f.left_image = render::ApplySensorModel(f.left.radiance, o.sensor, seed * 4 + 0);
  f.right_image = render::ApplySensorModel(f.right.radiance, o.sensor, seed * 4 + 1);
  if (!o.rectified) return f;
  // Rectified views are rendered directly (no resampling), with the sensor's noise but without
  // its vignetting and gradient, which belong to the raw optics.
  render::SensorOptions noise_only = o.sensor;
  noise_only.vignetting = 0;
  noise_only.gradient_x = 0;
  // Passthrough needs one camera for both views (Rectification::camera): equal cx as well.
  if (stereo::IsRectified(rig) && rig.left.cx == rig.right.cx) {
    f.rectification.camera = rig.left;
    f.rectification.baseline_m = rig.BaselineM();
    f.rect_left = f.left;
    f.rect_right = f.right;
    f.rect_left_image = f.left_image;
    f.rect_right_image = f.right_image;
  } else {
    f.rectification = ComputeRectification(rig);
    f.rect_left = scene.Render(f.rectification.camera,
                               site_from_left * f.rectification.left_from_rect_left, o.render);
    f.rect_right = scene.Render(f.rectification.camera,
                                site_from_right * f.rectification.right_from_rect_right, o.render);
    f.rect_left_image = render::ApplySensorModel(f.rect_left.radiance, noise_only, seed * 4 + 2);
    f.rect_right_image = render::ApplySensorModel(f.rect_right.radiance, noise_only, seed * 4 + 3);
  }
  const double fpx = f.rectification.camera.fx;
  f.disparity_left = DisparityFromDepth(f.rect_left, fpx, f.rectification.baseline_m);
  f.disparity_right = DisparityFromDepth(f.rect_right, fpx, f.rectification.baseline_m);
  return f;
}

}  // namespace terranav::sim
