// Equirectangular panoramas, the Stellarium spherical-landscape loader, and pinhole views cut from
// them (panorama.h). The view cutter is the one the horizon tests always used (moved here
// from tests/horizon/scenes.cc unchanged in its arithmetic, so that recorded accuracy numbers stay
// comparable).
#include "terranav/horizon/panorama.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "horizon/internal/text.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"

namespace terranav::horizon {

namespace {

constexpr double kDeg = M_PI / 180.0;

// Grey of a BGR(A) sample with OpenCV's BGR2GRAY weights (not rounded).
double GreyOf(double b, double g, double r) { return (b * 1868 + g * 9617 + r * 4899) / 16384.0; }

// The [landscape] section of a Stellarium landscape.ini: key -> value (last one wins, as
// QSettings).
std::map<std::string, std::string> ReadLandscapeSection(const std::string& ini) {
  std::ifstream in(ini);
  TN_CHECK(in.good(), IoError,
           ini << ": cannot open (a Stellarium landscape folder needs landscape.ini)");
  std::map<std::string, std::string> kv;
  std::string line, section;
  while (std::getline(in, line)) {
    line = Trim(line);
    if (line.empty() || line[0] == ';' || line[0] == '#') continue;
    if (line[0] == '[') {
      section = line;
      continue;
    }
    const size_t eq = line.find('=');
    if (section != "[landscape]" || eq == std::string::npos) continue;
    kv[Trim(line.substr(0, eq))] = Trim(line.substr(eq + 1));
  }
  return kv;
}

// An optional number of the [landscape] section; `fallback` when absent.
double IniNumber(const std::map<std::string, std::string>& kv, const std::string& key,
                 double fallback, const std::string& ini) {
  const auto it = kv.find(key);
  if (it == kv.end()) return fallback;
  double v = 0;
  size_t used = 0;
  try {
    v = std::stod(it->second, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  TN_CHECK(used > 0 && used == it->second.size() && std::isfinite(v), IoError,
           ini << ": [landscape] " << key << "='" << it->second << "': expected a finite number");
  return v;
}

double SkyGreyOfTransparentPixels(const Image<uint8_t>& bgra) {
  double sum = 0, n = 0;
  for (int y = 0; y < bgra.height(); ++y) {
    for (int x = 0; x < bgra.width(); ++x) {
      if (bgra(x, y, 3) != 0) continue;
      sum += GreyOf(bgra(x, y, 0), bgra(x, y, 1), bgra(x, y, 2));
      n += 1;
    }
  }
  return n > 0 ? sum / n : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

void EquirectPanorama::Validate() const {
  const std::string who = "EquirectPanorama(" + source + ")";
  const int c = image.channels();
  TN_CHECK(!image.view().empty(), InvalidArgument, who << ".image: empty");
  TN_CHECK(c == 1 || c == 3 || c == 4, InvalidArgument,
           who << ".image: " << c << " channels; expected 1 (grey), 3 (BGR) or 4 (BGRA)");
  TN_CHECK(std::isfinite(top_alt_deg) && top_alt_deg <= 90, InvalidArgument,
           who << ".top_alt_deg=" << top_alt_deg << ": must be finite and <= 90");
  TN_CHECK(std::isfinite(bottom_alt_deg) && bottom_alt_deg >= -90 && bottom_alt_deg < top_alt_deg,
           InvalidArgument,
           who << ".bottom_alt_deg=" << bottom_alt_deg
               << ": must be >= -90 and < top_alt_deg=" << top_alt_deg);
  TN_CHECK(std::isfinite(left_azimuth_deg), InvalidArgument,
           who << ".left_azimuth_deg=" << left_azimuth_deg << ": must be finite");
}

EquirectPanorama LoadStellariumLandscape(const std::string& folder) {
  const std::string ini = folder + "/landscape.ini";
  const std::map<std::string, std::string> kv = ReadLandscapeSection(ini);
  const auto type = kv.find("type");
  TN_CHECK(type != kv.end(), IoError,
           ini << ": [landscape] type: missing (expected type = spherical)");
  TN_CHECK(type->second == "spherical", IoError,
           ini << ": [landscape] type='" << type->second
               << "': only spherical landscapes are supported");
  const auto maptex = kv.find("maptex");
  TN_CHECK(maptex != kv.end() && !maptex->second.empty(), IoError,
           ini << ": [landscape] maptex: missing (the texture file name)");
  EquirectPanorama p;
  p.source = folder;
  p.top_alt_deg = IniNumber(kv, "maptex_top", 90.0, ini);
  p.bottom_alt_deg = IniNumber(kv, "maptex_bottom", -90.0, ini);
  TN_CHECK(p.top_alt_deg <= 90 && p.top_alt_deg > -90, IoError,
           ini << ": [landscape] maptex_top=" << p.top_alt_deg << ": must be in (-90, 90]");
  TN_CHECK(p.bottom_alt_deg >= -90 && p.bottom_alt_deg < p.top_alt_deg, IoError,
           ini << ": [landscape] maptex_bottom=" << p.bottom_alt_deg
               << ": must be in [-90, maptex_top=" << p.top_alt_deg << ")");
  // Stellarium: the texture's left edge is at east, turned by angle_rotatez (LandscapeSpherical).
  const double rotatez = IniNumber(kv, "angle_rotatez", 0.0, ini);
  p.left_azimuth_deg = std::fmod(90.0 + rotatez, 360.0);
  if (p.left_azimuth_deg < 0) p.left_azimuth_deg += 360.0;
  const std::string tex = folder + "/" + maptex->second;
  try {
    p.image = ReadImage8(tex);
  } catch (const IoError& e) {
    TN_THROW(IoError, ini << ": [landscape] maptex='" << maptex->second << "': " << e.what());
  }
  TN_CHECK(p.image.channels() == 4, IoError,
           tex << " ([landscape] maptex of " << ini << "): expected RGBA (alpha = sky mask), got "
               << p.image.channels() << " channels");
  p.sky_grey = SkyGreyOfTransparentPixels(p.image);
  TN_CHECK(std::isfinite(p.sky_grey), IoError,
           tex << " ([landscape] maptex of " << ini << "): no fully transparent (sky) pixel");
  return p;
}

EquirectPanorama LoadEquirectImage(const std::string& path, double top_alt_deg,
                                   double bottom_alt_deg, double left_azimuth_deg) {
  EquirectPanorama p;
  p.source = path;
  p.image = ReadImage8(path);
  p.top_alt_deg = top_alt_deg;
  p.bottom_alt_deg = bottom_alt_deg;
  p.left_azimuth_deg = left_azimuth_deg;
  p.Validate();
  if (p.has_alpha()) p.sky_grey = SkyGreyOfTransparentPixels(p.image);
  return p;
}

EquirectPanorama LoadPanorama(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return LoadStellariumLandscape(path);
  return LoadEquirectImage(path);
}

const char* PanoramaSkyName(PanoramaSky s) {
  switch (s) {
    case PanoramaSky::kFile:
      return "file";
    case PanoramaSky::kConstant:
      return "constant";
    case PanoramaSky::kBrightGradient:
      return "gradient";
  }
  return "?";
}

void PanoramaViewOptions::Validate() const {
  TN_CHECK(sky == PanoramaSky::kFile || sky == PanoramaSky::kConstant ||
               sky == PanoramaSky::kBrightGradient,
           InvalidArgument, "PanoramaViewOptions.sky=" << static_cast<int>(sky) << ": unknown");
  TN_CHECK(std::isfinite(sky_grey) && sky_grey >= 0 && sky_grey <= 255, InvalidArgument,
           "PanoramaViewOptions.sky_grey=" << sky_grey << ": must be in [0, 255]");
  TN_CHECK(std::isfinite(noise_sigma) && noise_sigma >= 0 && noise_sigma <= 100, InvalidArgument,
           "PanoramaViewOptions.noise_sigma=" << noise_sigma << ": must be in [0, 100]");
}

PanoramaView CutPanoramaView(const EquirectPanorama& pano, const PinholeCamera& camera,
                             const Rigid3d& world_from_camera, const PanoramaViewOptions& options) {
  pano.Validate();
  camera.Validate("CutPanoramaView camera");
  options.Validate();
  const bool has_alpha = pano.has_alpha();
  const int nc = pano.image.channels();
  PanoramaView v;
  v.grey = Image<uint8_t>(camera.width, camera.height);
  if (has_alpha) {
    v.sky_mask = Image<uint8_t>(camera.width, camera.height);
    v.ground_coverage = Image<float>(camera.width, camera.height);
  }
  const Eigen::Matrix3d rot = world_from_camera.RotationMatrix();
  const int pw = pano.image.width(), ph = pano.image.height();
  const double rows_per_deg = ph / (pano.top_alt_deg - pano.bottom_alt_deg);
  std::mt19937 rng(options.noise_seed);
  // std::normal_distribution needs sigma > 0; sigma 0 draws nothing.
  std::normal_distribution<double> noise(0.0, options.noise_sigma > 0 ? options.noise_sigma : 1.0);
  for (int y = 0; y < camera.height; ++y) {
    for (int x = 0; x < camera.width; ++x) {
      const Eigen::Vector3d ray = rot * camera.Unproject(Eigen::Vector2d(x, y));
      double az = std::atan2(ray.x(), ray.y()) / kDeg;
      if (az < 0) az += 360.0;
      const double alt = std::atan2(ray.z(), std::hypot(ray.x(), ray.y())) / kDeg;
      // Azimuth from the texture's left edge, in [0, 360) (exactly az when left_azimuth_deg = 0).
      double rel = az - pano.left_azimuth_deg;
      rel -= 360.0 * std::floor(rel / 360.0);
      const double u = rel / 360.0 * pw - 0.5;
      const double vv = (pano.top_alt_deg - alt) * rows_per_deg - 0.5;
      const int u0 = static_cast<int>(std::floor(u));
      const int v0 = static_cast<int>(std::floor(vv));
      const double fu = u - u0, fv = vv - v0;
      // Premultiplied-alpha bilinear filtering: each texel's grey counts by its weight times its
      // alpha, so the ground seen through a pixel is the opaque texels' grey and the colour that a
      // transparent texel happens to store never leaks into it (straight-alpha filtering blends
      // it in at the matte's edge, a fringe of the stored sky colour on the ground side that
      // moves the image's boundary off the matte's half-coverage crossing).
      double grey_premult = 0, c3 = 0;
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const double wgt = (dx ? fu : 1 - fu) * (dy ? fv : 1 - fv);
          const int uu = ((u0 + dx) % pw + pw) % pw;
          const int row = v0 + dy;
          const int rr = std::clamp(row, 0, ph - 1);
          const double grey_texel =
              nc == 1 ? pano.image(uu, rr, 0)
                      : GreyOf(pano.image(uu, rr, 0), pano.image(uu, rr, 1), pano.image(uu, rr, 2));
          // Outside the texture: above it sky, below it ground; inside, the alpha (opaque without).
          const double a = row < 0     ? 0.0
                           : row >= ph ? 255.0
                           : has_alpha ? pano.image(uu, rr, 3)
                                       : 255.0;
          c3 += wgt * a;
          grey_premult += wgt * (a / 255.0) * grey_texel;
        }
      }
      const double alpha = c3 / 255.0;
      double sky_grey = 0;
      switch (options.sky) {
        case PanoramaSky::kFile:
          sky_grey = pano.sky_grey;
          break;
        case PanoramaSky::kConstant:
          sky_grey = options.sky_grey;
          break;
        case PanoramaSky::kBrightGradient:
          sky_grey = std::clamp(215.0 - 2.0 * std::max(alt, 0.0), 120.0, 215.0);
          break;
      }
      if (!std::isfinite(sky_grey)) {
        // Only kFile without a file sky colour: fine while no pixel sees sky (1e-9: the bilinear
        // weights of an opaque texel may sum to a hair below 1).
        TN_CHECK(alpha > 1.0 - 1e-9, InvalidArgument,
                 "CutPanoramaView: PanoramaViewOptions.sky=file but "
                     << pano.source
                     << " has no file sky colour (no fully transparent pixel) and pixel (" << x
                     << ", " << y << ") sees sky; use sky=constant or gradient");
        sky_grey = 0;
      }
      double g = grey_premult + (1.0 - alpha) * sky_grey;
      if (options.noise_sigma > 0) g += noise(rng);
      v.grey(x, y) = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
      if (has_alpha) {
        v.sky_mask(x, y) = c3 < 127.5 ? 1 : 0;
        v.ground_coverage(x, y) = static_cast<float>(alpha);
      }
    }
  }
  if (has_alpha) v.first_ground_row = FirstGroundRows(v.sky_mask.view());
  return v;
}

std::vector<int> FirstGroundRows(ImageView<const uint8_t> sky) {
  std::vector<int> rows(sky.width(), sky.height());
  for (int x = 0; x < sky.width(); ++x) {
    for (int y = 0; y < sky.height(); ++y) {
      if (!sky(x, y)) {
        rows[x] = y;
        break;
      }
    }
  }
  return rows;
}

void WriteFirstGroundRowsCsv(const std::string& path, const std::vector<int>& rows) {
  std::ostringstream s;
  s << "column,row\n";
  for (size_t x = 0; x < rows.size(); ++x) s << x << ',' << rows[x] << '\n';
  WriteFileAtomic(path, s.str());
}

}  // namespace terranav::horizon
