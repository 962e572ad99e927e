// Lander scenario: the pan-tilt stereo head of the lander paper acquiring rings (tilt) of
// segments (pan) out to max_range_m, with true axes and rig perturbed from nominal.
#include <cmath>
#include <cstdio>

#include "sim/internal/dataset.h"
#include "sim/internal/random.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/sim/scenario.h"

namespace terranav::sim {
namespace {

Rigid3d RotationAbout(const Axis& a, double angle) {
  const Eigen::Matrix3d r = Eigen::AngleAxisd(angle, a.direction.normalized()).toRotationMatrix();
  return Rigid3d(r, a.point_m - r * a.point_m);
}

// The camera at x_m on the head's cross bar looking north with no vergence, turned by
// `turn` (a rotation in its own frame): head_from_camera = R0 * turn.
Rigid3d HeadFromCameraTurned(double x_m, const Eigen::Matrix3d& turn) {
  Eigen::Matrix3d r0;
  r0.col(0) = Eigen::Vector3d(1, 0, 0);
  r0.col(1) = Eigen::Vector3d(0, 0, -1);
  r0.col(2) = Eigen::Vector3d(0, 1, 0);
  return Rigid3d(Eigen::Matrix3d(r0 * turn), Eigen::Vector3d(x_m, 0.10, 0.15));
}

Rigid3d HeadFromCamera(double x_m, double yaw_in_rad) {
  // Camera z forward (north at pan 0, toed in towards the head's centre line), x right, y down.
  const Eigen::Vector3d z(std::sin(yaw_in_rad), std::cos(yaw_in_rad), 0);
  const Eigen::Vector3d x(std::cos(yaw_in_rad), -std::sin(yaw_in_rad), 0);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, Eigen::Vector3d(x_m, 0.10, 0.15));
}

Eigen::Vector3d RandomUnit(internal::Rng& rng) {
  Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  return v.normalized();
}

Eigen::Vector3d TiltDirection(const Eigen::Vector3d& d, double angle, internal::Rng& rng) {
  Eigen::Vector3d perp = RandomUnit(rng);
  perp = (perp - perp.dot(d) * d).normalized();
  return Eigen::AngleAxisd(angle, d.cross(perp).normalized()) * d;
}

}  // namespace

Rigid3d PanTiltModel::SiteFromHead(double pan_rad, double tilt_rad) const {
  const Rigid3d site_from_mast(Eigen::Quaterniond::Identity(),
                               Eigen::Vector3d(0, 0, mast_height_m));
  return site_from_mast * RotationAbout(pan_axis, pan_rad) * RotationAbout(tilt_axis, tilt_rad);
}

LanderOptions::LanderOptions() {
  stereo.sensor.vignetting = 0.15;
  stereo.sensor.gradient_x = 0.05;
  stereo.sensor.noise_sigma_dn = 1.0;
  stereo.render.shadow_radius_m = 30;
  stereo.render.sun_direction_world = SunDirection(135 * M_PI / 180, 35 * M_PI / 180);
}

