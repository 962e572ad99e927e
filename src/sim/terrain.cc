// Terrain: triangulated grid queries, the ray-cast oracle, the procedural generator.
#include "terranav/sim/terrain.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/internal/random.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"

namespace terranav::sim {

bool Terrain::Contains(double x, double y) const {
  return !height_m.empty() && x >= XMin() && x <= XMax() && y >= YMin() && y <= YMax();
}

double Terrain::HeightAt(double x, double y) const {
  if (!Contains(x, y)) return std::numeric_limits<double>::quiet_NaN();
  const double u = (x - origin_x_m) / posting_m, v = (origin_y_m - y) / posting_m;
  const int c = std::clamp(static_cast<int>(std::floor(u)), 0, width() - 2);
  const int r = std::clamp(static_cast<int>(std::floor(v)), 0, height() - 2);
  const double fu = std::clamp(u - c, 0.0, 1.0), fv = std::clamp(v - r, 0.0, 1.0);
  const double h00 = height_m(c, r), h10 = height_m(c + 1, r), h01 = height_m(c, r + 1),
               h11 = height_m(c + 1, r + 1);
  if (fu >= fv) return h00 + fu * (h10 - h00) + fv * (h11 - h10);
  return h00 + fv * (h01 - h00) + fu * (h11 - h01);
}

Eigen::Vector3d Terrain::NormalAt(double x, double y) const {
  const double e = 0.5 * posting_m;
  const double hx = HeightAt(std::min(x + e, XMax()), y) - HeightAt(std::max(x - e, XMin()), y);
  const double hy = HeightAt(x, std::min(y + e, YMax())) - HeightAt(x, std::max(y - e, YMin()));
  const double dx = std::min(x + e, XMax()) - std::max(x - e, XMin());
  const double dy = std::min(y + e, YMax()) - std::max(y - e, YMin());
  return Eigen::Vector3d(-hx / dx, -hy / dy, 1).normalized();
}

void Terrain::Validate(const std::string& name) const {
  TN_CHECK(width() >= 2 && height() >= 2, InvalidArgument,
           name << ".height_m: " << width() << "x" << height() << " must be at least 2x2 posts");
  TN_CHECK(std::isfinite(posting_m) && posting_m > 0, InvalidArgument,
           name << ".posting_m=" << posting_m << ": must be > 0");
  TN_CHECK(std::isfinite(origin_x_m) && std::isfinite(origin_y_m), InvalidArgument,
           name << ".origin: must be finite");
  TN_CHECK(std::isfinite(body_radius_m) && body_radius_m >= 0, InvalidArgument,
           name << ".body_radius_m=" << body_radius_m << ": must be >= 0");
  for (int y = 0; y < height(); ++y) {
    for (int x = 0; x < width(); ++x) {
      TN_CHECK(
          std::isfinite(height_m(x, y)), InvalidArgument,
          name << ".height_m(" << x << "," << y << ")=" << height_m(x, y) << ": must be finite");
    }
  }
}

double RayCastTerrain(const Terrain& t, const Eigen::Vector3d& o, const Eigen::Vector3d& direction,
                      double max_range_m, double body_radius_m, const Eigen::Vector2d& centre) {
  const Eigen::Vector3d d = direction.normalized();
  auto gap = [&](double s) {
    const Eigen::Vector3d p = o + s * d;
    double h = t.HeightAt(p.x(), p.y());
    if (std::isnan(h)) return std::numeric_limits<double>::infinity();
    if (body_radius_m > 0) h -= (p.head<2>() - centre).squaredNorm() / (2 * body_radius_m);
    return p.z() - h;
  };
  const double step = 0.25 * t.posting_m;
  double prev_s = 0, prev_g = gap(0);
  for (double s = step; s <= max_range_m + step; s += step) {
    const double si = std::min(s, max_range_m);
    const double g = gap(si);
    if (std::isfinite(prev_g) && prev_g >= 0 && g < 0) {
      double lo = prev_s, hi = si;
      for (int k = 0; k < 60; ++k) {
        const double mid = 0.5 * (lo + hi);
        (gap(mid) >= 0 ? lo : hi) = mid;
      }
      return 0.5 * (lo + hi);
    }
    prev_s = si;
    prev_g = g;
    if (si >= max_range_m) break;
  }
  return std::numeric_limits<double>::infinity();
}

void TerrainGenOptions::Validate() const {
  TN_OPTIONS_SCOPE("TerrainGenOptions");
  TN_CHECK_OPTION_GT(extent_m, 0);
  TN_CHECK_OPTION_GT(posting_m, 0);
  TN_CHECK(extent_m / posting_m <= 16383 && extent_m / posting_m >= 1, InvalidArgument,
           "TerrainGenOptions: extent_m / posting_m = " << extent_m / posting_m
                                                        << " posts per side must be in [1, 16383]");
  TN_CHECK_OPTION_GE(relief_amplitude_m, 0);
  TN_CHECK_OPTION_GT(relief_wavelength_m, 0);
  TN_CHECK(relief_persistence > 0 && relief_persistence < 1, InvalidArgument,
           "TerrainGenOptions.relief_persistence=" << relief_persistence << ": must be in (0, 1)");
  TN_CHECK_OPTION_GE(crater_sfd_a, 0);
  TN_CHECK_OPTION_GT(crater_sfd_b, 0);
  TN_CHECK(crater_min_diameter_m >= 0 && crater_max_diameter_m >= 0, InvalidArgument,
           "TerrainGenOptions.crater_min/max_diameter_m: must be >= 0");
  TN_CHECK_OPTION_IN(crater_depth_ratio, 0, 0.5);
  TN_CHECK_OPTION_IN(crater_rim_ratio, 0, 0.2);
  TN_CHECK_OPTION_IN(rock_k, 0, 0.5);
  TN_CHECK(rock_min_diameter_m >= 0 && rock_max_diameter_m > 0, InvalidArgument,
           "TerrainGenOptions.rock_min/max_diameter_m: must be >= 0 and > 0");
  TN_CHECK_OPTION_GE(body_radius_m, 0);
  TN_CHECK_OPTION_IN(albedo_oversample, 1, 16);
  TN_CHECK(static_cast<double>(extent_m / posting_m) * albedo_oversample <= 16383, InvalidArgument,
           "TerrainGenOptions: albedo of "
               << extent_m / posting_m * albedo_oversample
               << " texels per side exceeds 16383; lower albedo_oversample");
  TN_CHECK_OPTION_GE(threads, 0);
  TN_CHECK_OPTION_IN(plane_slope_rad, 0, 0.7);
  TN_CHECK_OPTION(std::isfinite(plane_uphill_azimuth_rad), plane_uphill_azimuth_rad,
                  "must be finite");
}

namespace {

// Runs fn(row_begin, row_end) over `rows` split among threads (0: NumThreads()).
template <typename Fn>
void ParallelRows(int rows, int threads, Fn fn) {
  const int n = std::max(1, std::min(ResolveNumThreads(threads), rows));
  ParallelFor(
      0, n,
      [&](int64_t k, int) {
        fn(static_cast<int>(rows * k / n), static_cast<int>(rows * (k + 1) / n));
      },
      n);
}

struct Crater {
  double x, y, radius, depth, rim;
};
struct Rock {
  double x, y, a, b, cos_t, sin_t, top, base_offset;
  uint8_t albedo;
};

}  // namespace

Terrain GenerateTerrain(const TerrainGenOptions& o, TerrainGenStats* stats) {
  o.Validate();
  const int n = static_cast<int>(std::lround(o.extent_m / o.posting_m)) + 1;
  Terrain t;
  t.posting_m = o.posting_m;
  t.origin_x_m = -0.5 * (n - 1) * o.posting_m;
  t.origin_y_m = 0.5 * (n - 1) * o.posting_m;
  t.body_radius_m = o.body_radius_m;
  t.height_m = Image<float>(n, n);
  const uint64_t seed = o.seed;
  if (o.plane) {
    // h = tan(slope) * (distance towards the uphill azimuth): linear in x and y, so every
    // triangle of the grid lies in the one plane (to float32 rounding).
    const double g = std::tan(o.plane_slope_rad);
    const double gx = g * std::sin(o.plane_uphill_azimuth_rad),
                 gy = g * std::cos(o.plane_uphill_azimuth_rad);
    for (int r = 0; r < n; ++r) {
      const double y = t.origin_y_m - r * o.posting_m;
      for (int c = 0; c < n; ++c) {
        t.height_m(c, r) = static_cast<float>(gx * (t.origin_x_m + c * o.posting_m) + gy * y);
      }
    }
    MakeRegolithAlbedo(t, seed, o.albedo_oversample);
    t.crs_wkt = internal::SiteCrsWkt(o.body_radius_m);
    if (stats) *stats = TerrainGenStats{};
    return t;
  }

  // Relief.
  std::vector<std::pair<double, double>> octaves;  // wavelength, amplitude
  for (double lambda = o.relief_wavelength_m, amp = o.relief_amplitude_m;
       lambda >= 2 * o.posting_m && amp > 1e-5; lambda *= 0.5, amp *= o.relief_persistence) {
    octaves.emplace_back(lambda, amp);
  }
  ParallelRows(n, o.threads, [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r) {
      const double y = t.origin_y_m - r * o.posting_m;
      float* row = t.height_m.row(r);
      for (int c = 0; c < n; ++c) {
        const double x = t.origin_x_m + c * o.posting_m;
        double h = 0;
        for (size_t k = 0; k < octaves.size(); ++k) {
          h += octaves[k].second *
               internal::GradientNoise(x / octaves[k].first, y / octaves[k].first, seed * 131 + k);
        }
        row[c] = static_cast<float>(h);
      }
    }
  });

