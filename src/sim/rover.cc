// Rover traverse: poses along a polyline at constant speed, attitude from the least-squares plane
// through the four wheel contact heights (the gravity model of terranav/terrain/contact_plane.h),
// wheel odometry (wheels with slip, a gyro with bias and noise) and a noisy accelerometer.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sim/internal/dataset.h"
#include "sim/internal/random.h"
#include "terranav/core/error.h"
#include "terranav/sim/scenario.h"
#include "terranav/terrain/contact_plane.h"

namespace terranav::sim {

RoverOptions::RoverOptions() {
  path_xy_m = {Eigen::Vector2d(2, -6), Eigen::Vector2d(3, -2), Eigen::Vector2d(5, 2)};
  stereo.sensor.noise_sigma_dn = 1.0;
  stereo.render.shadow_radius_m = 40;
  stereo.render.sun_direction_world = SunDirection(135 * M_PI / 180, 35 * M_PI / 180);
}

void RoverOptions::Validate() const {
  TN_OPTIONS_SCOPE("RoverOptions");
  TN_CHECK(path_xy_m.size() >= 2, InvalidArgument,
           "RoverOptions.path_xy_m: " << path_xy_m.size()
                                      << " waypoints; an impossible path needs at least 2");
  for (size_t i = 0; i < path_xy_m.size(); ++i) {
    TN_CHECK(path_xy_m[i].allFinite(), InvalidArgument,
             "RoverOptions.path_xy_m[" << i << "]: must be finite");
  }
  TN_CHECK(std::isfinite(speed_mps) && speed_mps > 0, InvalidArgument,
           "RoverOptions.speed_mps=" << speed_mps << ": must be > 0");
  TN_CHECK_OPTION_GT(frame_rate_hz, 0);
  TN_CHECK_OPTION_GE(max_duration_s, 0);
  // 16384 px: the largest OpenGL texture of common drivers (llvmpipe's); the renderer checks its
  // own context's limit too.
  TN_CHECK(width_px >= 16 && height_px >= 16 && width_px <= 16384 && height_px <= 16384,
           InvalidArgument,
           "RoverOptions: image " << width_px << "x" << height_px
                                  << " px must be from 16x16 to 16384x16384");
  TN_CHECK_OPTION_GE(max_frames, 1);
  TN_CHECK_OPTION_GT(focal_px, 0);
  TN_CHECK_OPTION_GT(baseline_m, 0);
  TN_CHECK_OPTION(std::isfinite(mast_forward_m), mast_forward_m, "must be finite");
  TN_CHECK_OPTION(std::abs(camera_tilt_rad) < M_PI / 2, camera_tilt_rad,
                  "must be in (-pi/2, pi/2)");
  TN_CHECK_OPTION_GT(mast_height_m, 0);
  TN_CHECK_OPTION_GT(wheelbase_m, 0);
  TN_CHECK_OPTION_GT(track_m, 0);
  TN_CHECK(max_tilt_rad > 0 && max_tilt_rad < M_PI / 2, InvalidArgument,
           "RoverOptions.max_tilt_rad=" << max_tilt_rad << ": must be in (0, pi/2)");
  // Limits of the odometry model (the same as `terranav simulate traverse`'s): a mean slip of
  // 80 % is a rover that barely moves (the per-step slip is clamped to 0.9, so the over-read
  // stays finite); a gyro bias or angle random walk of 10 deg/s (per sqrt(s)) turns a full circle
  // in 36 s at rest, no heading at all; 10 deg of gravity noise keeps it a small-angle model.
  TN_CHECK_OPTION(slip_mean >= 0 && slip_mean <= 0.8, slip_mean, "must be in [0, 0.8]");
  TN_CHECK_OPTION(slip_sigma >= 0 && slip_sigma <= 1, slip_sigma, "must be in [0, 1]");
  TN_CHECK_OPTION(slip_slope_gain_per_deg >= 0 && slip_slope_gain_per_deg <= 1,
                  slip_slope_gain_per_deg, "must be in [0, 1] per degree");
  TN_CHECK_OPTION(gyro_bias_deg_per_s >= 0 && gyro_bias_deg_per_s <= 10, gyro_bias_deg_per_s,
                  "must be in [0, 10]");
  TN_CHECK_OPTION(gyro_noise_deg_per_sqrt_s >= 0 && gyro_noise_deg_per_sqrt_s <= 10,
                  gyro_noise_deg_per_sqrt_s, "must be in [0, 10]");
  TN_CHECK_OPTION(gravity_noise_deg >= 0 && gravity_noise_deg <= 10, gravity_noise_deg,
                  "must be in [0, 10]");
  stereo.render.Validate();
  stereo.sensor.Validate();
  // The frame count, in double before anything is allocated: 1e-9 m/s asks for 1e10 frames.
  double length_m = 0;
  for (size_t i = 1; i < path_xy_m.size(); ++i)
    length_m += (path_xy_m[i] - path_xy_m[i - 1]).norm();
  double duration_s = length_m / speed_mps;
  if (max_duration_s > 0) duration_s = std::min(duration_s, max_duration_s);
  const double frames = std::floor(duration_s * frame_rate_hz + 1e-9) + 1;
  TN_CHECK(frames <= max_frames, InvalidArgument,
           "RoverOptions: " << length_m << " m at " << speed_mps << " m/s and " << frame_rate_hz
                            << " Hz is " << frames << " frames, over max_frames=" << max_frames
                            << " (terranav simulate traverse --max-frames raises it)");
}

StereoRig RoverRig(const RoverOptions& o) {
  PinholeCamera c;
  c.width = o.width_px;
  c.height = o.height_px;
  c.fx = c.fy = o.focal_px;
  c.cx = 0.5 * (c.width - 1);
  c.cy = 0.5 * (c.height - 1);
  StereoRig rig;
  rig.left = rig.right = c;
  rig.right_from_left =
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(-o.baseline_m, 0, 0));
  return rig;
}

