// Hierarchical A* path planning of the lander paper: stage 1 finds a corridor with A* on a
// reduced grid of cells a little larger than the rover (8-connected, or the paper's 4-connected),
// stage 2 searches rover poses (x, y, heading) at the map's resolution inside that corridor (the
// paper's "restrain grid") with operators made of a rotation followed by a translation, each costed
// at evaluation points on the virtual rover, with tip-over limits from the contact-plane model,
// energy and tether terms. Headings are radians clockwise from north (ARCHITECTURE.md,
// Conventions).
#pragma once

#include <string>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/plan/cost_map.h"
#include "terranav/plan/rover.h"

namespace terranav::plan {

struct RoverPose2d {
  double x_m = 0, y_m = 0;
  double heading_rad = 0;  // clockwise from north
};

enum class Connectivity { k8, k4 };

struct PlannerOptions {
  bool single_stage = false;  // stage 2 over the whole map (no corridor), for comparison
  Connectivity connectivity = Connectivity::k8;  // stage 1
  // Stage 1 cell side = coarse_cell_factor * the rover's larger footprint side, rounded up to
  // whole map cells: "a little larger than the rover", so that a passable coarse cell holds it.
  double coarse_cell_factor = 1.25;  // in [1, 4]
  // A coarse cell is blocked when more than this share of its map cells is impassable; its cost
  // is the mean over its passable cells. When stage 1 then finds no corridor, it runs again with
  // only the blocks without a passable cell blocked (a relaxation: no corridor there, no path).
  double coarse_blocked_fraction = 0.5;  // in (0, 1]
  // Corridor half-width around the stage-1 path, in coarse cells; -1: 1 for 8-connected, 2 for
  // 4-connected (an L-shaped 4-connected route around a diagonal is up to 41 % longer, and a
  // wider margin lets stage 2 cut the corner). When stage 2 finds no path inside, the margin
  // doubles until it does or the corridor holds the whole map (then it is the single-stage
  // search, so the hierarchical planner finds a path wherever that one does).
  int corridor_margin_cells = -1;
  int num_headings = 16;  // heading bins of stage 2, in [4, 64], a multiple of 4
  // Translation of one operator [m]; 0: half the rover's length, at least two map cells.
  double step_m = 0;
  int max_rotation_bins = 2;      // largest rotation of one operator, in heading bins, >= 1
  double reverse_factor = 1.5;    // cost factor of driving backwards (no forward view), >= 1
  double safety_margin_m = 0.02;  // [m] added around the footprint's evaluation points, >= 0
  // Weights of the cost terms (each in metres of flat ground):
  double tipover_weight = 2;   // * distance * (tilt / tip-over limit)^2
  double energy_weight = 1;    // * (rolling resistance * distance + height climbed [m])
  double turn_m_per_rad = -1;  // energy of turning in place, metres per radian; -1: track / 2
  double tether_weight = 0.1;  // * tether paid out [m]
  // Tip-over: a pose whose tilt exceeds this share of the limit is forbidden.
  double tipover_limit_fraction = 0.7;  // in (0, 1]
  double tether_max_length_m = -1;      // [m] -1: the rover's; 0 is invalid
  Eigen::Vector2d lander_xy_m{0, 0};    // [m] tether anchor (the site origin by default)
  size_t max_expansions = 20000000;     // stage 2 give-up
  void Validate() const;
};

enum class PlanTermination {
  kSuccess,
  kStartImpassable,
  kGoalImpassable,
  kTetherTooShort,
  kNoCorridor,
  kNoPath,
  kExpansionLimit,
};
const char* PlanTerminationName(PlanTermination t);

struct PathCost {  // in metres of flat ground, summed over the path
  double terrain = 0, tipover = 0, energy = 0, tether = 0, reverse = 0;
  double Total() const { return terrain + tipover + energy + tether + reverse; }
};

struct PlanStats {
  double stage1_ms = 0, stage2_ms = 0, cost_map_ms = 0;
  size_t stage1_expanded = 0, stage2_expanded = 0;
  int coarse_width = 0, coarse_height = 0, coarse_cell_cells = 0;
  double stage1_cost = 0;     // of the corridor path on the coarse grid
  size_t corridor_cells = 0;  // map cells inside the corridor
  int corridor_margin_used = 0;
};

struct PlanResult {
  bool success = false;
  PlanTermination termination = PlanTermination::kNoPath;
  std::string reason;              // one line when !success
  std::vector<RoverPose2d> poses;  // start to goal; consecutive poses differ by a rotation in
                                   // place or a straight translation (forward or backward)
  std::vector<bool> reverse;       // per pose after the first: reached by driving backwards
  double length_m = 0;             // driven distance
  double tether_m = 0;             // tether paid out at the goal (from the lander)
  PathCost cost;
  Image<uint8_t> corridor;                   // on the map grid, 1 inside (all 1 for single stage)
  std::vector<Eigen::Vector2i> coarse_path;  // stage-1 cells
  PlanStats stats;
};

// Throws InvalidArgument for a bad option, a non-finite pose or a start or goal outside the map;
// a start or goal on an impassable cell, a tether too short or no path are results.
PlanResult PlanPath(const ElevationGrid& dem, const TravelCostMap& map, const RoverModel& rover,
                    const RoverPose2d& start, const RoverPose2d& goal,
                    const PlannerOptions& options = {});

}  // namespace terranav::plan