  // Craters: sizes from the cumulative SFD by inverse transform, centres uniform over the grid
  // grown by the ejecta reach of the largest crater.
  internal::Rng rng(seed ^ 0xC0A7E125ull);
  std::vector<Crater> craters;
  double dmin = o.crater_min_diameter_m > 0 ? o.crater_min_diameter_m : 6 * o.posting_m;
  const double dmax = o.crater_max_diameter_m > 0 ? o.crater_max_diameter_m : o.extent_m / 3;
  if (o.crater_sfd_a > 0 && dmax > dmin) {
    const double b = o.crater_sfd_b;
    const double margin = 1.5 * dmax;
    const double area = (o.extent_m + 2 * margin) * (o.extent_m + 2 * margin);
    double count = area * o.crater_sfd_a * (std::pow(dmin, -b) - std::pow(dmax, -b));
    const double cap = 200000;
    if (count > cap) {  // raise the smallest diameter so that the count stays bounded
      dmin = std::pow(cap / (area * o.crater_sfd_a) + std::pow(dmax, -b), -1 / b);
      count = cap;
    }
    const int nc = static_cast<int>(std::lround(count));
    for (int k = 0; k < nc; ++k) {
      const double u = rng.Uniform();
      const double d =
          std::pow(std::pow(dmin, -b) - u * (std::pow(dmin, -b) - std::pow(dmax, -b)), -1 / b);
      const double freshness = 0.3 + 0.7 * rng.Uniform();  // degraded craters are shallower
      Crater cr;
      cr.x = (rng.Uniform() - 0.5) * (o.extent_m + 2 * margin);
      cr.y = (rng.Uniform() - 0.5) * (o.extent_m + 2 * margin);
      cr.radius = 0.5 * d;
      cr.depth = o.crater_depth_ratio * d * freshness;
      cr.rim = o.crater_rim_ratio * d * freshness;
      craters.push_back(cr);
    }
  }
  ParallelRows(n, o.threads, [&](int r0, int r1) {
    for (const Crater& cr : craters) {
      const double reach = 3 * cr.radius;
      const int c_lo =
          std::max(0, static_cast<int>(std::floor((cr.x - reach - t.origin_x_m) / o.posting_m)));
      const int c_hi =
          std::min(n - 1, static_cast<int>(std::ceil((cr.x + reach - t.origin_x_m) / o.posting_m)));
      const int row_lo =
          std::max(r0, static_cast<int>(std::floor((t.origin_y_m - cr.y - reach) / o.posting_m)));
      const int row_hi = std::min(
          r1 - 1, static_cast<int>(std::ceil((t.origin_y_m - cr.y + reach) / o.posting_m)));
      for (int r = row_lo; r <= row_hi; ++r) {
        const double dy = t.origin_y_m - r * o.posting_m - cr.y;
        float* row = t.height_m.row(r);
        for (int c = c_lo; c <= c_hi; ++c) {
          const double dx = t.origin_x_m + c * o.posting_m - cr.x;
          const double rho2 = (dx * dx + dy * dy) / (cr.radius * cr.radius);
          if (rho2 >= 9) continue;
          double dh;
          if (rho2 <= 1) {
            dh = -cr.depth + (cr.depth + cr.rim) * rho2;  // parabolic bowl up to the rim crest
          } else {
            const double rho = std::sqrt(rho2);
            dh = cr.rim * (1 / (rho2 * rho) - 1.0 / 27) / (1 - 1.0 / 27);  // ejecta ~ r^-3
          }
          row[c] += static_cast<float>(dh);
        }
      }
    }
  });

