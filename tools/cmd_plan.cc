// terranav plan --dem DEM --start x,y,heading_deg --goal x,y,heading_deg -o path.json ...: the
// lander paper's path planner (travel cost map, hierarchical A*; README.md "Path planning").
// Headings are degrees clockwise from north (README.md, "Naming rule").
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/output_transaction.h"
#include "terranav/plan/cost_map.h"
#include "terranav/plan/drive.h"
#include "terranav/plan/path_io.h"
#include "terranav/plan/planner.h"
#include "terranav/plan/rover.h"

namespace terranav::cli {
namespace {

struct PlanArgs {
  std::string dem, start, goal, rover, out, csv, png, cost_map, cost_png;
  double tether_m = -1;
  bool single_stage = false, four_connected = false, unseen_passable = false, no_gap_fill = false;
  double mast_x_m = std::numeric_limits<double>::quiet_NaN();
  double mast_y_m = std::numeric_limits<double>::quiet_NaN();
};

plan::RoverPose2d ParsePose(const std::string& flag, const std::string& text) {
  plan::RoverPose2d p;
  double h_deg = 0;
  char c1 = 0, c2 = 0;
  std::stringstream is(text);
  std::string rest;
  const bool ok = static_cast<bool>(is >> p.x_m >> c1 >> p.y_m >> c2) && c1 == ',' && c2 == ',';
  TN_CHECK(ok && std::getline(is, rest), InvalidArgument,
           flag << "=" << text << ": must be x_m,y_m,heading_deg");
  // NaN must reach the check below (operator>> does not read "nan").
  try {
    size_t used = 0;
    h_deg = std::stod(rest, &used);
    TN_CHECK(used == rest.size(), InvalidArgument,
             flag << "=" << text << ": must be x_m,y_m,heading_deg");
  } catch (const std::logic_error&) {
    TN_THROW(InvalidArgument,
             flag << "=" << text << ": heading_deg '" << rest << "' is not a number");
  }
  TN_CHECK(std::isfinite(p.x_m) && std::isfinite(p.y_m), InvalidArgument,
           flag << "=" << text << ": x_m and y_m must be finite");
  TN_CHECK(std::isfinite(h_deg), InvalidArgument,
           flag << "=" << text << ": heading_deg=" << rest << " must be finite (not NaN)");
  p.heading_rad = h_deg * M_PI / 180;
  return p;
}

// The default rover (README.md "Rover JSON"): beside the installed binary, else the source tree.
std::string DefaultRoverPath() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share/terranav/rovers/nanokhod.json";
    if (std::filesystem::exists(installed)) return installed.string();
  }
  return std::string(TERRANAV_ROVERS_DIR) + "/nanokhod.json";
}

