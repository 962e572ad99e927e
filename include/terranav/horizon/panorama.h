// Equirectangular panoramas and pinhole views cut from them, with the ground truth the alpha matte
// gives: a sky mask and, per column, the first ground row. The loader reads Stellarium
// "spherical" landscapes (landscape.ini + texture); a plain equirectangular image works as well.
//
// Texture geometry (Stellarium's LandscapeSpherical): column x covers azimuths
// left_azimuth_deg + [x, x + 1) * 360 / width, clockwise from north (azimuth grows to the right);
// row y covers altitudes linear between top_alt_deg (top edge of row 0) and bottom_alt_deg
// (bottom edge of the last row). Stellarium puts the left edge at east and turns it by
// angle_rotatez: left_azimuth_deg = 90 + angle_rotatez.
//
// Of landscape.ini only [landscape] type (must be "spherical"), maptex, maptex_top,
// maptex_bottom and angle_rotatez are read. Not supported: the fog and illumination layers
// (maptex_fog*, maptex_illum*), bottom_cap_color (below the texture is always ground here),
// polygonal horizons (polygonal_horizon_list), inline comments after a value, and the other
// landscape types (old_style, fisheye, polygonal).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"

namespace terranav::horizon {

// The panorama's geometry stays in degrees, a departure from the library's radians
// (ARCHITECTURE.md, Conventions) on purpose: these fields mirror the Stellarium landscape file
// (ini angles in degrees), and the view cutter places texel edges exactly at the file's degree
// values; a degrees -> radians -> degrees round trip is not exact (30 deg already is not), so the
// cut views, and the truth masks the accuracy tests score, would move by an ulp.
struct EquirectPanorama {
  // 1 (grey), 3 (BGR) or 4 (BGRA) channels, 8 bit. Alpha: 0 = sky (transparent), 255 = ground.
  Image<uint8_t> image;
  double top_alt_deg = 90;       // [deg] altitude of the top edge, (bottom_alt_deg, 90]
  double bottom_alt_deg = -90;   // [deg] altitude of the bottom edge, [-90, top_alt_deg)
  double left_azimuth_deg = 90;  // [deg] azimuth of the left edge of column 0, clockwise from north
  // Grey level (OpenCV's BGR2GRAY weights) averaged over the fully transparent pixels: the
  // file's own sky colour. NaN when the image has no alpha or no fully transparent pixel.
  double sky_grey = std::numeric_limits<double>::quiet_NaN();
  std::string source;  // the file or folder it came from (for messages)

  bool has_alpha() const { return image.channels() == 4; }
  // Throws InvalidArgument naming the field, its value and the rule (source in the message).
  void Validate() const;
};

// Reads <folder>/landscape.ini and the texture its maptex names (relative to the folder).
// Throws IoError naming the file and the field: missing or unreadable ini, type other than
// spherical, no maptex, a number that does not parse or is out of range, an unreadable texture,
// a texture without alpha or without a fully transparent (sky) pixel.
EquirectPanorama LoadStellariumLandscape(const std::string& folder);
// A plain equirectangular image (1, 3 or 4 channels) with the given geometry. Throws IoError for
// an unreadable image and InvalidArgument for a bad geometry.
EquirectPanorama LoadEquirectImage(const std::string& path, double top_alt_deg = 90,
                                   double bottom_alt_deg = -90, double left_azimuth_deg = 90);
// A folder -> LoadStellariumLandscape, anything else -> LoadEquirectImage with the defaults.
EquirectPanorama LoadPanorama(const std::string& path);

// What fills the sky behind the alpha matte (and above the texture).
enum class PanoramaSky {
  kFile,      // the panorama's sky_grey (must be finite when any pixel needs sky)
  kConstant,  // PanoramaViewOptions::sky_grey
  // A bright dusty sky, brightest at the horizon: clamp(215 - 2 max(alt_deg, 0), 120, 215).
  kBrightGradient,
};
const char* PanoramaSkyName(PanoramaSky s);

struct PanoramaViewOptions {
  PanoramaSky sky = PanoramaSky::kFile;
  double sky_grey = 128;    // kConstant: grey level, [0, 255]
  double noise_sigma = 0;   // Gaussian noise added to every pixel [grey levels], [0, 100]; 0: none
  uint32_t noise_seed = 1;  // std::mt19937 seed; one draw per pixel, row by row
  void Validate() const;    // throws InvalidArgument naming field, value and rule
};

struct PanoramaView {
  Image<uint8_t> grey;      // the view, camera.width x camera.height
  Image<uint8_t> sky_mask;  // 1 = sky (interpolated alpha < 127.5), 0 = ground; empty without alpha
  std::vector<int> first_ground_row;  // per column, FirstGroundRows(sky_mask); empty without alpha
  // The interpolated alpha of every pixel, in [0, 1] (1 = ground): the matte's ground coverage,
  // from which the sub-pixel truth is read (where it crosses one half); empty without alpha.
  Image<float> ground_coverage;
};

// Cuts the pinhole view seen by camera (distortion included: each pixel's ray is undistorted)
// oriented by world_from_camera (camera x right, y down, z forward -> site x east, y north,
// z up; only the rotation is used; see WorldFromCamera in core/transform.h). Each pixel samples the
// texture bilinearly at its centre's ray (azimuth wraps at 360; rows above the texture count as
// transparent sky, rows below as opaque ground, colour clamped to the edge row) with
// premultiplied alpha: the grey level is sum_i w_i alpha_i grey_i + (1 - alpha) * sky over the
// four texels (w_i their bilinear weights, alpha = sum_i w_i alpha_i), so a transparent texel's
// stored colour never shows, plus noise, rounded and clamped to [0, 255].
// Throws InvalidArgument for a bad camera, panorama or options, or kFile without a file sky
// colour when a pixel needs sky.
PanoramaView CutPanoramaView(const EquirectPanorama& pano, const PinholeCamera& camera,
                             const Rigid3d& world_from_camera,
                             const PanoramaViewOptions& options = {});

// Per column, the first row whose mask is 0 (ground); the height when the column is all sky.
std::vector<int> FirstGroundRows(ImageView<const uint8_t> sky_mask);
// CSV "column,row" (row = first ground row), one line per column, written atomically.
void WriteFirstGroundRowsCsv(const std::string& path, const std::vector<int>& rows);

}  // namespace terranav::horizon
