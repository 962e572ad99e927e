// The contact-plane gravity model (terranav/terrain/contact_plane.h): on a tilted plane the
// chassis takes the plane's normal and height, its x axis is the requested direction projected
// onto the plane; impossible poses are results, not exceptions.
#include "terranav/terrain/contact_plane.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "terranav/core/error.h"

namespace terranav::terrain {
namespace {

TEST(ContactPlane, RestsOnATiltedPlane) {
  const double slope = std::tan(10 * M_PI / 180);
  const HeightFunction plane = [slope](double x, double) { return slope * x; };
  const double yaw = 0.7;  // forward direction counter-clockwise from east
  const ContactPlaneResult r = SettleOnContactPlane(
      plane, 1.3, -2.1, Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), ChassisGeometry{});
  ASSERT_TRUE(r.success);
  EXPECT_EQ(r.termination, ContactPlaneTermination::kSettled);
  const Eigen::Matrix3d rot = r.site_from_rover.RotationMatrix();
  const Eigen::Vector3d n = Eigen::Vector3d(-slope, 0, 1).normalized();
  EXPECT_LT((rot.col(2) - n).norm(), 1e-6);
  EXPECT_NEAR(r.site_from_rover.translation().z(), slope * 1.3, 1e-5);
  EXPECT_NEAR(r.tilt_rad, 10 * M_PI / 180, 1e-9);
  const Eigen::Vector3d fx = rot.col(0);
  EXPECT_NEAR(std::atan2(fx.y(), fx.x()), yaw, 0.05);
  EXPECT_LT(std::abs(fx.dot(rot.col(2))), 1e-12);
  // The forward direction need not be unit.
  const ContactPlaneResult scaled = SettleOnContactPlane(
      plane, 1.3, -2.1, 3.0 * Eigen::Vector2d(std::cos(yaw), std::sin(yaw)), ChassisGeometry{});
  EXPECT_LT((scaled.site_from_rover.RotationMatrix() - rot).norm(), 1e-12);
}

TEST(ContactPlane, ImpossiblePosesAreResults) {
  const HeightFunction bounded = [](double x, double y) {
    return std::abs(x) <= 2 && std::abs(y) <= 2 ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  };
  ContactPlaneResult r =
      SettleOnContactPlane(bounded, 1.9, 0, Eigen::Vector2d(1, 0), ChassisGeometry{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.termination, ContactPlaneTermination::kOffTerrain);
  EXPECT_NEAR(r.off_terrain_contact_xy_m.x(), 1.9 + 0.4, 1e-12);  // a front wheel
  const HeightFunction wall = [](double x, double) { return x > 0 ? 5.0 : 0.0; };
  r = SettleOnContactPlane(wall, 0, 0, Eigen::Vector2d(1, 0), ChassisGeometry{});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(r.termination, ContactPlaneTermination::kTooSteep);
  EXPECT_GT(r.tilt_rad, ChassisGeometry{}.max_tilt_rad);
  ChassisGeometry bad;
  bad.track_m = 0;
  EXPECT_THROW(SettleOnContactPlane(wall, 0, 0, Eigen::Vector2d(1, 0), bad), InvalidArgument);
  EXPECT_THROW(SettleOnContactPlane(wall, 0, 0, Eigen::Vector2d(0, 0), ChassisGeometry{}),
               InvalidArgument);
}

}  // namespace
}  // namespace terranav::terrain
