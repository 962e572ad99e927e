// Reader of a simulated dataset's manifest.json: what the lander or rover observes (raw images,
// encoder readings, the nominal head or rig, wheel odometry, gravity, timestamps, the start pose,
// the site frame); the layout is in README.md, "Simulated dataset". It never
// opens truth.json or truth/: pipeline code reads observations only.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/transform.h"

namespace terranav {

// The manifest and truth schema this library writes. Version 3 added the traverse's odometry
// model, gyro heading and wheel distance; the reader also reads version 2 (without them).
inline constexpr int kDatasetSchemaVersion = 3;
inline constexpr int kDatasetOldestSchemaVersion = 2;

struct DatasetAxis {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitZ();  // unit, site frame
  Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
};

// Pan-tilt head (lander): site_from_head = site_from_mast * R(pan_axis, pan) *
// R(tilt_axis, tilt); the mast frame is the site frame raised by mast_height_m. The manifest holds
// the nominal one; a calibrated one comes in a head-model JSON of the same schema
// (ReadHeadModelJson).
struct DatasetPanTiltHead {
  double mast_height_m = 0;
  DatasetAxis pan_axis, tilt_axis;
  // head_from_right_camera agrees with rig.right_from_left: right_from_left =
  // head_from_right_camera^-1 * head_from_left_camera (the readers check it).
  Rigid3d head_from_left_camera, head_from_right_camera;
  StereoRig rig;
};

// The pan-tilt model of README.md, "Simulated dataset": site_from_head = site_from_mast *
// R(pan_axis, pan_rad) * R(tilt_axis, tilt_rad), each R a rotation by the angle about the axis
// line through point_m with direction `direction` (right-handed about it; the nominal pan axis
// (0, 0, -1) makes pan clockwise from north), site_from_mast a translation by mast_height_m along
// site z. A camera's pose is SiteFromHead(...) * head.head_from_left_camera; pipeline code feeds
// it the encoder readings (DatasetLanderPair), never stored poses.
Rigid3d SiteFromHead(const DatasetPanTiltHead& head, double pan_rad, double tilt_rad);

struct DatasetLanderPair {
  int ring = 0, segment = 0;
  double pan_encoder_rad = 0;           // clockwise from north about the nominal pan axis
  double tilt_encoder_rad = 0;          // elevation of the optical axes
  std::string left_image, right_image;  // paths (the dataset folder joined with the manifest's)
};

// Dead-reckoned wheel odometry in the site frame.
struct DatasetOdometry {
  double x_m = 0, y_m = 0;
  double heading_rad = 0;  // of the rover's forward axis, clockwise from north
};

// The rover's specification of its odometry sensors (README.md, "Simulated dataset"): per-step
// wheel slip ~ N(slip_mean + slip_slope_gain_per_deg * uphill pitch [deg], slip_sigma), a gyro
// bias of this magnitude (sign unknown) and angle random walk, the accelerometer's roll and
// pitch noise. Schema version 2 has none (has_odometry_model false).
struct DatasetOdometryModel {
  bool has_odometry_model = false;
  double slip_mean = 0, slip_sigma = 0, slip_slope_gain_per_deg = 0;
  double gyro_bias_rad_per_s = 0, gyro_noise_rad_per_sqrt_s = 0;
  double gravity_noise_rad = 0;
};

struct DatasetTraverseFrame {
  int index = 0;
  double time_s = 0;
  std::string left_image, right_image;
  DatasetOdometry odometry;  // its heading is the gyro's
  // Schema version 3 (NaN in version 2): the gyro's heading (clockwise from north) and the
  // wheels' path length since the start, slip included.
  double gyro_heading_rad = std::numeric_limits<double>::quiet_NaN();
  double wheel_distance_m = std::numeric_limits<double>::quiet_NaN();
  Eigen::Vector3d gravity_direction_rover{0, 0, -1};  // unit vector, rover frame, as measured
};

struct DatasetManifest {
  std::string folder;    // the dataset folder the paths below are joined with
  std::string scenario;  // "terrain", "lander", "traverse" or "view"
  int schema_version = 0;
  std::string site_frame_definition;
  std::string site_crs_wkt;  // the site frame as a projected CRS (may be empty)
  double body_radius_m = 0;
  // lander
  DatasetPanTiltHead head;
  double encoder_sigma_rad = 0;
  int rings = 0, segments_per_ring = 0;
  std::vector<DatasetLanderPair> pairs;
  // traverse (rig also for view)
  StereoRig rig;
  Rigid3d rover_from_left_camera;
  double wheelbase_m = 0, track_m = 0;
  double frame_rate_hz = 0;
  Rigid3d site_from_rover_start;
  DatasetOdometryModel odometry_model;
  std::vector<DatasetTraverseFrame> frames;
  // view
  DatasetOdometry rover_command;  // the commanded rover position and heading
  std::string operator_view_image;
};

// Reads folder/manifest.json (or the manifest file itself when given a path ending in .json).
// Throws IoError naming the file, the field and its value for anything missing, mistyped,
// non-finite or out of range, an unknown format or schema_version, and referenced images that
// do not exist.
DatasetManifest ReadDatasetManifest(const std::string& folder_or_manifest);
// The same from the manifest's text: `file` names it in messages, `folder` is the dataset folder
// the image paths are relative to (and checked in).
DatasetManifest DatasetManifestFromJsonText(const std::string& text, const std::string& file,
                                            const std::string& folder);

// A head-model JSON (`terranav dem --head`; the calibration writes it): exactly the manifest's
// "head" object at the top level (README.md, "Head model JSON"), read by the manifest's own
// parser. Throws IoError naming the file, the field and its value for anything missing, mistyped,
// non-finite or out of range: a zero baseline, an axis direction that is not a unit vector, a
// quaternion that is not a rotation (|q| = 1 within 1e-6), head_from_right_camera disagreeing
// with rig.right_from_left.
DatasetPanTiltHead ReadHeadModelJson(const std::string& path);
DatasetPanTiltHead HeadModelFromJsonText(const std::string& text, const std::string& file);
// The same schema, written atomically (a temporary name renamed into place) with every double's
// shortest round-trip digits, so ReadHeadModelJson gives the same head back (quaternions within
// the rounding of their renormalisation).
std::string HeadModelToJsonText(const DatasetPanTiltHead& head);
void WriteHeadModelJson(const std::string& path, const DatasetPanTiltHead& head);

}  // namespace terranav
