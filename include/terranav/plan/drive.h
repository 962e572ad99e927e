// Driving a planned pose sequence over a terrain with the contact-plane gravity model
// (terranav/terrain/contact_plane.h): rotations in place and straight translations, forward or
// backward, sampled finely; reports the smallest tip-over margin, belly collisions (terrain,
// rocks included, rising above the clearance under the chassis) and the tether used.
#pragma once

#include <string>
#include <vector>

#include "terranav/plan/planner.h"
#include "terranav/plan/rover.h"
#include "terranav/terrain/contact_plane.h"

namespace terranav::plan {

struct DriveOptions {
  double step_m = 0.01;                     // [m] sampling of translations, > 0
  double turn_step_rad = 2.0 * M_PI / 180;  // [rad] sampling of rotations, > 0
  double sample_spacing_m = 0.02;           // [m] terrain samples under the belly, > 0
  Eigen::Vector2d lander_xy_m{0, 0};        // tether anchor
  void Validate() const;
};

struct DriveReport {
  bool success = false;  // no tip-over, no collision, stayed on the terrain, tether long enough
  int samples = 0;
  // 1 - max(|roll| / roll limit, |pitch| / pitch limit) over the samples: 1 on flat ground, <= 0
  // where the rover tips over.
  double min_tipover_margin = 1;
  double max_roll_rad = 0, max_pitch_rad = 0;
  int tipovers = 0;            // samples past a limit (or a contact plane past the chassis tilt)
  int collisions = 0;          // samples where the terrain touches the belly
  double max_intrusion_m = 0;  // deepest terrain rise above clearance under the belly
  int off_terrain = 0;
  double length_m = 0;
  double tether_m = 0;  // the tether paid out at the end (distance of the start from the lander
                        // plus the driven length)
  bool tether_exceeded = false;
  Eigen::Vector2d worst_xy_m{0, 0};  // where the margin is smallest
  std::string ToJson() const;        // one JSON object (keys as the fields, angles in degrees)
};

DriveReport EvaluateDrive(const terrain::HeightFunction& height_at,
                          const std::vector<RoverPose2d>& poses, const RoverModel& rover,
                          const DriveOptions& options = {});

}  // namespace terranav::plan
