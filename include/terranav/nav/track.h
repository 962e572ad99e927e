// The one track CSV of odometry and localization (SPEC.md section 5; README.md, "Simulated
// dataset"), its drawing, the KITTI odometry folder reader, and the evaluation measures of
// odometry against a reference track (relative error per frame pair, drift after a rigid
// alignment).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/transform.h"

namespace terranav::nav {

// One row; NaN fields are unknown and written empty.
struct TrackRow {
  int index = 0;
  double time_s = 0;
  double x_m = 0, y_m = 0, z_m = NAN;
  double heading_deg = 0;  // rover x axis, clockwise from north
  double pitch_deg = NAN, roll_deg = NAN;
  double sigma_x_m = NAN, sigma_y_m = NAN, sigma_heading_deg = NAN;
  std::string status;
};

inline constexpr const char* kTrackCsvHeader =
    "index,time_s,x_m,y_m,z_m,heading_deg,pitch_deg,roll_deg,sigma_x_m,sigma_y_m,sigma_heading_"
    "deg,status";

// heading (clockwise from north), pitch (nose up positive), roll (positive lifts the left side)
// [rad] of a rover frame (x forward, y left, z up) in the site frame (x east, y north, z up).
Eigen::Vector3d HeadingPitchRollRad(const Eigen::Matrix3d& site_from_rover);
// A row from a pose; sigmas from a 6x6 covariance (rotation perturbation in the site frame [rad],
// then position [m]); the heading's sigma is the rotation's about site z.
TrackRow TrackRowFromPose(int index, double time_s, const Rigid3d& site_from_rover,
                          const Eigen::Matrix<double, 6, 6>* site_covariance,
                          const std::string& status);

std::string TrackCsvText(const std::vector<TrackRow>& rows);
// Reads a track CSV (the header above, further columns ignored); throws IoError naming the file,
// the line, the column and the value.
std::vector<TrackRow> ReadTrackCsv(const std::string& path);

// A plot of tracks in the site frame's x (east) and y (north), equal scale, with a legend; each
// track's `label` names it (e.g. "truth (evaluation only)").
struct TrackPlot {
  std::string label;
  std::vector<TrackRow> rows;
  unsigned char bgr[3] = {0, 0, 0};
};
void WriteTrackPng(const std::string& path, const std::vector<TrackPlot>& tracks,
                   const std::string& title);

// ---------- KITTI odometry folder (README: image_l/, image_r/, calib.txt, poses.txt) ----------
struct KittiSequence {
  StereoRig rig;  // rectified: P0 and P1 of calib.txt, size from the first left image
  std::vector<std::string> left_images, right_images;  // sorted by name, equal counts
};
// Reads DIR/calib.txt (two rows of 12 numbers, P0 then P1, labels optional) and lists the images;
// throws IoError naming the file, line and value.
KittiSequence ReadKittiSequence(const std::string& dir);
// DIR/poses.txt: one row-major 3x4 [R|t] per line, camera 0 in frame 0's camera frame
// (first_from_camera). Evaluation data (truth), never read by the odometry itself.
std::vector<Rigid3d> ReadKittiPoses(const std::string& path);

// ---------- evaluation ----------
// Per consecutive frame pair: the error of the relative motion first_from_{k-1}^-1 first_from_k
// against the truth's, as translation error / true distance [%] and rotation error angle /
// true distance [deg/m] (KITTI's measures on the shortest segment).
struct FramePairError {
  double distance_m = 0;
  double translation_pct = 0;
  double rotation_deg_per_m = 0;
};
std::vector<FramePairError> FramePairErrors(const std::vector<Rigid3d>& estimate,
                                            const std::vector<Rigid3d>& truth);
// RMS position error [m] after the rigid motion (Kabsch, no scale) that best aligns the estimate
// with the truth.
double RigidAlignedRmsM(const std::vector<Eigen::Vector3d>& estimate,
                        const std::vector<Eigen::Vector3d>& truth);
// Path length [m] of a polyline.
double PathLengthM(const std::vector<Eigen::Vector3d>& points);

}  // namespace terranav::nav