void LanderOptions::Validate() const {
  TN_OPTIONS_SCOPE("LanderOptions");
  TN_CHECK_OPTION_IN(image_size_px, 16, 8192);
  TN_CHECK(fov_rad > 0.01 && fov_rad < 2.5, InvalidArgument,
           "LanderOptions.fov_rad=" << fov_rad << ": must be in (0.01, 2.5)");
  TN_CHECK_OPTION_GT(baseline_m, 0);
  TN_CHECK(std::abs(vergence_rad) < 0.5, InvalidArgument,
           "LanderOptions.vergence_rad=" << vergence_rad << ": must be below 0.5");
  TN_CHECK_OPTION_GT(mast_height_m, 0);
  TN_CHECK_OPTION_GT(inner_range_m, 0);
  TN_CHECK_OPTION_GT(max_range_m, 0);
  TN_CHECK(inner_range_m > 0 && max_range_m > inner_range_m, InvalidArgument,
           "LanderOptions: inner_range_m=" << inner_range_m << ", max_range_m=" << max_range_m
                                           << ": need 0 < inner_range_m < max_range_m");
  TN_CHECK(ring_overlap_rad >= 0 && ring_overlap_rad < fov_rad, InvalidArgument,
           "LanderOptions.ring_overlap_rad=" << ring_overlap_rad << ": must be in [0, fov)");
  TN_CHECK(segment_overlap_rad >= 0 && segment_overlap_rad < fov_rad, InvalidArgument,
           "LanderOptions.segment_overlap_rad=" << segment_overlap_rad << ": must be in [0, fov)");
  TN_CHECK_OPTION_GE(max_rings, 0);
  TN_CHECK_OPTION_GE(axis_perturbation_rad, 0);
  TN_CHECK_OPTION_GE(axis_offset_m, 0);
  TN_CHECK_OPTION_GE(rig_rotation_perturbation_rad, 0);
  TN_CHECK_OPTION_GE(rig_translation_perturbation_m, 0);
  TN_CHECK_OPTION_GE(encoder_noise_rad, 0);
  TN_CHECK(axis_perturbation_rad >= 0 && axis_offset_m >= 0 && rig_rotation_perturbation_rad >= 0 &&
               rig_translation_perturbation_m >= 0 && encoder_noise_rad >= 0,
           InvalidArgument, "LanderOptions: perturbations and noise must be >= 0");
  TN_CHECK_OPTION_GE(max_pairs, 0);
  if (!std::isnan(rig_rotation_rad)) {
    TN_CHECK_OPTION_IN(rig_rotation_rad, 0, M_PI / 2);
    TN_CHECK(rig_rotation_axis.allFinite() && rig_rotation_axis.norm() > 1e-9, InvalidArgument,
             "LanderOptions.rig_rotation_axis=(" << rig_rotation_axis.transpose()
                                                 << "): must be a finite non-zero vector");
  }
  stereo.render.Validate();
  stereo.sensor.Validate();
  const LanderLayout layout = PlanLanderLayout(*this);
  TN_CHECK(max_pairs <= layout.pairs(), InvalidArgument,
           "LanderOptions.max_pairs=" << max_pairs << ": more than the layout's " << layout.pairs()
                                      << " pairs (" << layout.tilts_rad.size() << " rings x "
                                      << layout.segments << " segments)");
}

LanderLayout PlanLanderLayout(const LanderOptions& o) {
  // Ring plan: depression of the optical axis per ring.
  LanderLayout l;
  double dep = std::atan2(o.mast_height_m, o.inner_range_m) - 0.5 * o.fov_rad;
  const double far_dep = std::atan2(o.mast_height_m, o.max_range_m);
  while (true) {
    l.tilts_rad.push_back(-dep);
    if (dep - 0.5 * o.fov_rad <= far_dep) break;
    if (o.max_rings > 0 && static_cast<int>(l.tilts_rad.size()) >= o.max_rings) break;
    dep -= o.fov_rad - o.ring_overlap_rad;
  }
  l.segments = static_cast<int>(std::ceil(2 * M_PI / (o.fov_rad - o.segment_overlap_rad)));
  return l;
}

bool LanderLayout::Selected(const LanderOptions& o, int ring, int segment) const {
  return o.max_pairs == 0 || segment * rings() + ring < o.max_pairs;
}

