// Driving a pose sequence with the contact-plane model (terranav/plan/drive.h).
#include "terranav/plan/drive.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "terranav/core/error.h"

namespace terranav::plan {

void DriveOptions::Validate() const {
  TN_OPTIONS_SCOPE("DriveOptions");
  TN_CHECK_OPTION_GT(step_m, 0);
  TN_CHECK_OPTION_GT(turn_step_rad, 0);
  TN_CHECK_OPTION_GT(sample_spacing_m, 0);
  TN_CHECK(lander_xy_m.allFinite(), InvalidArgument, "DriveOptions.lander_xy_m: must be finite");
}

std::string DriveReport::ToJson() const {
  nlohmann::ordered_json j;
  j["success"] = success;
  j["samples"] = samples;
  j["min_tipover_margin"] = min_tipover_margin;
  j["max_roll_deg"] = max_roll_rad * 180 / M_PI;
  j["max_pitch_deg"] = max_pitch_rad * 180 / M_PI;
  j["tipovers"] = tipovers;
  j["collisions"] = collisions;
  j["max_intrusion_m"] = max_intrusion_m;
  j["off_terrain"] = off_terrain;
  j["length_m"] = length_m;
  j["tether_m"] = tether_m;
  j["tether_exceeded"] = tether_exceeded;
  j["worst_xy_m"] = {worst_xy_m.x(), worst_xy_m.y()};
  return j.dump();
}

namespace {

void Sample(const terrain::HeightFunction& height_at, double x, double y, double heading,
            const RoverModel& rover, const terrain::ChassisGeometry& chassis, const DriveOptions& o,
            DriveReport* rep) {
  ++rep->samples;
  const auto r = terrain::SettleOnContactPlane(
      height_at, x, y, Eigen::Vector2d(std::sin(heading), std::cos(heading)), chassis);
  if (!r.success) {
    if (r.termination == terrain::ContactPlaneTermination::kOffTerrain) {
      ++rep->off_terrain;
    } else {
      ++rep->tipovers;
      if (rep->min_tipover_margin > -1) rep->worst_xy_m = {x, y};
      rep->min_tipover_margin = std::min(rep->min_tipover_margin, -1.0);
    }
    return;
  }
  const Eigen::Matrix3d rot = r.site_from_rover.rotation().toRotationMatrix();
  const double pitch = std::asin(std::clamp(rot(2, 0), -1.0, 1.0));
  const double roll = std::asin(std::clamp(rot(2, 1), -1.0, 1.0));
  rep->max_roll_rad = std::max(rep->max_roll_rad, std::abs(roll));
  rep->max_pitch_rad = std::max(rep->max_pitch_rad, std::abs(pitch));
  const double ratio =
      std::max(std::abs(roll) / rover.RollLimitRad(), std::abs(pitch) / rover.PitchLimitRad());
  const double margin = 1 - ratio;
  if (margin < rep->min_tipover_margin) {
    rep->min_tipover_margin = margin;
    rep->worst_xy_m = {x, y};
  }
  if (margin <= 0) ++rep->tipovers;
  // Belly: the footprint, sampled; the terrain must stay below the clearance above the plane.
  const int nx = std::max(2, static_cast<int>(std::ceil(rover.length_m / o.sample_spacing_m))) + 1;
  const int ny = std::max(2, static_cast<int>(std::ceil(rover.width_m / o.sample_spacing_m))) + 1;
  double worst = -1e300;
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector3d p_rover(-0.5 * rover.length_m + rover.length_m * i / (nx - 1),
                                    -0.5 * rover.width_m + rover.width_m * j / (ny - 1), 0);
      const Eigen::Vector3d p = r.site_from_rover * p_rover;  // on the contact plane
      const double hz = height_at(p.x(), p.y());
      if (!std::isfinite(hz)) continue;
      // Height of the terrain above the plane, along the plane's normal (small tilts: ~vertical).
      const Eigen::Vector3d n = rot.col(2);
      const double above = (hz - p.z()) * n.z();
      worst = std::max(worst, above - rover.clearance_m);
    }
  }
  if (worst > 0) {
    ++rep->collisions;
    rep->max_intrusion_m = std::max(rep->max_intrusion_m, worst);
  }
}

}  // namespace

DriveReport EvaluateDrive(const terrain::HeightFunction& height_at,
                          const std::vector<RoverPose2d>& poses, const RoverModel& rover,
                          const DriveOptions& options) {
  rover.Validate();
  options.Validate();
  TN_CHECK(!poses.empty(), InvalidArgument, "EvaluateDrive: the path has no pose");
  for (size_t i = 0; i < poses.size(); ++i) {
    TN_CHECK(std::isfinite(poses[i].x_m) && std::isfinite(poses[i].y_m) &&
                 std::isfinite(poses[i].heading_rad),
             InvalidArgument, "EvaluateDrive: pose " << i << " is not finite");
  }
  const terrain::ChassisGeometry chassis = rover.Chassis();
  DriveReport rep;
  Sample(height_at, poses[0].x_m, poses[0].y_m, poses[0].heading_rad, rover, chassis, options,
         &rep);
  for (size_t i = 1; i < poses.size(); ++i) {
    const RoverPose2d& a = poses[i - 1];
    const RoverPose2d& b = poses[i];
    const double d = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    if (d == 0) {  // rotation in place, the shorter way
      double rot = std::fmod(b.heading_rad - a.heading_rad, 2 * M_PI);
      if (rot > M_PI) rot -= 2 * M_PI;
      if (rot < -M_PI) rot += 2 * M_PI;
      const int n = std::max(1, static_cast<int>(std::ceil(std::abs(rot) / options.turn_step_rad)));
      for (int k = 1; k <= n; ++k) {
        Sample(height_at, a.x_m, a.y_m, a.heading_rad + rot * k / n, rover, chassis, options, &rep);
      }
      continue;
    }
    // Translation with the heading of the pose reached (forward or backward along it).
    const int n = std::max(1, static_cast<int>(std::ceil(d / options.step_m)));
    for (int k = 1; k <= n; ++k) {
      const double t = static_cast<double>(k) / n;
      Sample(height_at, a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m), b.heading_rad,
             rover, chassis, options, &rep);
    }
    rep.length_m += d;
  }
  rep.tether_m =
      std::hypot(poses[0].x_m - options.lander_xy_m.x(), poses[0].y_m - options.lander_xy_m.y()) +
      rep.length_m;
  rep.tether_exceeded = rover.tether_max_length_m > 0 && rep.tether_m > rover.tether_max_length_m;
  rep.success =
      rep.tipovers == 0 && rep.collisions == 0 && rep.off_terrain == 0 && !rep.tether_exceeded;
  return rep;
}

}  // namespace terranav::plan