  // Rocks: Golombek & Rapp 1997, number density n(D) = -dF/dD / (pi D^2 / 4).
  std::vector<Rock> rocks;
  double rmin = o.rock_min_diameter_m > 0 ? o.rock_min_diameter_m : std::max(4 * o.posting_m, 0.05);
  const double rmax = o.rock_max_diameter_m;
  if (o.rock_k > 0 && rmax > rmin) {
    const double k = o.rock_k, q = 1.79 + 0.152 / k;
    const int bins = 256;
    std::vector<double> dgrid(bins + 1), cum(bins + 1, 0.0);
    for (int i = 0; i <= bins; ++i) dgrid[i] = rmin * std::pow(rmax / rmin, double(i) / bins);
    auto density = [&](double d) { return k * q * std::exp(-q * d) / (M_PI * d * d / 4); };
    for (int i = 1; i <= bins; ++i) {
      cum[i] = cum[i - 1] +
               0.5 * (density(dgrid[i - 1]) + density(dgrid[i])) * (dgrid[i] - dgrid[i - 1]);
    }
    const double area = o.extent_m * o.extent_m;
    const int nr = static_cast<int>(std::min(2.0e6, std::round(cum[bins] * area)));
    internal::Rng rrng(seed ^ 0x50C4500Dull);
    for (int i = 0; i < nr; ++i) {
      const double u = rrng.Uniform() * cum[bins];
      const int j = static_cast<int>(std::upper_bound(cum.begin(), cum.end(), u) - cum.begin());
      const int jj = std::clamp(j, 1, bins);
      const double f = (u - cum[jj - 1]) / std::max(cum[jj] - cum[jj - 1], 1e-300);
      const double d = dgrid[jj - 1] + std::clamp(f, 0.0, 1.0) * (dgrid[jj] - dgrid[jj - 1]);
      Rock rk;
      rk.x = (rrng.Uniform() - 0.5) * o.extent_m;
      rk.y = (rrng.Uniform() - 0.5) * o.extent_m;
      // Elliptic footprint of the same area as the circle of diameter d (Golombek's F counts
      // areas).
      const double aspect = 0.6 + 0.4 * rrng.Uniform();
      rk.a = 0.5 * d / std::sqrt(aspect);
      rk.b = 0.5 * d * std::sqrt(aspect);
      const double theta = rrng.Uniform() * M_PI;
      rk.cos_t = std::cos(theta);
      rk.sin_t = std::sin(theta);
      rk.top = d * (0.3 + 0.3 * rrng.Uniform());  // height above its base
      rk.base_offset = -0.15 * rk.top;            // partly buried
      rk.albedo = static_cast<uint8_t>(70 + 90 * rrng.Uniform());
      rocks.push_back(rk);
    }
    // Bases from the rock-free surface, so that overlapping rocks do not depend on their order.
    std::vector<double> base(rocks.size());
    for (size_t i = 0; i < rocks.size(); ++i) {
      const double h = t.HeightAt(std::clamp(rocks[i].x, t.XMin(), t.XMax()),
                                  std::clamp(rocks[i].y, t.YMin(), t.YMax()));
      base[i] = h + rocks[i].base_offset;
    }
    ParallelRows(n, o.threads, [&](int r0, int r1) {
      for (size_t i = 0; i < rocks.size(); ++i) {
        const Rock& rk = rocks[i];
        const int c_lo =
            std::max(0, static_cast<int>(std::floor((rk.x - rk.a - t.origin_x_m) / o.posting_m)));
        const int c_hi = std::min(
            n - 1, static_cast<int>(std::ceil((rk.x + rk.a - t.origin_x_m) / o.posting_m)));
        const int row_lo =
            std::max(r0, static_cast<int>(std::floor((t.origin_y_m - rk.y - rk.a) / o.posting_m)));
        const int row_hi = std::min(
            r1 - 1, static_cast<int>(std::ceil((t.origin_y_m - rk.y + rk.a) / o.posting_m)));
        for (int r = row_lo; r <= row_hi; ++r) {
          const double dy = t.origin_y_m - r * o.posting_m - rk.y;
          float* row = t.height_m.row(r);
          for (int c = c_lo; c <= c_hi; ++c) {
            const double dx = t.origin_x_m + c * o.posting_m - rk.x;
            const double u = (dx * rk.cos_t + dy * rk.sin_t) / rk.a,
                         v = (-dx * rk.sin_t + dy * rk.cos_t) / rk.b;
            const double rho2 = u * u + v * v;
            if (rho2 >= 1) continue;
            const float z = static_cast<float>(base[i] + rk.top * std::sqrt(1 - rho2));
            if (z > row[c]) row[c] = z;
          }
        }
      }
    });
    // Rock albedo painted at the texture's resolution (the highest rock surface wins).
    MakeRegolithAlbedo(t, seed, o.albedo_oversample);
    const int aw = t.albedo.width();
    const double ap = o.posting_m / o.albedo_oversample;
    Image<float> top(aw, aw, 1, -std::numeric_limits<float>::infinity());
    ParallelRows(aw, o.threads, [&](int r0, int r1) {
      for (size_t i = 0; i < rocks.size(); ++i) {
        const Rock& rk = rocks[i];
        const int c_lo =
            std::max(0, static_cast<int>(std::floor((rk.x - rk.a - t.origin_x_m) / ap)));
        const int c_hi =
            std::min(aw - 1, static_cast<int>(std::ceil((rk.x + rk.a - t.origin_x_m) / ap)));
        const int row_lo =
            std::max(r0, static_cast<int>(std::floor((t.origin_y_m - rk.y - rk.a) / ap)));
        const int row_hi =
            std::min(r1 - 1, static_cast<int>(std::ceil((t.origin_y_m - rk.y + rk.a) / ap)));
        for (int r = row_lo; r <= row_hi; ++r) {
          const double dy = t.origin_y_m - r * ap - rk.y;
          for (int c = c_lo; c <= c_hi; ++c) {
            const double dx = t.origin_x_m + c * ap - rk.x;
            const double u = (dx * rk.cos_t + dy * rk.sin_t) / rk.a,
                         v = (-dx * rk.sin_t + dy * rk.cos_t) / rk.b;
            const double rho2 = u * u + v * v;
            if (rho2 >= 1) continue;
            const float z = static_cast<float>(base[i] + rk.top * std::sqrt(1 - rho2));
            if (z > top(c, r)) {
              top(c, r) = z;
              // Rock texture: its own albedo with grain.
              const double g = 0.12 * (internal::HashUniform(c, r, seed * 7 + 2001) - 0.5);
              t.albedo(c, r) =
                  static_cast<uint8_t>(std::clamp(std::lround(rk.albedo * (1 + g)), 0L, 255L));
            }
          }
        }
      }
    });
  } else {
    MakeRegolithAlbedo(t, seed, o.albedo_oversample);
  }
  // The site origin is on the ground.
  const float h0 = static_cast<float>(t.HeightAt(0, 0));
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) t.height_m(c, r) -= h0;
  }
  t.crs_wkt = internal::SiteCrsWkt(o.body_radius_m);
  if (stats) {
    stats->craters = static_cast<int>(craters.size());
    stats->rocks = static_cast<int>(rocks.size());
  }
  return t;
}