LanderResult RunLanderScenario(Scene& scene, const LanderOptions& o, const std::string& out_dir,
                               const ProgressFn& progress) {
  o.Validate();
  const Terrain& terrain = scene.terrain();
  const double ground = terrain.HeightAt(0, 0);
  TN_CHECK(std::isfinite(ground), InvalidArgument,
           "RunLanderScenario: the site origin (0, 0) is outside the terrain");
  internal::Rng rng(o.seed ^ 0x1A4D3E11ull);

  LanderResult res;
  PanTiltModel nominal;
  nominal.mast_height_m = ground + o.mast_height_m;
  nominal.head_from_left = HeadFromCamera(-0.5 * o.baseline_m, o.vergence_rad);
  nominal.head_from_right = HeadFromCamera(0.5 * o.baseline_m, -o.vergence_rad);
  const PinholeCamera cam = PinholeCamera::FromFov(o.image_size_px, o.image_size_px, o.fov_rad);
  res.nominal_rig.left = res.nominal_rig.right = cam;
  res.nominal_rig.right_from_left = nominal.head_from_right.Inverse() * nominal.head_from_left;

  PanTiltModel truth = nominal;
  truth.pan_axis.direction =
      TiltDirection(nominal.pan_axis.direction, o.axis_perturbation_rad * rng.Uniform(), rng);
  truth.pan_axis.point_m =
      nominal.pan_axis.point_m + o.axis_offset_m * rng.Uniform() * RandomUnit(rng);
  truth.tilt_axis.direction =
      TiltDirection(nominal.tilt_axis.direction, o.axis_perturbation_rad * rng.Uniform(), rng);
  truth.tilt_axis.point_m =
      nominal.tilt_axis.point_m + o.axis_offset_m * rng.Uniform() * RandomUnit(rng);
  const Eigen::Matrix3d dr =
      Eigen::AngleAxisd(o.rig_rotation_perturbation_rad, RandomUnit(rng)).toRotationMatrix();
  const Eigen::Vector3d dt = o.rig_translation_perturbation_m * RandomUnit(rng);
  res.true_rig = res.nominal_rig;
  if (std::isnan(o.rig_rotation_rad)) {  // the design is nominal, the truth perturbed from it
    res.true_rig.right_from_left = Rigid3d(dr * res.nominal_rig.right_from_left.RotationMatrix(),
                                           res.nominal_rig.right_from_left.translation() + dt);
    truth.head_from_right = truth.head_from_left * res.true_rig.right_from_left.Inverse();
  } else {
    // The chosen true rig, each camera turned by half the rotation (about the axis in the camera
    // frame, opposite senses): right_from_left = R(axis, angle/2) * R(axis, angle/2). The nominal
    // rig is off from it by the same perturbation (nominal = dr * true, the left camera shared).
    const Eigen::Vector3d axis = o.rig_rotation_axis.normalized();
    truth.head_from_left = HeadFromCameraTurned(
        -0.5 * o.baseline_m, Eigen::AngleAxisd(0.5 * o.rig_rotation_rad, axis).toRotationMatrix());
    truth.head_from_right = HeadFromCameraTurned(
        0.5 * o.baseline_m, Eigen::AngleAxisd(-0.5 * o.rig_rotation_rad, axis).toRotationMatrix());
    res.true_rig.right_from_left = truth.head_from_right.Inverse() * truth.head_from_left;
    res.nominal_rig.right_from_left = Rigid3d(dr * res.true_rig.right_from_left.RotationMatrix(),
                                              res.true_rig.right_from_left.translation() + dt);
    nominal.head_from_left = truth.head_from_left;
    nominal.head_from_right = nominal.head_from_left * res.nominal_rig.right_from_left.Inverse();
  }
  res.nominal = nominal;
  res.truth = truth;

  const LanderLayout layout = PlanLanderLayout(o);
  const std::vector<double>& tilts = layout.tilts_rad;
  const int segments = layout.segments;
  int total = 0;
  for (int ring = 0; ring < layout.rings(); ++ring) {
    for (int seg = 0; seg < segments; ++seg) total += layout.Selected(o, ring, seg);
  }
  internal::DatasetWriter writer(
      out_dir, "lander", terrain,
      "x east, y north, z up, metres; origin on the ground below the pan-tilt unit", o.seed);
  writer.WriteTerrain(terrain);

  Image<uint8_t> visibility(terrain.width(), terrain.height(), 1, 0);
  nlohmann::json pairs = nlohmann::json::array(), true_pairs = nlohmann::json::array();
  nlohmann::json rect;
  int done = 0;
  for (size_t ring = 0; ring < tilts.size(); ++ring) {
    for (int seg = 0; seg < segments; ++seg) {
      LanderPair p;
      p.ring = static_cast<int>(ring);
      p.segment = seg;
      p.pan_rad = 2 * M_PI * seg / segments;
      p.tilt_rad = tilts[ring];
      // Encoder noise and image noise as in the whole acquisition, left-out pairs included: a
      // pair of a part (max_pairs) is the same pair of the whole.
      p.pan_encoder_rad = p.pan_rad + o.encoder_noise_rad * rng.Normal();
      p.tilt_encoder_rad = p.tilt_rad + o.encoder_noise_rad * rng.Normal();
      if (!layout.Selected(o, p.ring, seg)) continue;
      const Rigid3d site_from_head = truth.SiteFromHead(p.pan_rad, p.tilt_rad);
      p.site_from_left = site_from_head * truth.head_from_left;
      p.site_from_right = site_from_head * truth.head_from_right;
      const int layout_index = p.ring * segments + seg;
      const StereoFrame f = RenderStereo(scene, res.true_rig, p.site_from_left, o.stereo,
                                         o.seed * 100003 + layout_index);

      char stem[64];
      std::snprintf(stem, sizeof(stem), "pairs/r%d_s%02d_", p.ring, p.segment);
      nlohmann::json observed = {{"ring", p.ring},
                                 {"segment", p.segment},
                                 {"encoder",
                                  {{"pan_deg", p.pan_encoder_rad * 180 / M_PI},
                                   {"tilt_deg", p.tilt_encoder_rad * 180 / M_PI}}}};
      nlohmann::json true_pair = {
          {"ring", p.ring},
          {"segment", p.segment},
          {"encoder",
           {{"pan_deg", p.pan_rad * 180 / M_PI}, {"tilt_deg", p.tilt_rad * 180 / M_PI}}}};
      writer.WriteStereoFrame(stem, f, /*rectified_images=*/true, observed, true_pair);

      // Visibility: a cell is seen by a camera when its surface point projects inside the image
      // and agrees with the rendered depth there (not occluded).
      const Rigid3d left_from_site = p.site_from_left.Inverse(),
                    right_from_site = p.site_from_right.Inverse();
      auto seen = [&](const Rigid3d& cam_from_site, const render::RenderedView& v,
                      const Eigen::Vector3d& pt) {
        const Eigen::Vector3d q = cam_from_site * pt;
        if (q.z() <= 0.05) return false;
        const double u = cam.fx * q.x() / q.z() + cam.cx, w = cam.fy * q.y() / q.z() + cam.cy;
        const int iu = static_cast<int>(std::lround(u)), iw = static_cast<int>(std::lround(w));
        if (iu < 0 || iw < 0 || iu >= cam.width || iw >= cam.height) return false;
        const double z = v.depth_m(iu, iw);
        return std::isfinite(z) && std::abs(z - q.z()) <= 0.01 * q.z() + 2 * terrain.posting_m;
      };
      const double reach = 1.5 * o.max_range_m;
      for (int r = 0; r < terrain.height(); ++r) {
        const double y = terrain.origin_y_m - r * terrain.posting_m;
        if (std::abs(y) > reach) continue;
        for (int c = 0; c < terrain.width(); ++c) {
          if (visibility(c, r)) continue;
          const double x = terrain.origin_x_m + c * terrain.posting_m;
          if (std::abs(x) > reach) continue;
          const Eigen::Vector3d pt(x, y, terrain.height_m(c, r));
          if (seen(left_from_site, f.left, pt) && seen(right_from_site, f.right, pt))
            visibility(c, r) = 1;
        }
      }

      const Rigid3d site_from_rect_left = p.site_from_left * f.rectification.left_from_rect_left;
      const Rigid3d site_from_rect_right =
          p.site_from_right * f.rectification.right_from_rect_right;
      true_pair["poses"] = {{"site_from_left_camera", internal::PoseJson(p.site_from_left)},
                            {"site_from_right_camera", internal::PoseJson(p.site_from_right)},
                            {"site_from_rect_left", internal::PoseJson(site_from_rect_left)},
                            {"site_from_rect_right", internal::PoseJson(site_from_rect_right)},
                            {"site_from_head", internal::PoseJson(site_from_head)}};
      pairs.push_back(observed);
      true_pairs.push_back(true_pair);
      res.pairs.push_back(p);
      ++done;
      if (progress) progress(done, total);
      if (done == 1) {  // the rectification is the same for every pair
        rect = {
            {"camera", internal::CameraJson(f.rectification.camera)},
            {"baseline_m", f.rectification.baseline_m},
            {"left_from_rect_left", internal::PoseJson(f.rectification.left_from_rect_left)},
            {"right_from_rect_right", internal::PoseJson(f.rectification.right_from_rect_right)}};
      }
    }
  }
  for (int r = 0; r < terrain.height(); ++r) {
    for (int c = 0; c < terrain.width(); ++c) res.visible_cells += visibility(c, r);
  }
  const std::string visibility_file = writer.WriteTruthMask("visibility.tif", terrain, visibility);

  auto axis_json = [](const Axis& a) {
    return nlohmann::json{{"direction", internal::Vec3Json(a.direction.normalized())},
                          {"point_m", internal::Vec3Json(a.point_m)}};
  };
  auto head_json = [&](const PanTiltModel& m, const StereoRig& rig) {
    return nlohmann::json{{"mast_height_m", m.mast_height_m},
                          {"pan_axis", axis_json(m.pan_axis)},
                          {"tilt_axis", axis_json(m.tilt_axis)},
                          {"head_from_left_camera", internal::PoseJson(m.head_from_left)},
                          {"head_from_right_camera", internal::PoseJson(m.head_from_right)},
                          {"rig", internal::RigJson(rig)}};
  };
  const nlohmann::json frame_definitions = {
      {"mast", "the site frame raised by mast_height_m"},
      {"head", "pan-tilt head: x east, y north, z up at pan = tilt = 0"},
      {"camera",
       "OpenCV: x right, y down, z forward; pixel (0,0) is the centre of the top-left pixel"},
      {"pan_tilt_model",
       "site_from_head = site_from_mast * R(pan_axis, pan) * R(tilt_axis, tilt), rotations about "
       "axes through point_m; pan clockwise from north, tilt the elevation of the optical axes"}};
  nlohmann::json& m = writer.manifest();
  m["frame_definitions"] = frame_definitions;
  m["head"] = head_json(nominal, res.nominal_rig);
  m["encoder_sigma_deg"] = o.encoder_noise_rad * 180 / M_PI;
  m["rings"] = tilts.size();
  m["segments_per_ring"] = segments;
  m["pairs"] = pairs;
  nlohmann::json& t = writer.truth();
  t["visibility"] = {{"file", visibility_file},
                     {"meaning", "1: cell seen by both cameras of at least one pair"},
                     {"cells", res.visible_cells}};
  t["render"] = internal::RenderJson(o.stereo.render, o.stereo.sensor);
  t["head"] = head_json(truth, res.true_rig);
  t["rectified"] = rect;
  t["formats"] = {
      {"depth", "PFM, metres along the optical axis, +inf on sky"},
      {"disparity", "PFM, rectified views, x_right = x_left - d, d = f * B / Z, 0 on sky"},
      {"sky_mask", "PNG, 255 sky, 0 ground"}};
  t["pairs"] = true_pairs;
  writer.Finish();
  return res;
}

}  // namespace terranav::sim
