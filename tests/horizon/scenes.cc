// Test scenes with ground-truth sky masks (scenes.h).
#include "horizon/scenes.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/horizon/detect.h"
#include "testing/data.h"

namespace terranav::horizon::testing {

namespace {
constexpr double kDeg = M_PI / 180.0;

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t\r");
  return s.substr(a, b - a + 1);
}
}  // namespace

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

Panorama LoadStellariumPanorama(const std::string& folder) {
  const std::string dir = terranav::testing::DataDir() + "/" + folder;
  const std::string ini = dir + "/landscape.ini";
  std::ifstream in(ini);
  TN_CHECK(in.good(), IoError, ini << ": cannot open");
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
  TN_CHECK(kv["type"] == "spherical", IoError,
           ini << ": type=" << kv["type"] << ", only spherical panoramas are supported");
  TN_CHECK(!kv["maptex"].empty(), IoError, ini << ": no maptex");
  Panorama p;
  p.name = folder;
  p.bgra = ReadImage8(dir + "/" + kv["maptex"]);
  TN_CHECK(p.bgra.channels() == 4, IoError,
           dir << "/" << kv["maptex"] << ": expected RGBA (alpha = sky mask), got "
               << p.bgra.channels() << " channels");
  double sum = 0, n = 0;
  for (int y = 0; y < p.bgra.height(); ++y) {
    for (int x = 0; x < p.bgra.width(); ++x) {
      if (p.bgra(x, y, 3) != 0) continue;
      sum += (p.bgra(x, y, 0) * 1868 + p.bgra(x, y, 1) * 9617 + p.bgra(x, y, 2) * 4899) / 16384.0;
      n += 1;
    }
  }
  TN_CHECK(n > 0, IoError, dir << "/" << kv["maptex"] << ": no transparent (sky) pixel");
  p.sky_grey = sum / n;
  if (!kv["maptex_top"].empty()) p.top_alt_deg = std::stod(kv["maptex_top"]);
  if (!kv["maptex_bottom"].empty()) p.bottom_alt_deg = std::stod(kv["maptex_bottom"]);
  return p;
}

TruthView RenderPanoramaView(const Panorama& pano, const ViewSpec& spec) {
  TruthView v;
  v.camera = PinholeCamera::FromFov(spec.width, spec.height, spec.hfov_deg * kDeg);
  v.grey = Image<uint8_t>(spec.width, spec.height);
  v.sky = Image<uint8_t>(spec.width, spec.height);
  const Rigid3d world_from_camera =
      CameraOrientation(spec.azimuth_deg * kDeg, spec.pitch_deg * kDeg, spec.roll_deg * kDeg);
  const Eigen::Matrix3d rot = world_from_camera.RotationMatrix();
  const int pw = pano.bgra.width(), ph = pano.bgra.height();
  const double rows_per_deg = ph / (pano.top_alt_deg - pano.bottom_alt_deg);
  std::mt19937 rng(spec.noise_seed);
  std::normal_distribution<double> noise(0.0, spec.noise_sigma);
  for (int y = 0; y < spec.height; ++y) {
    for (int x = 0; x < spec.width; ++x) {
      const Eigen::Vector3d ray = rot * v.camera.Unproject(Eigen::Vector2d(x, y));
      double az = std::atan2(ray.x(), ray.y()) / kDeg;
      if (az < 0) az += 360.0;
      const double alt = std::atan2(ray.z(), std::hypot(ray.x(), ray.y())) / kDeg;
      const double u = az / 360.0 * pw - 0.5;
      const double vv = (pano.top_alt_deg - alt) * rows_per_deg - 0.5;
      const int u0 = static_cast<int>(std::floor(u));
      const int v0 = static_cast<int>(std::floor(vv));
      const double fu = u - u0, fv = vv - v0;
      double c[4] = {0, 0, 0, 0};
      for (int dy = 0; dy < 2; ++dy) {
        for (int dx = 0; dx < 2; ++dx) {
          const double wgt = (dx ? fu : 1 - fu) * (dy ? fv : 1 - fv);
          const int uu = ((u0 + dx) % pw + pw) % pw;
          const int row = v0 + dy;
          const int rr = std::clamp(row, 0, ph - 1);
          for (int k = 0; k < 3; ++k) c[k] += wgt * pano.bgra(uu, rr, k);
          // Outside the texture: above it sky, below it ground.
          const double a = row < 0 ? 0.0 : row >= ph ? 255.0 : pano.bgra(uu, rr, 3);
          c[3] += wgt * a;
        }
      }
      const double grey_tex = (c[0] * 1868 + c[1] * 9617 + c[2] * 4899) / 16384.0;
      const double alpha = c[3] / 255.0;
      // The alpha matte composites the ground over a sky: the file's own sky colour (that of
      // its fully transparent pixels) or a bright, dusty sky, brightest at the horizon.
      const double sky_grey = spec.sky == SkyStyle::kBrightGradient
                                  ? std::clamp(215.0 - 2.0 * std::max(alt, 0.0), 120.0, 215.0)
                                  : pano.sky_grey;
      double g = alpha * grey_tex + (1.0 - alpha) * sky_grey;
      g += noise(rng);
      v.grey(x, y) = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
      v.sky(x, y) = c[3] < 127.5 ? 1 : 0;
    }
  }
  v.truth_row = FirstGroundRows(v.sky.view());
  std::ostringstream name;
  name << pano.name << " az" << spec.azimuth_deg << " pitch" << spec.pitch_deg << " roll"
       << spec.roll_deg << " fov" << spec.hfov_deg;
  v.name = name.str();
  return v;
}

