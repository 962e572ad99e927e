// Internal steps of the site mesh and the DEM's pictures (terranav/site/mesh.h), exposed to the
// tests: the triangulation on grid cells, the atlas scale, bilinear sampling, the relief ramp and
// the picture layout.
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::site::internal {

// Triangles on grid cells: cells[i] = (col, row) of vertex i; triangles counter-clockwise seen
// from above (x east, y north), as MeshFromDem documents (max_error_m = 0: no simplification).
struct MeshTopology {
  std::vector<std::array<int, 2>> cells;
  std::vector<Eigen::Vector3i> triangles;
};
MeshTopology TriangulateDem(const terranav::terrain::SiteDem& dem, double max_error_m);

// Atlas texels per cell along x and y (equal: square texels).
std::array<double, 2> AtlasTexelsPerCell(const terranav::terrain::DemGrid& grid,
                                         int texture_size_px);

// Bilinear sample at pixel (x, y) (centre of pixel (0, 0) at (0, 0)), clamped to the image;
// BGR (a grey image's one channel repeated).
std::array<double, 3> SampleBilinear(ImageView<const uint8_t> img, double x, double y);

// gdaldem hillshade's value for one 3x3 window (row-major, [0] north-west, [4] the centre), in
// [1, 255] before rounding; posting in metres.
double HillshadeValue(const std::array<double, 9>& window, double posting_m, double azimuth_deg,
                      double elevation_deg, double z_factor);

// The relief ramp at t in [0, 1] (clamped): BGR.
std::array<uint8_t, 3> ReliefRampBgr(double t);

// Where ColourReliefImage puts things (pixels).
struct ReliefLayout {
  int magnification = 1;  // map pixels per cell
  int map_width_px = 0, map_height_px = 0;
  int legend_x_px = 0;                              // the legend panel's left edge
  int width_px = 0, height_px = 0;                  // the whole picture
  int bar_x0_px = 0, bar_y0_px = 0, bar_y1_px = 0;  // colour bar: left, top (max), bottom (min)
  int bar_width_px = 0;
  double scale_bar_m = 0;                       // scale bar length [m] (1, 2 or 5 x 10^n)
  int scale_bar_px = 0;                         // its length in pixels
  int scale_bar_x0_px = 0, scale_bar_y_px = 0;  // its left end and row
};
ReliefLayout ComputeReliefLayout(const terranav::terrain::DemGrid& grid);

}  // namespace terranav::site::internal
