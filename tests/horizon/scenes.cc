// Test scenes with ground-truth sky masks (scenes.h).
#include "horizon/scenes.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <random>
#include <sstream>
#include <utility>

#include "horizon/eval.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/panorama.h"
#include "testing/data.h"

namespace terranav::horizon::testing {

namespace {
constexpr double kDeg = M_PI / 180.0;

// The library's panorama for a test one (a copy of the texture: a few MB, cheap next to a view).
EquirectPanorama AsLibraryPanorama(const Panorama& pano) {
  EquirectPanorama lib;
  lib.image = pano.bgra;
  lib.top_alt_deg = pano.top_alt_deg;
  lib.bottom_alt_deg = pano.bottom_alt_deg;
  lib.left_azimuth_deg = 0;  // texture azimuths (see LoadStellariumPanorama)
  lib.sky_grey = pano.sky_grey;
  lib.source = pano.name;
  return lib;
}
}  // namespace

std::vector<int> FirstGroundRows(ImageView<const uint8_t> sky) {
  return horizon::FirstGroundRows(sky);
}

Panorama LoadStellariumPanorama(const std::string& folder) {
  EquirectPanorama lib = LoadStellariumLandscape(terranav::testing::DataDir() + "/" + folder);
  // The views of these tests (detect_realdata_test.cc) give their azimuths from the texture's
  // left edge, as they did before the library knew Stellarium's orientation (left edge at east,
  // turned by angle_rotatez): keep that frame so that the recorded accuracy numbers stay
  // comparable. CutPanoramaView with left_azimuth_deg = 0 does the same arithmetic as before.
  lib.left_azimuth_deg = 0;
  Panorama p;
  p.top_alt_deg = lib.top_alt_deg;
  p.bottom_alt_deg = lib.bottom_alt_deg;
  p.sky_grey = lib.sky_grey;
  p.bgra = std::move(lib.image);
  p.name = folder;
  return p;
}

TruthView RenderPanoramaView(const Panorama& pano, const ViewSpec& spec) {
  TruthView v;
  v.camera = PinholeCamera::FromFov(spec.width, spec.height, spec.hfov_deg * kDeg);
  PanoramaViewOptions options;
  options.sky =
      spec.sky == SkyStyle::kBrightGradient ? PanoramaSky::kBrightGradient : PanoramaSky::kFile;
  options.noise_sigma = spec.noise_sigma;
  options.noise_seed = spec.noise_seed;
  PanoramaView cut = CutPanoramaView(
      AsLibraryPanorama(pano), v.camera,
      WorldFromCamera(spec.azimuth_deg * kDeg, spec.pitch_deg * kDeg, spec.roll_deg * kDeg),
      options);
  v.grey = std::move(cut.grey);
  v.sky = std::move(cut.sky_mask);
  v.truth_row = std::move(cut.first_ground_row);
  v.truth_row_px = HalfCoverageRows(std::as_const(cut.ground_coverage).view());
  std::ostringstream name;
  name << pano.name << " az" << spec.azimuth_deg << " pitch" << spec.pitch_deg << " roll"
       << spec.roll_deg << " fov" << spec.hfov_deg;
  v.name = name.str();
  return v;
}

// ---------------------------------------------------------------- synthetic ray-cast scenes

const char* SynthSkyName(SynthSky s) {
  switch (s) {
    case SynthSky::kBlack:
      return "black";
    case SynthSky::kClear:
      return "clear";
    case SynthSky::kDusty:
      return "dusty";
    case SynthSky::kHazy:
      return "hazy";
  }
  return "?";
}

namespace {

uint32_t Hash(int x, int y, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 374761393u + static_cast<uint32_t>(y) * 668265263u +
               seed * 2246822519u;
  h = (h ^ (h >> 13)) * 1274126177u;
  return h ^ (h >> 16);
}
double ValueNoise(double x, double y, uint32_t seed) {
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  double fx = x - x0, fy = y - y0;
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  auto v = [&](int i, int j) { return (Hash(x0 + i, y0 + j, seed) & 0xffffff) / double(0xffffff); };
  return (v(0, 0) * (1 - fx) + v(1, 0) * fx) * (1 - fy) + (v(0, 1) * (1 - fx) + v(1, 1) * fx) * fy;
}
double Fbm(double x, double y, int octaves, uint32_t seed) {
  double s = 0, a = 0.5, norm = 0;
  for (int o = 0; o < octaves; ++o) {
    s += a * ValueNoise(x, y, seed + o);
    norm += a;
    x *= 2.03;
    y *= 2.03;
    a *= 0.5;
  }
  return s / norm;
}

// A 4 km square heightfield, 4 m posts, centred on the camera: rolling terrain in a basin whose
// rim (a crater-like rise with distance) forms the far horizon.
class Terrain {
 public:
  explicit Terrain(uint32_t seed) : n_(1024), spacing_(4.0), h_(n_ * n_) {
    const double half = n_ * spacing_ / 2;
    for (int j = 0; j < n_; ++j) {
      for (int i = 0; i < n_; ++i) {
        const double x = i * spacing_ - half, y = j * spacing_ - half;
        const double r = std::hypot(x, y);
        h_[j * n_ + i] = static_cast<float>(70.0 * Fbm(x / 700.0, y / 700.0, 5, seed) +
                                            6.0 * Fbm(x / 40.0, y / 40.0, 3, seed + 17) + 0.04 * r +
                                            60.0 * std::pow(std::max(r - 1200.0, 0.0) / 800.0, 2));
      }
    }
  }
  double half() const { return n_ * spacing_ / 2; }
  bool Inside(double x, double y) const {
    return std::abs(x) < half() - spacing_ && std::abs(y) < half() - spacing_;
  }
  double Height(double x, double y) const {
    const double gx = (x + half()) / spacing_, gy = (y + half()) / spacing_;
    const int i = std::clamp(static_cast<int>(gx), 0, n_ - 2);
    const int j = std::clamp(static_cast<int>(gy), 0, n_ - 2);
    const double fx = gx - i, fy = gy - j;
    const float* p = &h_[j * n_ + i];
    const double near = 0.6 * (ValueNoise(x / 1.7, y / 1.7, 99) - 0.5);  // boulders' scale
    return (p[0] * (1 - fx) + p[1] * fx) * (1 - fy) + (p[n_] * (1 - fx) + p[n_ + 1] * fx) * fy +
           near;
  }