void MakeRegolithAlbedo(Terrain& t, uint64_t seed, int oversample) {
  TN_CHECK(oversample >= 1 && oversample <= 16, InvalidArgument,
           "MakeRegolithAlbedo: oversample=" << oversample << ": must be in [1, 16]");
  const int w = (t.width() - 1) * oversample + 1, h = (t.height() - 1) * oversample + 1;
  t.albedo = Image<uint8_t>(w, h);
  const double p = t.posting_m / oversample;
  ParallelRows(h, 0, [&](int r0, int r1) {
    for (int r = r0; r < r1; ++r) {
      const double y = t.origin_y_m - r * p;
      for (int c = 0; c < w; ++c) {
        const double x = t.origin_x_m + c * p;
        double a = 0.55;
        a += 0.10 * internal::GradientNoise(x / 8.0, y / 8.0, seed * 7 + 1001);
        a += 0.06 * internal::GradientNoise(x / 1.0, y / 1.0, seed * 7 + 1002);
        a += 0.05 * internal::GradientNoise(x / 0.1, y / 0.1, seed * 7 + 1003);
        a += 0.05 * internal::GradientNoise(x / (3 * p), y / (3 * p), seed * 7 + 1005);
        a += 0.06 * (internal::HashUniform(c, r, seed * 7 + 1004) - 0.5);  // grain at the texel
        t.albedo(c, r) = static_cast<uint8_t>(std::clamp(std::lround(255 * a), 0L, 255L));
      }
    }
  });
}

}  // namespace terranav::sim

