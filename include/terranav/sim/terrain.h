// Simulator terrain in the site frame (ARCHITECTURE.md, Conventions: x east, y north, z up,
// metres): procedural planetary terrain (fBm gradient noise; simple bowl craters with raised rims
// and ejecta following a cumulative size-frequency distribution N(>D) = a D^-b, Melosh 1989; rocks
// with the Golombek & Rapp 1997 size distribution F_k(D) = k exp(-q(k) D)), real elevation models
// read through GDAL and resampled into an azimuthal-equidistant site frame, GeoTIFF truth files.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "terranav/core/image.h"

namespace terranav::sim {

// A regular height grid. Post (col, row) is at x = origin_x_m + col * posting_m,
// y = origin_y_m - row * posting_m (row 0 north). The surface between posts is the triangulated
// grid, each cell split along its north-west to south-east diagonal (what the renderer draws).
struct Terrain {
  Image<float> height_m;  // height above the body's datum [m]
  double origin_x_m = 0;
  double origin_y_m = 0;
  double posting_m = 1;
  Image<uint8_t>
      albedo;  // grey texture spanning the first to the last post (any size); may be empty
  double body_radius_m = 3389500;  // for the d^2/(2R) curvature drop of distant terrain
  std::string crs_wkt;             // WKT of the site frame as a projected CRS (written to GeoTIFFs)

