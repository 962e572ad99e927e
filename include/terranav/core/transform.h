// Rigid transforms named by frames: `world_from_rover * rover_from_camera` maps camera points to
// the world. Rotation as a unit quaternion, translation in metres (SPEC.md section 4).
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

}  // namespace terranav