Rigid3d RoverFromLeftCamera(const RoverOptions& o) {
  const double t = o.camera_tilt_rad;
  const Eigen::Vector3d z(std::cos(t), 0, std::sin(t)), x(0, -1, 0);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, Eigen::Vector3d(o.mast_forward_m, 0.5 * o.baseline_m, o.mast_height_m));
}

Rigid3d SettleRover(const Terrain& terrain, double x, double y, double yaw, const RoverOptions& o) {
  terrain::ChassisGeometry chassis;
  chassis.wheelbase_m = o.wheelbase_m;
  chassis.track_m = o.track_m;
  chassis.max_tilt_rad = o.max_tilt_rad;
  const terrain::ContactPlaneResult r = terrain::SettleOnContactPlane(
      [&terrain](double px, double py) { return terrain.HeightAt(px, py); }, x, y,
      Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), chassis);
  TN_CHECK(r.termination != terrain::ContactPlaneTermination::kOffTerrain, InvalidArgument,
           "impossible path: wheel contact at (" << r.off_terrain_contact_xy_m.x() << ", "
                                                 << r.off_terrain_contact_xy_m.y()
                                                 << ") m is off the terrain");
  TN_CHECK(r.success, InvalidArgument,
           "impossible path: the rover at ("
               << x << ", " << y << ") m would tilt " << r.tilt_rad * 180 / M_PI
               << " deg, more than max_tilt " << o.max_tilt_rad * 180 / M_PI << " deg");
  return r.site_from_rover;
}

double TraverseGyroBias(const RoverOptions& o) {
  internal::Rng sign(o.seed ^ 0x6B1A5ull);
  const double bias_rad_per_s = o.gyro_bias_deg_per_s * M_PI / 180;
  return (sign.Next() & 1) ? bias_rad_per_s : -bias_rad_per_s;
}

namespace {

// Yaw (counter-clockwise from east) of the rover's x axis, and its pitch (nose up positive).
double YawOf(const Rigid3d& site_from_rover) {
  const Eigen::Vector3d fx = site_from_rover.RotationMatrix().col(0);
  return std::atan2(fx.y(), fx.x());
}
double PitchOf(const Rigid3d& site_from_rover) {
  return std::asin(std::clamp(site_from_rover.RotationMatrix()(2, 0), -1.0, 1.0));
}
// The pitch the rover reads from its gravity direction (rover frame, towards the ground).
double PitchFromGravity(const Eigen::Vector3d& g) {
  return std::asin(std::clamp(-g.x(), -1.0, 1.0));
}

}  // namespace

