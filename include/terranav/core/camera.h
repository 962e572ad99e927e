// Pinhole camera with Brown-Conrady distortion (k1, k2, p1, p2, k3; OpenCV's model and order) and
// a stereo rig. Camera frame: x right, y down, z forward; pixel (0,0) is the centre of the
// top-left pixel.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>

#include "terranav/core/error.h"
#include "terranav/core/transform.h"

namespace terranav {

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0, k3 = 0;
  bool IsZero() const { return k1 == 0 && k2 == 0 && p1 == 0 && p2 == 0 && k3 == 0; }
  std::array<double, 5> AsOpenCv() const { return {k1, k2, p1, p2, k3}; }
};

struct PinholeCamera {
  int width = 0;          // [px] > 0
  int height = 0;         // [px] > 0
  double fx = 0, fy = 0;  // [px] > 0
  double cx = 0, cy = 0;  // [px] principal point
  Distortion distortion;

  // Throws InvalidArgument naming `name`.field, the value and the rule.
  void Validate(const std::string& name = "camera") const;
  Eigen::Matrix3d K() const;

  // Normalised image coordinates (x/z, y/z) -> distorted normalised coordinates.
  Eigen::Vector2d Distort(const Eigen::Vector2d& undistorted) const;
  // Inverse of Distort by fixed-point iteration (converges for the distortions of real lenses).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;
  // Camera-frame point (z > 0) -> pixel, with distortion.
  Eigen::Vector2d Project(const Eigen::Vector3d& point_in_camera) const;
  // Pixel -> unit ray in the camera frame, with distortion removed.
  Eigen::Vector3d Unproject(const Eigen::Vector2d& pixel) const;
  // Horizontal and vertical field of view [rad] of an undistorted camera of this K and size.
  double HorizontalFovRad() const;
  double VerticalFovRad() const;
  // A camera with the given field of view [rad] and size, principal point at the centre.
  static PinholeCamera FromFov(int width, int height, double horizontal_fov_rad);
};

struct StereoRig {
  PinholeCamera left;
  PinholeCamera right;
  Rigid3d right_from_left;  // maps points in the left camera frame to the right camera frame

  void Validate(const std::string& name = "rig") const;
  double BaselineM() const { return right_from_left.translation().norm(); }
};

}  // namespace terranav
