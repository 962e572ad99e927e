// Operator view (the lander paper's simulator window): rover left/right cameras, a free
// 3D view of the textured terrain with rover and lander, and the rover-cab view, in one mosaic.
#include <opencv2/imgproc.hpp>

#include "sim/internal/dataset.h"
#include "terranav/core/error.h"
#include "terranav/sim/scenario.h"

namespace terranav::sim {
namespace {

Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ());
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitX();
  x.normalize();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, eye);
}

void Blit(Image<uint8_t>& dst, const Image<uint8_t>& src, int x0, int y0, const char* label) {
  for (int y = 0; y < src.height(); ++y) {
    for (int x = 0; x < src.width(); ++x) dst(x0 + x, y0 + y) = src(x, y);
  }
  cv::Mat m(dst.height(), dst.width(), CV_8UC1, dst.data(), dst.stride());
  cv::putText(m, label, cv::Point(x0 + 10, y0 + 28), cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(0),
              4, cv::LINE_AA);
  cv::putText(m, label, cv::Point(x0 + 10, y0 + 28), cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255),
              1, cv::LINE_AA);
}

}  // namespace

Image<uint8_t> RenderOperatorView(Scene& scene, const OperatorViewOptions& o) {
  TN_CHECK(o.panel_width_px >= 64 && o.panel_height_px >= 64, InvalidArgument,
           "OperatorViewOptions: panel " << o.panel_width_px << "x" << o.panel_height_px
                                         << " must be at least 64x64");
  const Terrain& t = scene.terrain();
  const Rigid3d site_from_rover =
      SettleRover(t, o.rover_pose.x(), o.rover_pose.y(), o.rover_pose.z(), o.rover);
  const double ground0 = t.HeightAt(0, 0);
  TN_CHECK(std::isfinite(ground0), InvalidArgument,
           "RenderOperatorView: the lander site (0, 0) is outside the terrain");

  std::vector<render::MeshObject> objects;
  auto add = [&](const Eigen::Vector3f& a, const Eigen::Vector3f& b, double albedo,
                 const Rigid3d& pose) {
    render::MeshObject m = render::MakeBox(a, b, albedo);
    m.world_from_object = pose;
    objects.push_back(std::move(m));
  };
  const Rigid3d lander(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 0, ground0));
  add({-0.9f, -0.9f, 0.3f}, {0.9f, 0.9f, 1.1f}, 0.8, lander);
  add({-0.06f, -0.06f, 1.1f}, {0.06f, 0.06f, 1.45f}, 0.6, lander);
  add({-0.3f, -0.05f, 1.45f}, {0.3f, 0.1f, 1.6f}, 0.4, lander);
  for (int k = 0; k < 4; ++k) {
    const float sx = k & 1 ? 1.f : -1.f, sy = k & 2 ? 1.f : -1.f;
    add({sx * 1.2f - 0.08f, sy * 1.2f - 0.08f, 0.f}, {sx * 1.2f + 0.08f, sy * 1.2f + 0.08f, 0.4f},
        0.6, lander);
  }
  const float mast = static_cast<float>(o.rover.mast_height_m);
  add({-0.5f, -0.4f, 0.25f}, {0.5f, 0.4f, 0.55f}, 0.75, site_from_rover);
  add({0.05f, -0.05f, 0.55f}, {0.15f, 0.05f, mast - 0.05f}, 0.5, site_from_rover);
  add({0.05f, -0.25f, mast - 0.05f}, {0.15f, 0.25f, mast + 0.05f}, 0.3, site_from_rover);
  for (int k = 0; k < 4; ++k) {
    const float x = (k & 1 ? 0.5f : -0.5f) * static_cast<float>(o.rover.wheelbase_m);
    const float y = (k & 2 ? 0.5f : -0.5f) * static_cast<float>(o.rover.track_m);
    add({x - 0.13f, y - 0.06f, 0.f}, {x + 0.13f, y + 0.06f, 0.26f}, 0.25, site_from_rover);
  }
  scene.renderer().SetObjects(objects);

  const int pw = o.panel_width_px, ph = o.panel_height_px;
  render::SensorOptions sensor;
  RoverOptions ro = o.rover;
  ro.width_px = pw;
  ro.height_px = ph;
  ro.focal_px = o.rover.focal_px * pw / o.rover.width_px;
  const StereoRig rig = RoverRig(ro);
  const Rigid3d site_from_left = site_from_rover * RoverFromLeftCamera(ro);
  const Rigid3d site_from_right = site_from_left * rig.right_from_left.Inverse();
  auto shot = [&](const PinholeCamera& cam, const Rigid3d& pose) {
    return render::ApplySensorModel(scene.Render(cam, pose, o.render).radiance, sensor, 0);
  };
  const Image<uint8_t> left = shot(rig.left, site_from_left);
  const Image<uint8_t> right = shot(rig.right, site_from_right);
  // Free view: behind and above the midpoint of rover and lander, clamped into the terrain.
  const Eigen::Vector3d rover_pos = site_from_rover.translation();
  Eigen::Vector3d target = 0.5 * (rover_pos + Eigen::Vector3d(0, 0, ground0));
  Eigen::Vector3d eye = target + Eigen::Vector3d(-7, -9, 7);
  eye.x() = std::clamp(eye.x(), t.XMin() + 0.5, t.XMax() - 0.5);
  eye.y() = std::clamp(eye.y(), t.YMin() + 0.5, t.YMax() - 0.5);
  eye.z() = std::max(eye.z(), t.HeightAt(eye.x(), eye.y()) + 2);
  const PinholeCamera free_cam = PinholeCamera::FromFov(pw, ph, 60 * M_PI / 180);
  const Image<uint8_t> free_view = shot(free_cam, LookAt(eye, target));
  // Cab: just ahead of the chassis, looking forward and a little down.
  const double tilt = -10 * M_PI / 180;
  Eigen::Matrix3d r;
  const Eigen::Vector3d z(std::cos(tilt), 0, std::sin(tilt)), x(0, -1, 0);
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  const Rigid3d rover_from_cab(r, Eigen::Vector3d(0.56, 0, 0.45));
  const PinholeCamera cab_cam = PinholeCamera::FromFov(pw, ph, 90 * M_PI / 180);
  const Image<uint8_t> cab = shot(cab_cam, site_from_rover * rover_from_cab);
  scene.renderer().SetObjects({});

  Image<uint8_t> mosaic(2 * pw, 2 * ph);
  Blit(mosaic, left, 0, 0, "rover left camera");
  Blit(mosaic, right, pw, 0, "rover right camera");
  Blit(mosaic, free_view, 0, ph, "free 3D view");
  Blit(mosaic, cab, pw, ph, "rover cab view");
  return mosaic;
}

