// Simulator scenarios with ground truth: stereo rendering with rectified ground-truth disparity,
// the lander's pan-tilt ring/segment acquisition (the lander paper), a rover traverse with
// a contact-plane gravity model and wheel odometry (the rover-localization paper), the operator
// view mosaic (the lander paper's simulator), and the dataset layout they write (README.md,
// "Simulated dataset").
#pragma once

#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"
#include "terranav/render/heightfield_renderer.h"
#include "terranav/sim/terrain.h"

namespace terranav::sim {

// Called as progress(done, total) after each rendered frame or pair.
using ProgressFn = std::function<void(int done, int total)>;

// Sun direction (towards the sun) from azimuth (clockwise from north) and elevation [rad].
Eigen::Vector3d SunDirection(double azimuth_rad, double elevation_rad);

// A terrain (and an optional wide coarse one around it) uploaded to a renderer.
class Scene {
 public:
  // coarse may be null; it is drawn outside `fine` only. `fine` is kept by reference and must
  // outlive the Scene (the coarse grid is uploaded and may be freed).
  Scene(std::shared_ptr<render::EglContext> context, const Terrain& fine,
        const Terrain* coarse = nullptr);
  const Terrain& terrain() const { return fine_; }
  render::HeightfieldRenderer& renderer() { return *renderer_; }
  // Renders one view; throws InvalidArgument when the camera is outside the terrain's extent or
  // below its surface.
  render::RenderedView Render(const PinholeCamera& camera, const Rigid3d& site_from_camera,
                              const render::RenderOptions& options);