// ---------------------------------------------------------------- synthetic ray-cast scenes

const char* SynthSkyName(SynthSky s) {
  switch (s) {
    case SynthSky::kBlack: return "black";
    case SynthSky::kClear: return "clear";
    case SynthSky::kDusty: return "dusty";
    case SynthSky::kHazy: return "hazy";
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
                                            6.0 * Fbm(x / 40.0, y / 40.0, 3, seed + 17) +
                                            0.04 * r + 60.0 * std::pow(std::max(r - 1200.0, 0.0) / 800.0, 2));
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
    return (p[0] * (1 - fx) + p[1] * fx) * (1 - fy) + (p[n_] * (1 - fx) + p[n_ + 1] * fx) * fy + near;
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
        if (q.z() < t.Height(q.x(), q.y())) b = m; else a = m;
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
  static const Terrain terrain(7);
  TruthView v;
  v.camera = PinholeCamera::FromFov(spec.width, spec.height, spec.hfov_deg * kDeg);
  v.grey = Image<uint8_t>(spec.width, spec.height);
  v.sky = Image<uint8_t>(spec.width, spec.height);
  const Eigen::Matrix3d rot = CameraOrientation(spec.view_azimuth_deg * kDeg, spec.pitch_deg * kDeg,
                                                spec.roll_deg * kDeg)
                                  .RotationMatrix();
  const Eigen::Vector3d eye(0, 0, terrain.Height(0, 0) + 1.5);
  const double se = spec.sun_elevation_deg * kDeg, sa = spec.sun_azimuth_deg * kDeg;
  const Eigen::Vector3d sun(std::sin(sa) * std::cos(se), std::cos(sa) * std::cos(se), std::sin(se));
  double ambient = 0.3, visibility_m = 1e9;
  auto sky_radiance = [&](double alt) {
    switch (spec.sky) {
      case SynthSky::kBlack: return 0.01;
      case SynthSky::kClear: return 0.38 + 0.22 * std::exp(-std::max(alt, 0.0) * 6.0);
      case SynthSky::kDusty: return 0.78 + 0.12 * std::exp(-std::max(alt, 0.0) * 5.0);
      case SynthSky::kHazy: return 0.70 + 0.15 * std::exp(-std::max(alt, 0.0) * 4.0);
    }
    return 0.0;
  };
  switch (spec.sky) {
    case SynthSky::kBlack: ambient = 0.02; break;
    case SynthSky::kClear: ambient = 0.25; visibility_m = 30000; break;
    case SynthSky::kDusty: ambient = 0.35; visibility_m = 6000; break;
    case SynthSky::kHazy: ambient = 0.40; visibility_m = 1500; break;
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
                            terrain.Height(p.x(), p.y() - e) - terrain.Height(p.x(), p.y() + e), 2 * e)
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
      const double g = 255.0 * radiance + noise(rng);
      v.grey(x, y) = static_cast<uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  v.truth_row = FirstGroundRows(v.sky.view());
  std::ostringstream name;
  name << "synthetic " << SynthSkyName(spec.sky) << " sun" << spec.sun_elevation_deg << " az"
       << spec.view_azimuth_deg;
  v.name = name.str();
  return v;
}

}  // namespace terranav::horizon::testing