int RunPlan(const PlanArgs& a) {
  TN_CHECK(!a.dem.empty(), InvalidArgument, "--dem is required");
  TN_CHECK(!a.out.empty(), InvalidArgument, "-o/--output path.json is required");
  const std::string rover_path = a.rover.empty() ? DefaultRoverPath() : a.rover;
  // Every output declared before any work (README.md "Errors, exit codes and limits"): written
  // under temporary names and renamed into place together at the end.
  OutputTransaction txn;
  txn.AddInput(a.dem, "--dem");
  txn.AddInput(rover_path, "--rover");
  const std::string out_tmp = txn.AddFile(a.out, "-o", {".json"});
  const std::string csv_tmp = a.csv.empty() ? "" : txn.AddFile(a.csv, "--csv", {".csv"});
  const std::string png_tmp = a.png.empty() ? "" : txn.AddFile(a.png, "--png", {".png"});
  const std::string cost_map_tmp =
      a.cost_map.empty() ? "" : txn.AddFile(a.cost_map, "--cost-map", {".tif", ".tiff"});
  const std::string cost_png_tmp =
      a.cost_png.empty() ? "" : txn.AddFile(a.cost_png, "--cost-png", {".png"});
  const plan::RoverPose2d start = ParsePose("--start", a.start);
  const plan::RoverPose2d goal = ParsePose("--goal", a.goal);
  TN_CHECK(a.tether_m == -1 || (std::isfinite(a.tether_m) && a.tether_m > 0), InvalidArgument,
           "--tether-m=" << a.tether_m << ": must be > 0 [m]");
  const plan::RoverModel rover = plan::ReadRoverJson(rover_path);
  plan::ElevationGrid dem = plan::ReadElevationGrid(a.dem);
  if (!a.no_gap_fill) {  // the sampling gaps of a DEM from images (plan::FillSmallGaps)
    const int filled = plan::FillSmallGaps(&dem);
    if (filled > 0) PrintLine("plan: filled " + std::to_string(filled) + " gap cells of the DEM");
  }
  plan::TravelCostOptions tco;
  tco.unseen_forbidden = !a.unseen_passable;
  // The mast: as given; else the site origin (a site-frame DEM) when it lies on the map, else the
  // map's centre (a DEM in a projected CRS).
  if (std::isfinite(a.mast_x_m) && std::isfinite(a.mast_y_m)) {
    tco.mast_xy_m = {a.mast_x_m, a.mast_y_m};
  } else if (dem.Contains(0, 0)) {
    tco.mast_xy_m = {0, 0};
  } else {
    tco.mast_xy_m = {dem.X(0.5 * (dem.width() - 1)), dem.Y(0.5 * (dem.height() - 1))};
    char line[160];
    std::snprintf(line, sizeof(line),
                  "plan: mast and tether anchor at the map's centre (%.1f, %.1f)",
                  tco.mast_xy_m.x(), tco.mast_xy_m.y());
    PrintLine(line);
  }
  const auto t0 = std::chrono::steady_clock::now();
  const plan::TravelCostMap map = plan::ComputeTravelCostMap(dem, rover, tco);
  const double cost_map_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  plan::PlannerOptions po;
  po.single_stage = a.single_stage;
  po.connectivity = a.four_connected ? plan::Connectivity::k4 : plan::Connectivity::k8;
  po.tether_max_length_m = a.tether_m;
  po.lander_xy_m = tco.mast_xy_m;
  plan::PlanResult r = plan::PlanPath(dem, map, rover, start, goal, po);
  r.stats.cost_map_ms = cost_map_ms;
  if (!a.cost_map.empty()) plan::WriteCostMapGeoTiff(cost_map_tmp, map);
  if (!a.cost_png.empty()) plan::WriteCostMapPng(cost_png_tmp, map);
  plan::WritePathJson(out_tmp, r, rover, a.dem, start, goal, rover_path, po.lander_xy_m);
  // No path is a result: the JSON gives the reason, the CSV has its header only and the PNG shows
  // the map (and the corridor, when stage 1 found one).
  if (!a.csv.empty()) plan::WritePathCsv(csv_tmp, r.poses);
  if (!a.png.empty()) plan::WritePathPng(png_tmp, dem, map, r);
  txn.Commit();
  if (!r.success) {
    PrintLine(std::string("plan: no path (") + plan::PlanTerminationName(r.termination) +
              "): " + r.reason + "; wrote " + a.out);
    return kExitFailed;
  }
  char line[400];
  std::snprintf(line, sizeof(line),
                "plan: %zu poses, %.2f m, cost %.2f (terrain %.2f, tip-over %.2f, energy %.2f, "
                "tether %.2f, reverse %.2f), tether %.2f m; cost map %.0f ms, stage 1 %.1f ms "
                "(%zu expanded), stage 2 %.0f ms (%zu expanded)",
                r.poses.size(), r.length_m, r.cost.Total(), r.cost.terrain, r.cost.tipover,
                r.cost.energy, r.cost.tether, r.cost.reverse, r.tether_m, cost_map_ms,
                r.stats.stage1_ms, r.stats.stage1_expanded, r.stats.stage2_ms,
                r.stats.stage2_expanded);
  PrintLine(line);
  PrintLine("wrote " + a.out);
  return kExitOk;
}

}  // namespace

