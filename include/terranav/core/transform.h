// Rigid transforms named by frames: `world_from_rover * rover_from_camera` maps camera points to
// the world. Rotation as a unit quaternion, translation in metres (ARCHITECTURE.md, Conventions).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace terranav {

class Rigid3d {
 public:
  Rigid3d() = default;  // identity
  Rigid3d(const Eigen::Quaterniond& rotation, const Eigen::Vector3d& translation)
      : rotation_(rotation.normalized()), translation_(translation) {}
  Rigid3d(const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation)
      : rotation_(Eigen::Quaterniond(rotation).normalized()), translation_(translation) {}

  const Eigen::Quaterniond& rotation() const { return rotation_; }
  const Eigen::Vector3d& translation() const { return translation_; }
  Eigen::Matrix3d RotationMatrix() const { return rotation_.toRotationMatrix(); }
  Eigen::Matrix4d ToMatrix4() const {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = RotationMatrix();
    m.topRightCorner<3, 1>() = translation_;
    return m;
  }

  Rigid3d Inverse() const {
    const Eigen::Quaterniond inv = rotation_.conjugate();
    return Rigid3d(inv, -(inv * translation_));
  }
  // target_from_middle * middle_from_source = target_from_source.
  Rigid3d operator*(const Rigid3d& rhs) const {
    return Rigid3d(rotation_ * rhs.rotation_, rotation_ * rhs.translation_ + translation_);
  }
  Eigen::Vector3d operator*(const Eigen::Vector3d& point_in_source) const {
    return rotation_ * point_in_source + translation_;
  }

 private:
  Eigen::Quaterniond rotation_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d translation_ = Eigen::Vector3d::Zero();
};

// The one camera rotation builder (ARCHITECTURE.md, Conventions): world_from_camera for a camera (x
// right, y down, z forward) in a site frame (x east, y north, z up) from heading = azimuth of the
// optical axis, clockwise from north (+y); pitch = its elevation, up positive; roll about the
// optical axis, positive turning the camera's x axis towards its y axis (clockwise as seen from
// behind the camera) [rad]. A level camera with heading 0 looks north. world_from_camera =
// Rz(-heading) * Rx(pitch) * R0 * Rz(roll), R0 mapping camera x, y, z to east, down, north.
inline Eigen::Matrix3d WorldFromCameraRotation(double heading_rad, double pitch_rad,
                                               double roll_rad) {
  Eigen::Matrix3d r0;
  r0.col(0) = Eigen::Vector3d(1, 0, 0);   // camera x -> east
  r0.col(1) = Eigen::Vector3d(0, 0, -1);  // camera y -> down
  r0.col(2) = Eigen::Vector3d(0, 1, 0);   // camera z -> north
  const Eigen::Matrix3d heading =
      Eigen::AngleAxisd(-heading_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d pitch =
      Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d roll =
      Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return heading * pitch * r0 * roll;
}
// The same rotation with the camera centre at position_m [m] in the site frame.
inline Rigid3d WorldFromCamera(double heading_rad, double pitch_rad, double roll_rad,
                               const Eigen::Vector3d& position_m = Eigen::Vector3d::Zero()) {
  return Rigid3d(WorldFromCameraRotation(heading_rad, pitch_rad, roll_rad), position_m);
}

}  // namespace terranav
