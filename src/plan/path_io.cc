// Planner files (terranav/plan/path_io.h; README.md, "Planned path JSON and CSV").
#include "terranav/plan/path_io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/opencv.h"

namespace terranav::plan {

namespace {
double Deg(double rad) { return rad * 180 / M_PI; }
nlohmann::ordered_json PoseJson(const RoverPose2d& p) {
  nlohmann::ordered_json j;
  j["x_m"] = p.x_m;
  j["y_m"] = p.y_m;
  j["heading_deg"] = Deg(p.heading_rad);
  return j;
}
}  // namespace

std::string PathToJson(const PlanResult& r, const RoverModel& rover, const std::string& dem_path,
                       const RoverPose2d& start, const RoverPose2d& goal,
                       const std::string& rover_json, const Eigen::Vector2d& lander_xy_m) {
  nlohmann::ordered_json j;
  j["format"] = "terranav-path";
  j["version"] = 1;
  j["frame"] = "the DEM's: x east, y north [m]; heading_deg clockwise from north";
  j["success"] = r.success;
  j["termination"] = PlanTerminationName(r.termination);
  j["reason"] = r.reason;
  j["dem"] = dem_path;
  j["rover"] = rover.name;
  j["rover_json"] = rover_json;
  j["lander_xy_m"] = {lander_xy_m.x(), lander_xy_m.y()};
  j["start"] = PoseJson(start);
  j["goal"] = PoseJson(goal);
  nlohmann::ordered_json poses = nlohmann::ordered_json::array();
  for (size_t i = 0; i < r.poses.size(); ++i) {
    nlohmann::ordered_json p = PoseJson(r.poses[i]);
    p["reverse"] = i > 0 && i - 1 < r.reverse.size() && r.reverse[i - 1];
    poses.push_back(p);
  }
  j["poses"] = poses;
  j["length_m"] = r.length_m;
  j["tether_m"] = r.tether_m;
  nlohmann::ordered_json c;
  c["terrain"] = r.cost.terrain;
  c["tipover"] = r.cost.tipover;
  c["energy"] = r.cost.energy;
  c["tether"] = r.cost.tether;
  c["reverse"] = r.cost.reverse;
  c["total"] = r.cost.Total();
  j["cost"] = c;
  nlohmann::ordered_json s;
  s["cost_map_ms"] = r.stats.cost_map_ms;
  s["stage1_ms"] = r.stats.stage1_ms;
  s["stage2_ms"] = r.stats.stage2_ms;
  s["stage1_expanded"] = r.stats.stage1_expanded;
  s["stage2_expanded"] = r.stats.stage2_expanded;
  s["coarse_grid"] = {r.stats.coarse_width, r.stats.coarse_height};
  s["coarse_cell_cells"] = r.stats.coarse_cell_cells;
  s["stage1_cost"] = r.stats.stage1_cost;
  s["corridor_cells"] = r.stats.corridor_cells;
  s["corridor_margin_cells"] = r.stats.corridor_margin_used;
  j["stats"] = s;
  return j.dump(1) + "\n";
}

void WritePathJson(const std::string& path, const PlanResult& result, const RoverModel& rover,
                   const std::string& dem_path, const RoverPose2d& start, const RoverPose2d& goal,
                   const std::string& rover_json, const Eigen::Vector2d& lander_xy_m) {
  WriteFileAtomic(path, PathToJson(result, rover, dem_path, start, goal, rover_json, lander_xy_m));
}

void WritePathCsv(const std::string& path, const std::vector<RoverPose2d>& poses) {
  std::string out = "x_m,y_m,heading_deg\n";
  char line[128];
  for (const RoverPose2d& p : poses) {
    std::snprintf(line, sizeof(line), "%.6f,%.6f,%.6f\n", p.x_m, p.y_m, Deg(p.heading_rad));
    out += line;
  }
  WriteFileAtomic(path, out);
}

namespace {
nlohmann::json ReadPathJsonObject(const std::string& path) {
  const nlohmann::json j = ParseJsonText(ReadFileToString(path), path);
  TN_CHECK(j.is_object() && j.value("format", "") == "terranav-path", IoError,
           path << ": field 'format' must be \"terranav-path\"");
  return j;
}
}  // namespace

std::string ReadPathJsonRoverPath(const std::string& path) {
  const nlohmann::json j = ReadPathJsonObject(path);
  return j.contains("rover_json") && j["rover_json"].is_string()
             ? j["rover_json"].get<std::string>()
             : "";
}

Eigen::Vector2d ReadPathJsonLander(const std::string& path) {
  const nlohmann::json j = ReadPathJsonObject(path);
  if (!j.contains("lander_xy_m")) return {0, 0};
  const auto& l = j["lander_xy_m"];
  TN_CHECK(l.is_array() && l.size() == 2 && l[0].is_number() && l[1].is_number(), IoError,
           path << ": field 'lander_xy_m' must be [x, y] in metres");
  return {l[0].get<double>(), l[1].get<double>()};
}

std::vector<RoverPose2d> ReadPathJsonPoses(const std::string& path) {
  const nlohmann::json j = ReadPathJsonObject(path);
  TN_CHECK(j.contains("poses") && j["poses"].is_array(), IoError,
           path << ": field 'poses' must be an array");
  TN_CHECK(!j["poses"].empty(), IoError,
           path << ": field 'poses' is empty (the plan failed: " << j.value("reason", "") << ")");
  std::vector<RoverPose2d> poses;
  for (size_t i = 0; i < j["poses"].size(); ++i) {
    const auto& p = j["poses"][i];
    for (const char* key : {"x_m", "y_m", "heading_deg"}) {
      TN_CHECK(p.is_object() && p.contains(key) && p[key].is_number(), IoError,
               path << ": field 'poses[" << i << "]." << key << "' must be a number");
    }
    poses.push_back({p["x_m"].get<double>(), p["y_m"].get<double>(),
                     p["heading_deg"].get<double>() * M_PI / 180});
    TN_CHECK(std::isfinite(poses.back().x_m) && std::isfinite(poses.back().y_m) &&
                 std::isfinite(poses.back().heading_rad),
             IoError, path << ": field 'poses[" << i << "]' is not finite");
  }
  return poses;
}

Image<uint8_t> RenderPathImage(const ElevationGrid& dem, const TravelCostMap& map,
                               const PlanResult& result) {
  const int w = dem.width(), h = dem.height();
  cv::Mat out(h, w, CV_8UC3);
  // Hillshade: Lambert with the sun at azimuth 315 degrees, elevation 45 degrees.
  const double el = M_PI / 4, az = 315 * M_PI / 180;
  const Eigen::Vector3d sun(std::cos(el) * std::sin(az), std::cos(el) * std::cos(az), std::sin(el));
  const double p = dem.posting_m;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      auto z = [&](int xx, int yy) {
        const double v = dem.height_m(std::clamp(xx, 0, w - 1), std::clamp(yy, 0, h - 1));
        return std::isfinite(v) ? v : dem.height_m(x, y);
      };
      double shade = 0.2;
      if (std::isfinite(dem.height_m(x, y))) {
        const double dzdx = (z(x + 1, y) - z(x - 1, y)) / (2 * p);
        const double dzdy = (z(x, y - 1) - z(x, y + 1)) / (2 * p);  // north is up (row - 1)
        const Eigen::Vector3d n = Eigen::Vector3d(-dzdx, -dzdy, 1).normalized();
        shade = 0.15 + 0.85 * std::max(0.0, n.dot(sun));
      }
      double b = 255 * shade, g = b, r = b;
      if (map.impassable(x, y)) {
        r = 0.5 * r + 127, g *= 0.5, b *= 0.5;
      } else if (!result.corridor.empty() && result.corridor(x, y) &&
                 result.stats.coarse_cell_cells > 0) {
        b = 0.6 * b + 100, g *= 0.85, r *= 0.7;
      }
      out.at<cv::Vec3b>(y, x) = cv::Vec3b(static_cast<uint8_t>(std::min(255.0, b)),
                                          static_cast<uint8_t>(std::min(255.0, g)),
                                          static_cast<uint8_t>(std::min(255.0, r)));
    }
  }
  const int thick = std::max(1, std::min(w, h) / 300);
  auto px = [&](const RoverPose2d& q) {
    return cv::Point(static_cast<int>(std::lround(dem.Col(q.x_m))),
                     static_cast<int>(std::lround(dem.Row(q.y_m))));
  };
  for (size_t i = 1; i < result.poses.size(); ++i) {
    cv::line(out, px(result.poses[i - 1]), px(result.poses[i]), cv::Scalar(0, 230, 255), thick,
             cv::LINE_AA);
  }
  if (!result.poses.empty()) {
    cv::circle(out, px(result.poses.front()), 3 * thick + 2, cv::Scalar(0, 200, 0), -1);
    cv::circle(out, px(result.poses.back()), 3 * thick + 2, cv::Scalar(255, 0, 255), -1);
  }
  return Image<uint8_t>::FromView(FromCvMat<uint8_t>(out));
}

void WritePathPng(const std::string& path, const ElevationGrid& dem, const TravelCostMap& map,
                  const PlanResult& result) {
  WriteImage(path, RenderPathImage(dem, map, result));
}

}  // namespace terranav::plan
