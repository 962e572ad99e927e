// Test scenes for horizon detection, with ground-truth sky masks:
//  - virtual pinhole views cut from the equirectangular Stellarium panoramas in ../shared/data
//    (alpha = sky mask), optionally with a synthetic sky composited behind the alpha matte;
//  - a small CPU ray caster over a procedural heightfield (sun elevation, cast shadows, black /
//    clear / dusty / hazy skies with aerial perspective). It lives here because the simulator
//    module was not available when these tests were written; it is deliberately simple.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"

namespace terranav::horizon::testing {

struct TruthView {
  Image<uint8_t> grey;         // 8-bit grey view
  Image<uint8_t> sky;          // 1 = sky, 0 = ground (ground truth)
  std::vector<int> truth_row;  // per column: first ground row from the top, [0, H]
  // Per column: the sub-pixel truth in pixel-centre rows, where the matte's ground coverage
  // crosses one half (HalfCoverageRows in eval.h; a binary matte gives truth_row - 1/2).
  std::vector<double> truth_row_px;
  Image<float> clean;  // ray-cast views: the noise-free grey level [DN] (empty for panoramas)
  PinholeCamera camera;
  std::string name;
};

// Per column, the first row whose mask is ground (H when the whole column is sky).
std::vector<int> FirstGroundRows(ImageView<const uint8_t> sky_mask);

struct Panorama {
  Image<uint8_t> bgra;          // equirectangular, 4 channels
  double top_alt_deg = 90;      // altitude of the top edge of the texture
  double bottom_alt_deg = -90;  // altitude of the bottom edge
  double sky_grey = 0;          // mean grey of the fully transparent (sky) pixels
  std::string name;
};
// <data>/<folder> through horizon::LoadStellariumLandscape (panorama.h). The views' azimuths are
// measured from the texture's left edge (not Stellarium's east + angle_rotatez), as the recorded
// accuracy numbers were. Throws IoError naming the file.
Panorama LoadStellariumPanorama(const std::string& folder);

// kFile: the alpha matte over the file's sky colour; kBrightGradient: over a bright dusty sky.
enum class SkyStyle { kFile, kBrightGradient };
struct ViewSpec {
  double azimuth_deg, pitch_deg, roll_deg, hfov_deg;
  int width, height;
  SkyStyle sky = SkyStyle::kFile;
  uint32_t noise_seed = 1;
  double noise_sigma = 2.0;  // grey levels
};
// horizon::CutPanoramaView with PinholeCamera::FromFov and WorldFromCamera (core/transform.h).
TruthView RenderPanoramaView(const Panorama& pano, const ViewSpec& spec);

enum class SynthSky { kBlack, kClear, kDusty, kHazy };
const char* SynthSkyName(SynthSky s);
struct SynthSpec {
  SynthSky sky;
  double sun_elevation_deg;
  double sun_azimuth_deg;
  double view_azimuth_deg;
  double pitch_deg = 0;
  double roll_deg = 0;
  int width = 256, height = 192;
  double hfov_deg = 60;
  uint32_t seed = 1;          // sensor noise
  uint32_t terrain_seed = 7;  // the heightfield (one per process and seed)
};
TruthView RenderSyntheticView(const SynthSpec& spec);

}  // namespace terranav::horizon::testing