 private:
  int n_;
  double spacing_;
  std::vector<float> h_;
};

// Marches from origin along dir; returns the hit distance or -1.
double March(const Terrain& t, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0,
             double tmax, double rel_step) {
  double s = t0, prev = t0;
  while (s < tmax) {
    const Eigen::Vector3d p = o + s * d;
    if (!t.Inside(p.x(), p.y())) return -1;
    if (p.z() < t.Height(p.x(), p.y())) {
      double a = prev, b = s;  // bisection
      for (int i = 0; i < 12; ++i) {
        const double m = 0.5 * (a + b);
        const Eigen::Vector3d q = o + m * d;
        if (q.z() < t.Height(q.x(), q.y()))
          b = m;
        else
          a = m;
      }
      return b;
    }
    prev = s;
    s += std::max(0.1, rel_step * s);
  }
  return -1;
}

}  // namespace

TruthView RenderSyntheticView(const SynthSpec& spec) {
  static std::map<uint32_t, std::unique_ptr<Terrain>> terrains;
  std::unique_ptr<Terrain>& slot = terrains[spec.terrain_seed];
  if (!slot) slot = std::make_unique<Terrain>(spec.terrain_seed);
  const Terrain& terrain = *slot;
  TruthView v;
  v.camera = PinholeCamera::FromFov(spec.width, spec.height, spec.hfov_deg * kDeg);
  v.grey = Image<uint8_t>(spec.width, spec.height);
  v.sky = Image<uint8_t>(spec.width, spec.height);
  v.clean = Image<float>(spec.width, spec.height);
  const Eigen::Matrix3d rot =
      WorldFromCamera(spec.view_azimuth_deg * kDeg, spec.pitch_deg * kDeg, spec.roll_deg * kDeg)
          .RotationMatrix();
  const Eigen::Vector3d eye(0, 0, terrain.Height(0, 0) + 1.5);
  const double se = spec.sun_elevation_deg * kDeg, sa = spec.sun_azimuth_deg * kDeg;
  const Eigen::Vector3d sun(std::sin(sa) * std::cos(se), std::cos(sa) * std::cos(se), std::sin(se));
  double ambient = 0.3, visibility_m = 1e9;
  auto sky_radiance = [&](double alt) {
    switch (spec.sky) {
      case SynthSky::kBlack:
        return 0.01;
      case SynthSky::kClear:
        return 0.38 + 0.22 * std::exp(-std::max(alt, 0.0) * 6.0);
      case SynthSky::kDusty:
        return 0.78 + 0.12 * std::exp(-std::max(alt, 0.0) * 5.0);
      case SynthSky::kHazy:
        return 0.70 + 0.15 * std::exp(-std::max(alt, 0.0) * 4.0);
    }
    return 0.0;
  };
  switch (spec.sky) {
    case SynthSky::kBlack:
      ambient = 0.02;
      break;
    case SynthSky::kClear:
      ambient = 0.25;
      visibility_m = 30000;
      break;
    case SynthSky::kDusty:
      ambient = 0.35;
      visibility_m = 6000;
      break;
    case SynthSky::kHazy:
      ambient = 0.40;
      visibility_m = 1500;
      break;
  }
  std::mt19937 rng(spec.seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const Eigen::Vector3d d = (rot * v.camera.Unproject(Eigen::Vector2d(x, y))).normalized();
      const double hit = March(terrain, eye, d, 0.3, 6000.0, 0.01);
      double radiance;
      if (hit < 0) {
        radiance = sky_radiance(std::asin(std::clamp(d.z(), -1.0, 1.0)));
        v.sky(x, y) = 1;
      } else {
        v.sky(x, y) = 0;
        const Eigen::Vector3d p = eye + hit * d;
        const double e = 0.5;
        const Eigen::Vector3d n =
            Eigen::Vector3d(terrain.Height(p.x() - e, p.y()) - terrain.Height(p.x() + e, p.y()),
                            terrain.Height(p.x(), p.y() - e) - terrain.Height(p.x(), p.y() + e),
                            2 * e)
                .normalized();
        const double albedo = 0.30 + 0.30 * ValueNoise(p.x() / 0.9, p.y() / 0.9, 5) +
                              0.15 * ValueNoise(p.x() / 0.25, p.y() / 0.25, 6);
        double lit = std::max(0.0, n.dot(sun));
        if (lit > 0) {
          const Eigen::Vector3d o = p + 0.05 * n;
          if (March(terrain, o, sun, 0.2, 1500.0, 0.03) >= 0) lit = 0;
        }
        radiance = albedo * (ambient + 0.9 * lit);
        const double f = std::exp(-hit / visibility_m);
        radiance = radiance * f + sky_radiance(0.0) * (1 - f);
      }
      v.clean(x, y) = static_cast<float>(255.0 * radiance);
      const double g = 255.0 * radiance + noise(rng);
      v.grey(x, y) = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  v.truth_row = FirstGroundRows(v.sky.view());
  // The matte is binary (one ray per pixel centre).
  v.truth_row_px = HalfCoverageRowsOfSkyMask(v.sky.view());
  std::ostringstream name;
  name << "synthetic " << SynthSkyName(spec.sky) << " sun" << spec.sun_elevation_deg << " az"
       << spec.view_azimuth_deg;
  v.name = name.str();
  return v;
}

}  // namespace terranav::horizon::testing
