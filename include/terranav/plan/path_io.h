// Files of the planner (README.md, "Planned path JSON and CSV"): the path JSON (poses, cost by
// term, statistics, or the reason there is none), the pose CSV x_m,y_m,heading_deg, and the path
// drawn with its corridor on the DEM's hillshade.
#pragma once

#include <string>
#include <vector>

#include "terranav/plan/cost_map.h"
#include "terranav/plan/planner.h"

namespace terranav::plan {

// The path JSON; `inputs` (e.g. the DEM and rover paths) is stored as given.
// rover_json: the rover file used (stored so a drive can reload the same rover; may be empty).
std::string PathToJson(const PlanResult& result, const RoverModel& rover,
                       const std::string& dem_path, const RoverPose2d& start,
                       const RoverPose2d& goal, const std::string& rover_json = "",
                       const Eigen::Vector2d& lander_xy_m = {0, 0});
void WritePathJson(const std::string& path, const PlanResult& result, const RoverModel& rover,
                   const std::string& dem_path, const RoverPose2d& start, const RoverPose2d& goal,
                   const std::string& rover_json = "", const Eigen::Vector2d& lander_xy_m = {0, 0});
void WritePathCsv(const std::string& path, const std::vector<RoverPose2d>& poses);
// Reads the poses of a path JSON; throws IoError naming the file and field (no poses: the
// JSON of a failed plan).
std::vector<RoverPose2d> ReadPathJsonPoses(const std::string& path);
// The path JSON's rover_json ("" when absent) and lander_xy_m ((0, 0) when absent).
std::string ReadPathJsonRoverPath(const std::string& path);
Eigen::Vector2d ReadPathJsonLander(const std::string& path);

// Hillshade (sun from the north-west, 45 degrees up) in grey, impassable cells tinted red, the
// corridor tinted blue, the path in yellow with the start (green) and goal (magenta).
Image<uint8_t> RenderPathImage(const ElevationGrid& dem, const TravelCostMap& map,
                               const PlanResult& result);
void WritePathPng(const std::string& path, const ElevationGrid& dem, const TravelCostMap& map,
                  const PlanResult& result);

}  // namespace terranav::plan
