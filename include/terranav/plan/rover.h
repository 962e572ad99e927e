// The rover a path is planned for, read from a rover JSON file (README.md, "Rover JSON"): its
// footprint, wheel or track contacts (the contact-plane model of terranav/terrain/contact_plane.h),
// clearance, step and slope limits, static tip-over limits from the height of its centre of mass,
// turning in place, and its tether to the lander.
#pragma once

#include <Eigen/Core>
#include <string>

#include "terranav/terrain/contact_plane.h"

namespace terranav::plan {

struct RoverModel {
  std::string name = "rover";
  double length_m = 0.8;            // [m] footprint along the rover's x (forward) axis, > 0
  double width_m = 0.7;             // [m] footprint across it, > 0
  double wheelbase_m = 0.8;         // [m] front to rear contact points, > 0, <= length_m
  double track_m = 0.7;             // [m] left to right contact points, > 0, <= width_m
  double clearance_m = 0.2;         // [m] height of the belly above the contact plane, > 0
  double max_step_m = 0.15;         // [m] highest step the wheels or tracks climb, > 0
  double max_slope_rad = 0.35;      // [rad] steepest slope driven, in (0, pi/2)
  double cg_height_m = 0.4;         // [m] centre of mass above the contact plane, > 0
  double mass_kg = 20;              // [kg] for the energy term, > 0
  double rolling_resistance = 0.1;  // rolling resistance coefficient, >= 0
  bool turn_in_place = true;        // skid steering or tracks: rotations without translation
  double tether_max_length_m = 0;   // [m] 0: no tether
  Eigen::Vector2d tether_attachment_m{0, 0};  // [m] on the rover, rover frame (x fwd, y left)

  // Static tip-over: the centre of mass leaves the support polygon when the contact plane tilts
  // past atan((track / 2) / cg_height) sideways (roll) or atan((wheelbase / 2) / cg_height)
  // fore and aft (pitch).
  double RollLimitRad() const;
  double PitchLimitRad() const;
  terrain::ChassisGeometry Chassis() const;  // the contact-plane geometry of the contacts
  void Validate() const;  // throws InvalidArgument naming the field, value and rule
};

// Reads a rover JSON (README.md, "Rover JSON"); throws IoError naming the path, the field and the
// value of any fault (missing field, wrong type, failed Validate()).
RoverModel ReadRoverJson(const std::string& path);

}  // namespace terranav::plan
