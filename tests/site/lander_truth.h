// Test and evaluation support: a simulated lander dataset's truth (README.md, "Simulated
// dataset") as ray-casting input and as the reference to score a DEM against. Reads truth.json
// (the rectified camera and baseline, each pair's site_from_rect_left and its true disparity
// maps under truth/pairs/), truth/terrain.tif and truth/visibility.tif (through terrain's
// DemReader). Only evaluation code may use it: the pipeline reads the manifest alone.
#pragma once

#include <string>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/site/raycast.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::testing {

// A raster of the truth on its own grid (cell centres as terrain::DemGrid defines them).
struct TruthRaster {
  terrain::DemGrid grid;
  Image<double> values;  // NaN: no data
  // Bilinear between cell centres (NaN outside the raster or next to no data).
  double Bilinear(double x_m, double y_m) const;
  // The cell whose centre is nearest (NaN outside).
  double Nearest(double x_m, double y_m) const;
};

struct LanderTruth {
  std::vector<site::RayCastPair> pairs;  // true rectified geometry, true poses, true disparities
  TruthRaster terrain;                   // heights [m]
  TruthRaster visibility;                // 1: seen by both cameras of at least one pair, else 0
};

// Throws IoError naming the file and field of anything missing or malformed. with_right false
// leaves the right maps empty.
LanderTruth ReadLanderTruth(const std::string& dataset_dir, bool with_right = true);

// Per cell of grid, 1 where the true surface point (terrain bilinear at the cell centre) is seen
// in both rectified views of some pair: it projects inside both images and both true disparity
// maps there (nearest pixel) agree with its disparity d within d * (0.01 + 2 posting / Z), the
// simulator's own visibility rule (depth within 1 % plus two terrain posts) in disparity terms.
// truth/visibility.tif is the same rule in the raw, wider views; rectification (alpha = 0) crops
// them, so this is what any method working on the rectified maps can see at best.
Image<uint8_t> RectifiedVisibility(const LanderTruth& truth, const terrain::DemGrid& grid);

// Reads band 1 of a north-up raster through terrain::DemReader.
TruthRaster ReadTruthRaster(const std::string& path);

}  // namespace terranav::testing
