// Travel cost map (TCM) of the lander paper's path planner: per DEM cell a cost from the local
// slope and roughness (least-squares plane over the rover's footprint), the step height (the
// jump between neighbouring cells beyond a ramp at the slope limit), the uncertainty of the
// elevation (the DEM's sigma band when it has one, plus a stereo range error growing as the square
// of the distance from the lander's mast), and a mask of cells the rover cannot enter (over a
// limit, or unseen).
#pragma once

#include <Eigen/Core>
#include <string>

#include "terranav/core/image.h"
#include "terranav/plan/rover.h"

namespace terranav::plan {

// A north-up metric elevation grid. Cell (col, row) has its centre at
// x = x0_m + col * posting_m, y = y0_m - row * posting_m (site frame or the DEM's projected CRS).
struct ElevationGrid {
  Image<double> height_m;  // NaN: no data (unseen)
  Image<double> sigma_m;   // one standard deviation of each height [m]; empty when unknown
  double x0_m = 0, y0_m = 0;
  double posting_m = 1;
  std::string crs_wkt;
  int width() const { return height_m.width(); }
  int height() const { return height_m.height(); }
  double X(double col) const { return x0_m + col * posting_m; }
  double Y(double row) const { return y0_m - row * posting_m; }
  double Col(double x_m) const { return (x_m - x0_m) / posting_m; }
  double Row(double y_m) const { return (y0_m - y_m) / posting_m; }
  bool Contains(double x_m, double y_m) const;  // inside the span of the cell centres
  // Bilinear height between the four surrounding cell centres, the weights of the corners with
  // data renormalised (a wheel beside a hole stands on its neighbours); NaN outside the map or
  // where no corner with a non-zero weight has data.
  double HeightAt(double x_m, double y_m) const;
};

// Reads band 1 of a DEM through terrain's DemReader, and a second band as the heights' sigma [m]
// when its description names it "sigma". Throws IoError naming the path for a geographic or
// missing CRS (metres are needed), a non-metric unit, a rotated or non-square grid, or a DEM with
// no valid height.
ElevationGrid ReadElevationGrid(const std::string& path);

// Fills the sampling gaps of a DEM made from images: an unseen cell with at least
// `min_seen_neighbours` of its 8 neighbours seen takes their mean height, and as sigma the hypot
// of their mean sigma (0 without a sigma band) and the spread (standard deviation) of their
// heights; repeated on the result until nothing changes (at most max_passes). Such a cell lies
// inside the seen surface, where no ray of the cameras happened to land (a 256 px pixel at 6 m
// and 8 degrees of grazing spans about 7 cm of ground along the range, more than a 5 cm cell),
// not at its edge: a cell beside a straight edge of the seen area has 3 seen neighbours, so the
// default 5 (more than half the neighbourhood) fills holes and notches but only the corners of a
// wide unseen area, which stays unseen however many passes run (its edge cells keep 3 or 4); an
// occlusion shadow behind a rock is such an area. Returns the number of cells filled.
int FillSmallGaps(ElevationGrid* dem, int min_seen_neighbours = 5, int max_passes = 16);

struct TravelCostOptions {
  // Weights of the cost terms; the cost of a passable cell is
  // 1 + slope_weight * (slope / max_slope)^2 + roughness_weight * roughness / clearance
  //   + step_weight * step / max_step + uncertainty_weight * sigma / clearance,
  // so flat, smooth, well-known ground costs 1 per metre, and each term reaches its weight at the
  // rover's limit for it (the clearance is the scale of a height error that matters).
  double slope_weight = 4;        // >= 0
  double roughness_weight = 2;    // >= 0
  double step_weight = 2;         // >= 0
  double uncertainty_weight = 2;  // >= 0
  // Roughness (RMS residual of the footprint plane) above this share of the clearance makes a
  // cell impassable: 3 sigma of a normal residual then stays under the belly.
  double max_roughness_of_clearance = 1.0 / 3;  // in (0, 1]
  // Stereo range error sigma_z = range_sigma_coefficient * d^2 [m] at ground distance d from the
  // mast (depth error of triangulation grows as Z^2 / (f B)): 0.5 mm/m^2 gives 2 cm at 6.3 m,
  // the lander head's order (1024 px, 23 degrees, 0.5 m baseline: f B / 0.5 px ~ 1300 m^2).
  double range_sigma_coefficient = 5e-4;  // [1/m] >= 0
  Eigen::Vector2d mast_xy_m{0, 0};        // [m] the lander's mast (the site origin by default)
  // Unseen (no data) cells: impassable by default; otherwise passable at this sigma [m].
  bool unseen_forbidden = true;
  double unseen_sigma_m = 0.1;  // [m] > 0; used when !unseen_forbidden
  void Validate() const;
};

struct TravelCostMap {
  Image<float> cost;          // >= 1 where passable; +inf where impassable
  Image<uint8_t> impassable;  // 1: over a limit or unseen-forbidden, 0: passable
  // What the rover's footprint is held to away from its centre. The slope and roughness are of
  // the plane over a footprint centred on the cell, so their limits say where the rover's centre
  // may be; the cells around an obstacle that they block are its halo, already the shape of the
  // rover. A point of the footprint is blocked only by what lies at the cell itself (a step over
  // the limit, or unseen-forbidden), and charged the cell's cost with the footprint-scale limits
  // not applied: counting the halo again at the footprint's points grew every obstacle by a
  // second half footprint and closed narrow gaps.
  Image<uint8_t> obstacle;  // 1: a step over the limit or unseen-forbidden (a subset of impassable)
  Image<float> point_cost;  // >= 1 where !obstacle (the cost formula, limits aside); +inf else
  Image<float> slope_rad, roughness_m, step_m, sigma_m;  // the terms, for inspection
  double x0_m = 0, y0_m = 0, posting_m = 1;
  std::string crs_wkt;
  int width() const { return cost.width(); }
  int height() const { return cost.height(); }
  double X(double col) const { return x0_m + col * posting_m; }  // as ElevationGrid's
  double Y(double row) const { return y0_m - row * posting_m; }
  double Col(double x_m) const { return (x_m - x0_m) / posting_m; }
  double Row(double y_m) const { return (y0_m - y_m) / posting_m; }
};

// Throws InvalidArgument when the rover's footprint is wider than the map.
TravelCostMap ComputeTravelCostMap(const ElevationGrid& dem, const RoverModel& rover,
                                   const TravelCostOptions& options = {});

// GeoTIFF, float32 (one data type per GeoTIFF): band 1 the cost (impassable cells hold the band's
// nodata value -1), band 2 the impassable mask (1 impassable, 0 passable); the DEM's
// georeferencing. Written to a temporary name and renamed.
void WriteCostMapGeoTiff(const std::string& path, const TravelCostMap& map);
// Colour PNG of the cost (a colour bar legend on the right, impassable cells dark red).
void WriteCostMapPng(const std::string& path, const TravelCostMap& map);

}  // namespace terranav::plan