 private:
  const Terrain& fine_;
  std::unique_ptr<render::HeightfieldRenderer> renderer_;
  double xmin_, xmax_, ymin_, ymax_;
};

// Rectification of a rig (rotations only, a common pinhole camera): the matcher's own, Bouguet's
// method through stereo::ComputeRectifiedRig (stereo/rectify.h). Both rectified cameras share one
// orientation, their x axis along the baseline.
struct Rectification {
  PinholeCamera camera;  // shared by both rectified views, no distortion
  double baseline_m = 0;
  Rigid3d left_from_rect_left;  // rotation only
  Rigid3d right_from_rect_right;
};
Rectification ComputeRectification(const StereoRig& rig);

struct StereoRenderOptions {
  render::RenderOptions render;
  render::SensorOptions sensor;
  bool rectified = true;  // also render the rectified pair and its ground-truth disparity
};

struct StereoFrame {
  render::RenderedView left, right;  // raw cameras (depth along each optical axis)
  Image<uint8_t> left_image, right_image;
  Rectification rectification;
  render::RenderedView rect_left, rect_right;
  Image<uint8_t> rect_left_image, rect_right_image;
  // d = f * B / Z in the rectified left (right) view, x_right = x_left - d; 0 on sky.
  Image<float> disparity_left, disparity_right;
};
// When the rig is already rectified (stereo::IsRectified, and equal cx), the raw views are the
// rectified ones and are rendered once.
StereoFrame RenderStereo(Scene& scene, const StereoRig& rig, const Rigid3d& site_from_left,
                         const StereoRenderOptions& options, uint64_t noise_seed);

// ---------- lander ----------
struct Axis {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
};
// Pan-tilt head: site_from_head(pan, tilt) = site_from_mast * R(pan_axis, pan) * R(tilt_axis,
// tilt); the mast frame is the site frame moved up by mast_height_m. At pan = tilt = 0 the head
// looks north (head x east, y north, z up); pan is clockwise from north about the nominal axis
// (0,0,-1), tilt the elevation of the optical axes about (1,0,0).
struct PanTiltModel {
  double mast_height_m = 1.5;
  Axis pan_axis{Eigen::Vector3d(0, 0, -1), Eigen::Vector3d::Zero()};
  Axis tilt_axis{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::Zero()};
  Rigid3d head_from_left;
  Rigid3d head_from_right;
  Rigid3d SiteFromHead(double pan_rad, double tilt_rad) const;
};

struct LanderOptions {
  int image_size_px = 1024;  // square cameras
  double fov_rad = 23.0 * M_PI / 180;
  double baseline_m = 0.5;
  double vergence_rad = 1.5 * M_PI / 180;  // each camera toed in by this angle
  double mast_height_m = 1.5;
  double inner_range_m = 1.3;  // [m] ground distance of the first ring's lower edge
  double max_range_m = 20;     // [m] rings until the upper edge reaches beyond this
  double ring_overlap_rad = 2.0 * M_PI / 180;
  double segment_overlap_rad = 4.0 * M_PI / 180;
  int max_rings = 0;  // 0: as many as max_range_m needs
  // Pairs rendered; 0: the whole ring/segment layout. N > 0: the first N pairs of the layout read
  // segment by segment (every ring of segment 0, then every ring of segment 1, ...), so that
  // N > rings has neighbours in pan and in tilt (9 of the 3 default rings: segments 0-2 of
  // each). At most the layout's pairs (PlanLanderLayout). Each pair is the same as in the whole
  // acquisition (its encoder readings and image noise); the dataset lists the chosen pairs in
  // acquisition order (ring by ring) with the layout's rings and segments_per_ring.
  int max_pairs = 0;
  // True minus nominal: axis directions tilted by up to this angle, axis points moved, the
  // left-right rotation perturbed about a random axis, encoder readings with Gaussian noise.
  double axis_perturbation_rad = 0.5 * M_PI / 180;
  double axis_offset_m = 0.005;
  double rig_rotation_perturbation_rad = 0.5 * M_PI / 180;
  double rig_translation_perturbation_m = 0.005;
  double encoder_noise_rad = 0.02 * M_PI / 180;
  // A chosen true relative rotation of the cameras (the rig's right_from_left rotation):
  // rig_rotation_rad in [0, pi/2] about rig_rotation_axis (camera frame: x right, y down, z
  // forward; (0,1,0) verges the rig, 2 x vergence_rad of the default design). Each camera is
  // turned by half of it from straight ahead, and vergence_rad is unused; the nominal rig (the
  // manifest's head) is then off from this truth by rig_rotation_perturbation_rad about a random
  // axis and rig_translation_perturbation_m (the left camera's mount shared). NaN: the design
  // from vergence_rad is nominal and the truth is perturbed from it.
  double rig_rotation_rad = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d rig_rotation_axis = Eigen::Vector3d::UnitY();  // finite, non-zero; normalised
  StereoRenderOptions stereo;
  uint64_t seed = 1;
  LanderOptions();  // sensor defaults: vignetting 0.15, gradient 0.05, noise 1 DN
  void Validate() const;
};

// The ring/segment layout of an acquisition: the tilt of each ring (its optical axes' elevation,
// negative downwards, inner ring first) and the segments of every ring (pans 2 pi k / segments).
struct LanderLayout {
  std::vector<double> tilts_rad;
  int segments = 0;
  int rings() const { return static_cast<int>(tilts_rad.size()); }
  int pairs() const { return rings() * segments; }
  // Whether options.max_pairs keeps this pair.
  bool Selected(const LanderOptions& options, int ring, int segment) const;
};
LanderLayout PlanLanderLayout(const LanderOptions& options);

struct LanderPair {
  int ring = 0, segment = 0;
  double pan_rad = 0, tilt_rad = 0;                  // commanded = true angles
  double pan_encoder_rad = 0, tilt_encoder_rad = 0;  // reported, with noise
  Rigid3d site_from_left, site_from_right;
};
struct LanderResult {
  PanTiltModel nominal, truth;
  StereoRig nominal_rig, true_rig;
  std::vector<LanderPair> pairs;
  int visible_cells = 0;
};
// Renders every pair into out_dir (layout in the README): manifest.json and the raw images
// (observations), truth.json and truth/ (terrain, visibility, depths, sky masks, rectified views,
// disparities, true head and poses). The terrain's site origin must be under the pan-tilt unit.
LanderResult RunLanderScenario(Scene& scene, const LanderOptions& options,
                               const std::string& out_dir, const ProgressFn& progress = nullptr);

// ---------- rover ----------
struct RoverOptions {
  std::vector<Eigen::Vector2d> path_xy_m;  // waypoints in the site frame, >= 2, followed in order
  double speed_mps = 0.8;
  double frame_rate_hz = 2;
  double max_duration_s = 0;  // 0: the whole path
  // Most frames a traverse may have (path length / speed * frame rate + 1), checked before any
  // work: 1000 frames are 8 minutes of driving at 2 Hz and about 26 GB of dataset at the default
  // image size (four float32 truth maps and two raw images a frame).
  int max_frames = 1000;
  // Stereo camera (rover paper: 1388x1038, 3.5 mm lens, 0.30 m baseline; 6.45 um pixels).
  int width_px = 1388, height_px = 1038;
  double focal_px = 3.5e-3 / 6.45e-6;
  double baseline_m = 0.30;
  double mast_height_m = 1.2;  // camera height above the rover origin
  double mast_forward_m = 0.2;
  double camera_tilt_rad = -15.0 * M_PI / 180;  // elevation of the optical axes in the rover frame
  // Chassis: four contact points at (+-wheelbase/2, +-track/2); the rover rests on the least-
  // squares plane through their heights (a rocker-bogie averages them).
  double wheelbase_m = 0.8, track_m = 0.7;
  double max_tilt_rad = 25.0 * M_PI / 180;  // steeper contact planes make the path impossible
  // Wheel odometry, dead-reckoned in the site frame from the start pose (README.md, "Simulated
  // dataset", the odometry model; issue 15's defaults). Distance from the wheels: each step's
  // travelled (3D) distance over-read as ds / (1 - s), slip s ~ N(slip_mean +
  // slip_slope_gain_per_deg * max(0, uphill pitch [deg]), slip_sigma) clamped to [0, 0.9], then
  // put on the horizontal with the accelerometer's pitch. Slip grows uphill only: a wheel
  // climbing loose ground loses traction to the slope's component of gravity; downhill it is
  // taken as on the level. The default gain, 0.01 per degree, takes the 5 % of level ground to
  // 20 % at 15 deg and 30 % at max_tilt_rad's 25 deg, where the path is refused.
  double slip_mean = 0.05, slip_sigma = 0.03;
  double slip_slope_gain_per_deg = 0.01;
  // Heading from a yaw gyro integrated from the true start heading: the true heading change,
  // plus a bias constant over a traverse (the limit of a slowly varying bias), of magnitude
  // gyro_bias_deg_per_s and a sign drawn from the seed (the rover knows the magnitude, not the
  // sign), plus white rate noise, an angle random walk of gyro_noise_deg_per_sqrt_s. Degrees, as
  // the manifest records them (a rover's specification sheet's units).
  // 0.01 deg/s (36 deg/h) is a MEMS gyro's uncompensated in-run bias, the class of README.md's
  // odometry model (a fibre-optic gyro's, about 1 deg/h, would hold heading 36 times longer);
  // 0.005 deg/sqrt(s) (0.3 deg/sqrt(h)) is the same MEMS class's angle random walk.
  double gyro_bias_deg_per_s = 0.01;
  double gyro_noise_deg_per_sqrt_s = 0.005;
  // Gravity direction from an accelerometer: the true one turned by roll and pitch errors
  // ~ N(0, gravity_noise_deg) each, per frame. 0.05 deg is about 1 mg (atan(0.001) = 0.057 deg),
  // a MEMS accelerometer's noise and bias class after averaging over a frame.
  double gravity_noise_deg = 0.05;
  StereoRenderOptions stereo;
  uint64_t seed = 1;
  RoverOptions();
  void Validate() const;
};

struct RoverFrame {
  int index = 0;
  double time_s = 0;
  Rigid3d site_from_rover;  // rover frame: x forward, y left, z up; origin on the contact plane
  Rigid3d site_from_left;   // left camera
  // Observed: dead reckoning x_m, y_m and the gyro's yaw_rad (CCW from east) in the site frame;
  // the wheels' odometer (path length since the start, slip included); the accelerometer's
  // gravity direction (unit, towards the ground) in the rover frame.
  Eigen::Vector3d odometry{0, 0, 0};
  double wheel_distance_m = 0;
  Eigen::Vector3d gravity_direction_rover{0, 0, -1};
  // Truth: the slip of the step that ended at this frame (0 at frame 0).
  double slip = 0;
};
// Ground-truth poses along the path (no rendering): throws InvalidArgument for an impossible path
// (off the terrain, too steep, fewer than two distinct waypoints).
// The odometry of every frame (RoverFrame's observed fields) is computed here, without images.
std::vector<RoverFrame> PlanTraverse(const Terrain& terrain, const RoverOptions& options);
// The gyro bias of a traverse with these options [rad/s]: +-gyro_bias_deg_per_s in rad/s, sign from
// seed.
double TraverseGyroBias(const RoverOptions& options);
// The rover pose at (x, y, yaw) on the terrain (the gravity model); throws for impossible poses.
Rigid3d SettleRover(const Terrain& terrain, double x_m, double y_m, double yaw_rad,
                    const RoverOptions& options);
StereoRig RoverRig(const RoverOptions& options);
Rigid3d RoverFromLeftCamera(const RoverOptions& options);

struct TraverseResult {
  std::vector<RoverFrame> frames;
  StereoRig rig;
};
TraverseResult RunTraverseScenario(Scene& scene, const RoverOptions& options,
                                   const std::string& out_dir,
                                   const ProgressFn& progress = nullptr);

// ---------- operator view ----------
struct OperatorViewOptions {
  int panel_width_px = 640, panel_height_px = 480;
  Eigen::Vector3d rover_pose{3, 4, 0.5};  // x_m, y_m, yaw_rad of the rover
  render::RenderOptions render;
  RoverOptions rover;  // rig and chassis
};
// 2x2 mosaic: rover left and right camera, a free 3D view of the textured terrain with the rover
// and the lander, the rover-cab view. 8-bit grey with labels.
Image<uint8_t> RenderOperatorView(Scene& scene, const OperatorViewOptions& options);
// The mosaic as a dataset: out_dir/operator_view.png and manifest.json (the commanded rover
// position and heading, the panels' rig), truth.json and truth/ (terrain, the settled pose).
Image<uint8_t> RunOperatorViewScenario(Scene& scene, const OperatorViewOptions& options,
                                       const std::string& out_dir, uint64_t seed);

// ---------- dataset ----------
// A terrain-only dataset: manifest.json (the site frame) and truth.json with truth/terrain.tif
// (+ truth/albedo.png).
void WriteTerrainDataset(const Terrain& terrain, const std::string& out_dir, uint64_t seed,
                         const std::string& source);

}  // namespace terranav::sim
