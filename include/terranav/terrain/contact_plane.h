// Rover attitude on terrain from its four wheel contacts (the gravity model of the lander paper's
// simulator): the chassis rests on the least-squares plane through the terrain
// heights under wheels at (+-wheelbase/2, +-track/2), as a rocker-bogie averages them. Used by the
// simulator to place the rover and by planning to test poses, without any renderer.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>

#include "terranav/core/transform.h"

namespace terranav::terrain {

struct ChassisGeometry {
  double wheelbase_m = 0.8;                 // [m] front to rear contacts, > 0
  double track_m = 0.7;                     // [m] left to right contacts, > 0
  double max_tilt_rad = 25.0 * M_PI / 180;  // steeper contact planes are impossible, in (0, pi/2)
  void Validate() const;                    // throws InvalidArgument naming the field and value
};

// Height of the terrain surface at (x, y) in the site frame [m]; NaN off the terrain.
using HeightFunction = std::function<double(double x_m, double y_m)>;

enum class ContactPlaneTermination { kSettled, kOffTerrain, kTooSteep };

struct ContactPlaneResult {
  bool success = false;
  ContactPlaneTermination termination = ContactPlaneTermination::kOffTerrain;
  // Rover frame: x forward (the requested forward direction projected onto the plane), y left,
  // z the plane's upward normal; origin on the plane below the chassis centre.
  Rigid3d site_from_rover;
  double tilt_rad = 0;                             // of the plane's normal from vertical
  Eigen::Vector2d off_terrain_contact_xy_m{0, 0};  // kOffTerrain: the wheel contact off the terrain
};

// Settles the chassis centred at (x_m, y_m) facing forward_xy (a horizontal direction in the site
// frame, x east, y north; need not be unit): four rounds of fitting the plane and moving the
// contacts with it. An impossible pose (a contact off the terrain, a plane steeper than
// max_tilt_rad) is a result with success = false, not an exception.
ContactPlaneResult SettleOnContactPlane(const HeightFunction& height_at, double x_m, double y_m,
                                        const Eigen::Vector2d& forward_xy,
                                        const ChassisGeometry& chassis);

}  // namespace terranav::terrain