Image<uint8_t> RunOperatorViewScenario(Scene& scene, const OperatorViewOptions& o,
                                       const std::string& out_dir, uint64_t seed) {
  const Image<uint8_t> mosaic = RenderOperatorView(scene, o);
  const Terrain& t = scene.terrain();
  internal::DatasetWriter writer(
      out_dir, "view", t, "x east, y north, z up, metres; origin on the ground below the lander",
      seed);
  writer.WriteTerrain(t);
  writer.WriteObservedImage("operator_view.png", mosaic);
  RoverOptions ro = o.rover;  // the panels' rig, as RenderOperatorView scales it
  ro.width_px = o.panel_width_px;
  ro.height_px = o.panel_height_px;
  ro.focal_px = o.rover.focal_px * o.panel_width_px / o.rover.width_px;
  const double yaw = o.rover_pose.z();
  const double heading_deg = internal::HeadingDeg(std::cos(yaw), std::sin(yaw));
  const Rigid3d site_from_rover = SettleRover(t, o.rover_pose.x(), o.rover_pose.y(), yaw, o.rover);
  nlohmann::json& m = writer.manifest();
  m["frame_definitions"] = {
      {"rover",
       "x forward, y left, z up; origin on the wheels' contact plane below the chassis centre"},
      {"camera",
       "OpenCV: x right, y down, z forward; pixel (0,0) is the centre of the top-left pixel"}};
  m["rig"] = internal::RigJson(RoverRig(ro));
  m["rover_from_left_camera"] = internal::PoseJson(RoverFromLeftCamera(ro));
  m["rover"] = {{"x_m", o.rover_pose.x()}, {"y_m", o.rover_pose.y()}, {"heading_deg", heading_deg}};
  m["operator_view"] = {
      {"image", "operator_view.png"},
      {"panels", {"rover left camera", "rover right camera", "free 3D view", "rover cab view"}},
      {"panel_width_px", o.panel_width_px},
      {"panel_height_px", o.panel_height_px}};
  nlohmann::json& tr = writer.truth();
  tr["render"] = internal::RenderJson(o.render, render::SensorOptions{});
  const Eigen::Vector3d p = site_from_rover.translation();
  tr["rover"] = {{"x_m", p.x()},
                 {"y_m", p.y()},
                 {"heading_deg", internal::HeadingPitchRollDeg(site_from_rover).x()},
                 {"poses", {{"site_from_rover", internal::PoseJson(site_from_rover)}}}};
  writer.Finish();
  return mosaic;
}

}  // namespace terranav::sim