  int width() const { return height_m.width(); }
  int height() const { return height_m.height(); }
  double XMin() const { return origin_x_m; }
  double XMax() const { return origin_x_m + (width() - 1) * posting_m; }
  double YMin() const { return origin_y_m - (height() - 1) * posting_m; }
  double YMax() const { return origin_y_m; }
  bool Contains(double x_m, double y_m) const;
  // Height of the triangulated surface; NaN outside the grid.
  double HeightAt(double x_m, double y_m) const;
  // Upward unit normal of the triangle under (x, y) (central differences at the posts otherwise).
  Eigen::Vector3d NormalAt(double x_m, double y_m) const;
  // Throws InvalidArgument naming `name` unless the grid is >= 2x2, finite, posting > 0.
  void Validate(const std::string& name = "terrain") const;
};

// First intersection of the ray origin + t * direction (t > 0, t <= max_range_m) with the
// triangulated surface, by marching in steps of a quarter posting and bisecting the crossing;
// an oracle for the rasteriser, written independently of it. Returns +inf when nothing is hit.
// body_radius_m > 0 lowers the surface by d^2/(2R), d measured from curvature_centre_xy_m.
double RayCastTerrain(const Terrain& terrain, const Eigen::Vector3d& origin_m,
                      const Eigen::Vector3d& direction, double max_range_m,
                      double body_radius_m = 0,
                      const Eigen::Vector2d& curvature_centre_xy_m = Eigen::Vector2d::Zero());

struct TerrainGenOptions {
  double extent_m = 40;     // [m] side of the square, centred on the site origin, > 0
  double posting_m = 0.04;  // [m] > 0; at most 16384 posts per side
  uint64_t seed = 1;
  // Relief: fractal Brownian motion of gradient noise.
  double relief_amplitude_m = 0.6;  // [m] standard deviation scale of the first octave, >= 0
  double relief_wavelength_m = 25;  // [m] wavelength of the first octave, > 0
  double relief_persistence = 0.5;  // amplitude ratio of successive octaves, (0, 1)
  // Craters: cumulative N(>D) = crater_sfd_a * D^-crater_sfd_b per m^2 (D in m).
  double crater_sfd_a = 0.004;       // [1/m^2] craters larger than 1 m per square metre, >= 0
  double crater_sfd_b = 2.0;         // cumulative slope, > 0
  double crater_min_diameter_m = 0;  // [m] 0: 6 postings
  double crater_max_diameter_m = 0;  // [m] 0: extent / 3
  double crater_depth_ratio = 0.2;   // depth / diameter of a fresh crater
  double crater_rim_ratio = 0.04;    // rim height / diameter of a fresh crater
  // Rocks: Golombek k (cumulative fractional area of all rocks), diameter range.
  double rock_k = 0.06;              // in [0, 0.5]; 0: no rocks
  double rock_min_diameter_m = 0;    // [m] 0: max(4 postings, 0.05)
  double rock_max_diameter_m = 2.0;  // [m]
  double body_radius_m = 3389500;    // [m] Mars
  int albedo_oversample = 4;  // albedo texels per posting, in [1, 16] (image detail below a post)
  int threads = 0;            // 0: NumThreads(); results do not depend on it
  // A plane instead of relief, craters and rocks (the lander paper's synthetic scene, SPEC 1.1):
  // height 0 at the site origin, rising at plane_slope_rad towards plane_uphill_azimuth_rad; the
  // regolith albedo as above (seed, albedo_oversample). The relief, crater and rock fields are
  // then unused.
  bool plane = false;
  // [rad] in [0, 0.7]: 40 degrees, about the angle of repose of loose regolith (no natural
  // surface is steeper at the scale of a lander's site).
  double plane_slope_rad = 0;
  double plane_uphill_azimuth_rad = 0;  // [rad] clockwise from north, finite
  void Validate() const;
};

struct TerrainGenStats {
  int craters = 0;
  int rocks = 0;
};

// Deterministic in the options (seed included): the same options give the same bytes. The
// height at the site origin is 0 (the origin is on the ground). Albedo: procedural regolith.
Terrain GenerateTerrain(const TerrainGenOptions& options, TerrainGenStats* stats = nullptr);

struct DemLoadOptions {
  // [rad] geographic position of the site origin on the DEM's datum; NaN: the DEM's centre
  double origin_lon_rad = std::numeric_limits<double>::quiet_NaN();
  double origin_lat_rad = std::numeric_limits<double>::quiet_NaN();
  double extent_m = 0;   // [m] side of the square site grid; 0: half the DEM's smaller side
  double posting_m = 0;  // [m] 0: the DEM's native posting at the origin
  int max_posts = 2048;  // cap per side; the posting grows to respect it
};

// Any raster GDAL reads with a CRS (GeoTIFF, PDS .LBL/.IMG, USGS DEM, ...), band 1, scale and
// offset applied, resampled bilinearly into a site frame: the azimuthal-equidistant projection
// of the DEM's own datum centred on the origin. Throws IoError naming the path for an unreadable
// file, a missing or unusable CRS, or a site grid reaching outside the data or onto nodata.
Terrain LoadDem(const std::string& path, const DemLoadOptions& options = {});

// Procedural regolith albedo (fBm plus grain) with `oversample` texels per posting (replaces
// terrain.albedo).
void MakeRegolithAlbedo(Terrain& terrain, uint64_t seed, int oversample = 4);

// The ground part of an image as the terrain's albedo (e.g. the rows of a panorama below its
// horizon: the lander paper textures its synthetic plane with a real Mars image, SPEC 1.1).
struct GroundTextureOptions {
  // Rows of the image used, inclusive, 0-based. Both -1: the longest run of rows whose every
  // pixel is opaque in the alpha channel (255; a Stellarium panorama's sky is transparent), or
  // every row of an image without alpha. Rows given must hold no transparent pixel.
  int first_row = -1, last_row = -1;
  // [m] ground size of one texture pixel, in (0, 1]; the rows are repeated over the terrain,
  // mirrored at every edge (no seam for any image). The albedo's texel is extent / round(extent /
  // texel_m), texel_m itself when it divides the terrain's side. 0: the rows span the terrain
  // (one copy, stretched to the first and last posts).
  double texel_m = 0;
  void Validate() const;
};
// grey: the texture (1 channel); alpha: empty or grey's size (255 opaque). Replaces
// terrain.albedo. Throws InvalidArgument naming `name` (the file) and the rows when they are
// outside the image, hold a transparent pixel, or no row is opaque, and when the albedo would
// exceed 16383 texels per side (the renderer's texture limit).
void DrapeGroundTexture(Terrain& terrain, ImageView<const uint8_t> grey,
                        ImageView<const uint8_t> alpha, const GroundTextureOptions& options,
                        const std::string& name = "texture");
// The rows DrapeGroundTexture uses: {first, last}, inclusive (same rules and errors).
std::pair<int, int> GroundTextureRows(ImageView<const uint8_t> grey, ImageView<const uint8_t> alpha,
                                      const GroundTextureOptions& options,
                                      const std::string& name = "texture");

// GeoTIFF truth files in the site frame (float32 heights; nodata NaN). Written atomically.
void WriteTerrainGeoTiff(const std::string& path, const Terrain& terrain);
// An 8-bit mask on the grid of `terrain` (e.g. a dataset's truth/visibility.tif).
void WriteMaskGeoTiff(const std::string& path, const Terrain& terrain,
                      ImageView<const uint8_t> mask);
// Reads a north-up GeoTIFF in a metric CRS (as written above) into a Terrain (no albedo).
Terrain ReadTerrainGeoTiff(const std::string& path);

}  // namespace terranav::sim