namespace terranav::sim {
namespace {

// Index into [0, n) of a mirrored repeat: 0 1 .. n-1 n-1 .. 1 0 0 1 ...
int Mirror(long long i, int n) {
  const long long period = 2LL * n;
  long long m = i % period;
  if (m < 0) m += period;
  return static_cast<int>(m < n ? m : period - 1 - m);
}

bool RowOpaque(ImageView<const uint8_t> alpha, int r) {
  const uint8_t* a = alpha.row(r);
  for (int c = 0; c < alpha.width(); ++c) {
    if (a[c * alpha.channels()] != 255) return false;
  }
  return true;
}

}  // namespace

void GroundTextureOptions::Validate() const {
  TN_OPTIONS_SCOPE("GroundTextureOptions");
  TN_CHECK((first_row == -1 && last_row == -1) || (first_row >= 0 && last_row >= first_row),
           InvalidArgument,
           "GroundTextureOptions: first_row=" << first_row << ", last_row=" << last_row
                                              << ": need 0 <= first_row <= last_row, or both -1");
  TN_CHECK_OPTION(texel_m == 0 || (texel_m > 0 && texel_m <= 1), texel_m,
                  "must be 0 (span the terrain) or in (0, 1]");
}

std::pair<int, int> GroundTextureRows(ImageView<const uint8_t> grey, ImageView<const uint8_t> alpha,
                                      const GroundTextureOptions& o, const std::string& name) {
  o.Validate();
  TN_CHECK(!grey.empty() && grey.channels() == 1, InvalidArgument,
           name << ": the texture must be a non-empty grey image (has " << grey.width() << "x"
                << grey.height() << "x" << grey.channels() << ")");
  TN_CHECK(alpha.empty() || (alpha.width() == grey.width() && alpha.height() == grey.height()),
           InvalidArgument,
           name << ": alpha " << alpha.width() << "x" << alpha.height()
                << " is not the image's size " << grey.width() << "x" << grey.height());
  if (o.first_row >= 0) {
    TN_CHECK(o.last_row < grey.height(), InvalidArgument,
             name << ": rows " << o.first_row << ":" << o.last_row << " outside the image's "
                  << grey.height() << " rows");
    if (!alpha.empty()) {
      for (int r = o.first_row; r <= o.last_row; ++r) {
        TN_CHECK(RowOpaque(alpha, r), InvalidArgument,
                 name << ": rows " << o.first_row << ":" << o.last_row << ": row " << r
                      << " has transparent (sky) pixels");
      }
    }
    return {o.first_row, o.last_row};
  }
  if (alpha.empty()) return {0, grey.height() - 1};
  int best_first = -1, best_len = 0;
  for (int r = 0; r < grey.height();) {
    if (!RowOpaque(alpha, r)) {
      ++r;
      continue;
    }
    const int first = r;
    while (r < grey.height() && RowOpaque(alpha, r)) ++r;
    if (r - first > best_len) {
      best_first = first;
      best_len = r - first;
    }
  }
  TN_CHECK(best_len > 0, InvalidArgument,
           name << ": no row is opaque throughout (the alpha channel marks every row as sky)");
  return {best_first, best_first + best_len - 1};
}

void DrapeGroundTexture(Terrain& t, ImageView<const uint8_t> grey, ImageView<const uint8_t> alpha,
                        const GroundTextureOptions& o, const std::string& name) {
  const auto [first, last] = GroundTextureRows(grey, alpha, o, name);
  const int rows = last - first + 1;
  TN_CHECK(t.width() >= 2 && t.height() >= 2, InvalidArgument,
           "DrapeGroundTexture: the terrain needs at least 2x2 posts");
  if (o.texel_m == 0) {  // one copy spanning the first to the last post
    Image<uint8_t> a(grey.width(), rows);
    for (int r = 0; r < rows; ++r) std::copy_n(grey.row(first + r), grey.width(), a.row(r));
    t.albedo = std::move(a);
    return;
  }
  const double sx = t.XMax() - t.XMin(), sy = t.YMax() - t.YMin();
  const long long nx = std::max(1LL, std::llround(sx / o.texel_m)),
                  ny = std::max(1LL, std::llround(sy / o.texel_m));
  // 16383: the renderer's texture limit, as TerrainGenOptions' albedo check.
  TN_CHECK(nx + 1 <= 16383 && ny + 1 <= 16383, InvalidArgument,
           name << ": texel_m=" << o.texel_m << " gives an albedo of " << nx + 1 << "x" << ny + 1
                << " texels over the " << sx << " x " << sy
                << " m terrain, more than 16383 per side; raise texel_m");
  // Texel (c, r) is centred at (XMin + c * sx / nx, YMax - r * sy / ny) (the renderer's post to
  // texel mapping) and carries texture pixel (c, r), mirrored at the edges.
  Image<uint8_t> a(static_cast<int>(nx) + 1, static_cast<int>(ny) + 1);
  for (int r = 0; r < a.height(); ++r) {
    const uint8_t* src = grey.row(first + Mirror(r, rows));
    uint8_t* dst = a.row(r);
    for (int c = 0; c < a.width(); ++c) dst[c] = src[Mirror(c, grey.width())];
  }
  t.albedo = std::move(a);
}

}  // namespace terranav::sim