int RunPlannedDrive(const std::string& path_json, const std::string& rover_json,
                    const terrain::HeightFunction& height_at, const std::string& report_path) {
  const std::vector<plan::RoverPose2d> poses = plan::ReadPathJsonPoses(path_json);
  std::string rover_path = rover_json;
  if (rover_path.empty()) rover_path = plan::ReadPathJsonRoverPath(path_json);
  if (rover_path.empty()) rover_path = DefaultRoverPath();
  const plan::RoverModel rover = plan::ReadRoverJson(rover_path);
  plan::DriveOptions o;
  o.lander_xy_m = plan::ReadPathJsonLander(path_json);
  const plan::DriveReport r = plan::EvaluateDrive(height_at, poses, rover, o);
  if (!report_path.empty()) WriteFileAtomic(report_path, r.ToJson() + "\n");
  char line[400];
  std::snprintf(line, sizeof(line),
                "drive (%s, %zu poses, %d samples): %s; smallest tip-over margin %.3f (roll %.1f, "
                "pitch %.1f deg at most), %d tip-overs, %d collisions (deepest %.3f m), %d off "
                "the terrain, %.2f m driven, tether %.2f m%s",
                rover.name.c_str(), poses.size(), r.samples, r.success ? "ok" : "FAILED",
                r.min_tipover_margin, r.max_roll_rad * 180 / M_PI, r.max_pitch_rad * 180 / M_PI,
                r.tipovers, r.collisions, r.max_intrusion_m, r.off_terrain, r.length_m, r.tether_m,
                r.tether_exceeded ? " (longer than the rover's tether)" : "");
  PrintLine(line);
  return r.success ? kExitOk : kExitFailed;
}

void AddPlanCommand(CLI::App& app, Runner* run) {
  auto a = std::make_shared<PlanArgs>();
  auto* cmd = app.add_subcommand(
      "plan", "Rover path: travel cost map and hierarchical A* (corridor, then poses)");
  cmd->add_option("--dem", a->dem, "Elevation model (GeoTIFF or any GDAL DEM) in a metric CRS");
  cmd->add_option("--start", a->start, "Start pose x_m,y_m,heading_deg (clockwise from north)");
  cmd->add_option("--goal", a->goal, "Goal pose x_m,y_m,heading_deg (clockwise from north)");
  cmd->add_option("--rover", a->rover, "Rover JSON (default: the Nanokhod-class rover)");
  cmd->add_option("--tether-m", a->tether_m, "Tether length [m] (default: the rover's)")
      ->check(Positive());
  cmd->add_flag("--single-stage", a->single_stage,
                "Search rover poses over the whole map (no corridor), for comparison");
  cmd->add_flag("--four-connected", a->four_connected,
                "Stage 1 on the 4-connected grid (the lander paper's) instead of 8-connected");
  cmd->add_flag("--unseen-passable", a->unseen_passable,
                "Unseen (nodata) cells are passable at high uncertainty instead of forbidden");
  cmd->add_flag("--no-gap-fill", a->no_gap_fill,
                "Keep unseen cells inside the seen surface unseen (default: a cell with 5 or more "
                "of its 8 neighbours seen takes their mean height)");
  CLI::Option* mast_x =
      cmd->add_option("--mast-x-m", a->mast_x_m,
                      "Lander mast and tether anchor east [m] (default: the site origin when on "
                      "the map, else the map's centre)")
          ->check(Finite());
  CLI::Option* mast_y =
      cmd->add_option("--mast-y-m", a->mast_y_m, "Lander mast and tether anchor north [m]")
          ->check(Finite());
  mast_x->needs(mast_y);
  mast_y->needs(mast_x);
  cmd->add_option("-o,--output", a->out, "Path JSON (poses, cost by term, statistics)");
  cmd->add_option("--csv", a->csv, "Poses CSV x_m,y_m,heading_deg");
  cmd->add_option("--png", a->png, "The path and corridor on the hillshade");
  cmd->add_option("--cost-map", a->cost_map,
                  "Cost map GeoTIFF (band 1 cost, -1 impassable; band 2 impassable mask)");
  cmd->add_option("--cost-png", a->cost_png, "Cost map as a colour PNG with a legend");
  cmd->callback([run, a] { *run = [a] { return RunPlan(*a); }; });
}

}  // namespace terranav::cli