std::vector<RoverFrame> PlanTraverse(const Terrain& terrain, const RoverOptions& o) {
  o.Validate();
  std::vector<double> cum = {0};
  for (size_t i = 1; i < o.path_xy_m.size(); ++i)
    cum.push_back(cum.back() + (o.path_xy_m[i] - o.path_xy_m[i - 1]).norm());
  TN_CHECK(cum.back() > 0, InvalidArgument,
           "impossible path: the waypoints have zero total length");
  double duration = cum.back() / o.speed_mps;
  if (o.max_duration_s > 0) duration = std::min(duration, o.max_duration_s);
  // At most max_frames (Validate counted them in double before any allocation).
  const int count = static_cast<int>(std::floor(duration * o.frame_rate_hz + 1e-9)) + 1;
  internal::Rng rng(o.seed ^ 0x0D0E7E11ull);
  const double gyro_bias = TraverseGyroBias(o);
  const double dt = 1 / o.frame_rate_hz;
  const double gyro_noise_rad_per_sqrt_s = o.gyro_noise_deg_per_sqrt_s * M_PI / 180;
  const Rigid3d rover_from_left = RoverFromLeftCamera(o);
  std::vector<RoverFrame> frames;
  size_t seg = 0;
  double prev_yaw = 0;
  for (int k = 0; k < count; ++k) {
    const double t = k / o.frame_rate_hz;
    const double s = std::min(o.speed_mps * t, cum.back());
    while (seg + 2 < cum.size() && s > cum[seg + 1]) ++seg;
    while (seg + 1 < cum.size() && cum[seg + 1] - cum[seg] <= 0) ++seg;  // skip repeated waypoints
    const Eigen::Vector2d a = o.path_xy_m[seg],
                          b = o.path_xy_m[std::min(seg + 1, o.path_xy_m.size() - 1)];
    const double len = (b - a).norm();
    const Eigen::Vector2d p = len > 0 ? Eigen::Vector2d(a + (b - a) * ((s - cum[seg]) / len)) : a;
    const double yaw = len > 0 ? std::atan2(b.y() - a.y(), b.x() - a.x()) : prev_yaw;
    RoverFrame f;
    f.index = k;
    f.time_s = t;
    f.site_from_rover = SettleRover(terrain, p.x(), p.y(), yaw, o);
    f.site_from_left = f.site_from_rover * rover_from_left;
    const Eigen::Vector3d cam = f.site_from_left.translation();
    TN_CHECK(terrain.Contains(cam.x(), cam.y()) && cam.z() > terrain.HeightAt(cam.x(), cam.y()),
             InvalidArgument,
             "impossible path: the camera at t=" << t << " s is off or under the terrain");
    // The accelerometer: the true gravity direction turned by a roll and a pitch error.
    const Eigen::Vector3d true_down =
        f.site_from_rover.rotation().conjugate() * Eigen::Vector3d(0, 0, -1);
    const double gravity_noise_rad = o.gravity_noise_deg * M_PI / 180;
    const double roll_error = gravity_noise_rad * rng.Normal();
    const double pitch_error = gravity_noise_rad * rng.Normal();
    f.gravity_direction_rover =
        (Eigen::AngleAxisd(roll_error, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(pitch_error, Eigen::Vector3d::UnitY()) * true_down)
            .normalized();
    if (k == 0) {  // the start pose is known
      f.odometry = Eigen::Vector3d(f.site_from_rover.translation().x(),
                                   f.site_from_rover.translation().y(), YawOf(f.site_from_rover));
    } else {
      const RoverFrame& prev = frames.back();
      // The gyro: the true heading change, the bias over the step, the angle random walk.
      const double dyaw =
          std::remainder(YawOf(f.site_from_rover) - YawOf(prev.site_from_rover), 2 * M_PI);
      const double yaw0 = prev.odometry.z();
      const double yaw1 = std::remainder(
          yaw0 + dyaw + gyro_bias * dt + gyro_noise_rad_per_sqrt_s * std::sqrt(dt) * rng.Normal(),
          2 * M_PI);
      // The wheels: the travelled distance over-read by slip, more uphill.
      const double ds =
          (f.site_from_rover.translation() - prev.site_from_rover.translation()).norm();
      const double uphill_deg =
          std::max(0.0, 0.5 * (PitchOf(prev.site_from_rover) + PitchOf(f.site_from_rover))) * 180 /
          M_PI;
      f.slip = std::clamp(
          o.slip_mean + o.slip_slope_gain_per_deg * uphill_deg + o.slip_sigma * rng.Normal(), 0.0,
          0.9);
      const double ds_wheel = ds / (1 - f.slip);  // slipping wheels turn further than the rover
      f.wheel_distance_m = prev.wheel_distance_m + ds_wheel;
      // Dead reckoning: the wheel distance on the horizontal by the accelerometer's pitch, along
      // the gyro's mean heading over the step.
      const double pitch = 0.5 * (PitchFromGravity(prev.gravity_direction_rover) +
                                  PitchFromGravity(f.gravity_direction_rover));
      const double mid = yaw0 + 0.5 * std::remainder(yaw1 - yaw0, 2 * M_PI);
      const double ds_h = ds_wheel * std::cos(pitch);
      f.odometry = Eigen::Vector3d(prev.odometry.x() + ds_h * std::cos(mid),
                                   prev.odometry.y() + ds_h * std::sin(mid), yaw1);
    }
    prev_yaw = yaw;
    frames.push_back(f);
  }
  return frames;
}

TraverseResult RunTraverseScenario(Scene& scene, const RoverOptions& o, const std::string& out_dir,
                                   const ProgressFn& progress) {
  TraverseResult res;
  res.frames = PlanTraverse(scene.terrain(), o);
  res.rig = RoverRig(o);
  internal::DatasetWriter writer(out_dir, "traverse", scene.terrain(),
                                 "x east, y north, z up, metres", o.seed);
  writer.WriteTerrain(scene.terrain());
  // The track CSV of README.md, "Simulated dataset", for the odometry (observed; unknown values
  // left empty) and the true poses.
  const char* header =
      "index,time_s,x_m,y_m,z_m,heading_deg,pitch_deg,roll_deg,sigma_x_m,sigma_y_m,sigma_heading_"
      "deg,status\n";
  std::string odometry_csv = header, true_csv = header;
  nlohmann::json frames = nlohmann::json::array(), true_frames = nlohmann::json::array();
  for (const RoverFrame& fr : res.frames) {
    const StereoFrame f =
        RenderStereo(scene, res.rig, fr.site_from_left, o.stereo, o.seed * 100003 + fr.index);
    char stem[64];
    std::snprintf(stem, sizeof(stem), "frames/f%04d_", fr.index);
    // Odometry heading: yaw (counter-clockwise from east) turned into clockwise from north.
    const double odo_heading_deg =
        internal::HeadingDeg(std::cos(fr.odometry.z()), std::sin(fr.odometry.z()));
    const Eigen::Vector3d hpr = internal::HeadingPitchRollDeg(fr.site_from_rover);
    const Eigen::Vector3d true_gravity_rover =
        fr.site_from_rover.rotation().conjugate() * Eigen::Vector3d(0, 0, -1);
    nlohmann::json observed = {
        {"index", fr.index},
        {"time_s", fr.time_s},
        {"odometry",
         {{"x_m", fr.odometry.x()}, {"y_m", fr.odometry.y()}, {"heading_deg", odo_heading_deg}}},
        {"gyro_heading_deg", odo_heading_deg},
        {"wheel_distance_m", fr.wheel_distance_m},
        {"gravity_direction_rover", internal::Vec3Json(fr.gravity_direction_rover)}};
    const Eigen::Vector3d p = fr.site_from_rover.translation();
    nlohmann::json truth = {
        {"index", fr.index},
        {"time_s", fr.time_s},
        {"odometry", {{"x_m", p.x()}, {"y_m", p.y()}, {"heading_deg", hpr.x()}}},
        {"gravity_direction_rover", internal::Vec3Json(true_gravity_rover)},
        {"slip", fr.slip}};
    writer.WriteStereoFrame(stem, f, /*rectified_images=*/false, observed, truth);
    const Rigid3d site_from_right = fr.site_from_left * res.rig.right_from_left.Inverse();
    truth["poses"] = {{"site_from_rover", internal::PoseJson(fr.site_from_rover)},
                      {"site_from_left_camera", internal::PoseJson(fr.site_from_left)},
                      {"site_from_right_camera", internal::PoseJson(site_from_right)}};
    frames.push_back(observed);
    true_frames.push_back(truth);
    char line[320];
    std::snprintf(line, sizeof(line), "%d,%.6f,%.6f,%.6f,,%.6f,,,,,,dead_reckoning\n", fr.index,
                  fr.time_s, fr.odometry.x(), fr.odometry.y(), odo_heading_deg);
    odometry_csv += line;
    std::snprintf(line, sizeof(line), "%d,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,%.6f,0,0,0,truth\n",
                  fr.index, fr.time_s, p.x(), p.y(), p.z(), hpr.x(), hpr.y(), hpr.z());
    true_csv += line;
    if (progress) progress(fr.index + 1, static_cast<int>(res.frames.size()));
  }
  nlohmann::json path = nlohmann::json::array();
  for (const auto& w : o.path_xy_m) path.push_back({w.x(), w.y()});
  const nlohmann::json frame_definitions = {
      {"rover",
       "x forward, y left, z up; origin on the wheels' contact plane below the chassis centre"},
      {"camera",
       "OpenCV: x right, y down, z forward; pixel (0,0) is the centre of the top-left pixel"},
      {"odometry",
       "dead reckoning in the site frame from start_pose; heading of the rover's x axis, clockwise "
       "from north"},
      {"gyro",
       "gyro_heading_deg: the gyro's heading, integrated from start_pose's; the odometry's"},
      {"wheels", "wheel_distance_m: the wheels' path length since the start, slip included"},
      {"gravity",
       "gravity_direction_rover: unit vector towards the ground in the rover frame, as the "
       "accelerometer reads it (odometry_model.gravity_noise_deg in roll and pitch)"}};
  nlohmann::json& m = writer.manifest();
  m["frame_definitions"] = frame_definitions;
  m["rig"] = internal::RigJson(res.rig);
  m["rover_from_left_camera"] = internal::PoseJson(RoverFromLeftCamera(o));
  m["chassis"] = {{"wheelbase_m", o.wheelbase_m}, {"track_m", o.track_m}};
  m["frame_rate_hz"] = o.frame_rate_hz;
  m["start_pose"] = {{"site_from_rover", internal::PoseJson(res.frames.front().site_from_rover)}};
  // The rover's specification of its sensors (what it knows, not what this traverse drew).
  m["odometry_model"] = {{"slip_mean", o.slip_mean},
                         {"slip_sigma", o.slip_sigma},
                         {"slip_slope_gain_per_deg", o.slip_slope_gain_per_deg},
                         {"gyro_bias_deg_per_s", o.gyro_bias_deg_per_s},
                         {"gyro_noise_deg_per_sqrt_s", o.gyro_noise_deg_per_sqrt_s},
                         {"gravity_noise_deg", o.gravity_noise_deg}};
  m["track_csv"] = writer.WriteText("odometry.csv", odometry_csv, /*is_truth=*/false);
  m["frames"] = frames;
  nlohmann::json& t = writer.truth();
  t["render"] = internal::RenderJson(o.stereo.render, o.stereo.sensor);
  t["rig"] = internal::RigJson(res.rig);  // the rover's rig is not perturbed: true = nominal
  t["rover_from_left_camera"] = internal::PoseJson(RoverFromLeftCamera(o));
  t["path"] = {{"waypoints_xy_m", path}, {"speed_mps", o.speed_mps}};
  // What this traverse drew: the gyro's signed bias (frames[].slip holds each step's slip).
  t["odometry_model"] = {{"gyro_bias_deg_per_s", TraverseGyroBias(o) * 180 / M_PI}};
  t["formats"] = {
      {"depth", "PFM, metres along the optical axis, +inf on sky"},
      {"disparity", "PFM, x_right = x_left - d, d = f * B / Z, 0 on sky (the rig is rectified)"},
      {"sky_mask", "PNG, 255 sky, 0 ground"}};
  t["track_csv"] = writer.WriteText("track.csv", true_csv, /*is_truth=*/true);
  t["frames"] = true_frames;
  writer.Finish();
  return res;
}

}  // namespace terranav::sim
