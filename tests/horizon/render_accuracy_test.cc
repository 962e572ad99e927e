// Horizon profiles of analytic terrains against their exact horizons: a cone, a ridge,
// a crater rim around the observer (1-D maximisation of the exact height function along each
// ray), and a flat plain on a sphere (dip = acos(R / (R + h))), each below 0.01 degrees; a
// two-source, multi-level pyramid built through GDAL; camera curves from a known profile.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "terrain/synthetic_dem.h"
#include "terranav/horizon/render.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

using testing::CentredGrid;
using testing::HeightFunction;
using testing::PostGrid;
constexpr double kDeg = M_PI / 180.0;

// Exact flat-earth horizon along one ray: max over t in (0, t_max] of (h(t) - z0) / t, found by
// a 0.25 m scan refined by golden-section search around the best sample.
struct Truth {
  double elevation_rad, distance_m;
};
Truth ExactHorizon(const HeightFunction& h, double ox, double oy, double z0, double az,
                   double t_max) {
  const double sa = std::sin(az), ca = std::cos(az);
  auto g = [&](double t) { return (h(ox + t * sa, oy + t * ca) - z0) / t; };
  double best = -INFINITY, bt = 0;
  for (double t = 0.25; t <= t_max; t += 0.25) {
    const double v = g(t);
    if (v > best) {
      best = v;
      bt = t;
    }
  }
  double a = std::max(0.01, bt - 0.25), b = std::min(t_max, bt + 0.25);
  const double phi = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double c = b - phi * (b - a), d = a + phi * (b - a);
    if (g(c) > g(d))
      b = d;
    else
      a = c;
  }
  const double t = 0.5 * (a + b);
  if (g(t) > best) {
    best = g(t);
    bt = t;
  }
  return {std::atan(best), bt};
}

// Distance from (ox, oy) along az to the edge of the grid's interior (where the ray march stops).
double ExitDistance(const PostGrid& g, double ox, double oy, double az) {
  const double x1 = g.x_min + (g.width - 1) * g.spacing, y0 = g.y_max - (g.height - 1) * g.spacing;
  const double sa = std::sin(az), ca = std::cos(az);
  double t = INFINITY;
  if (sa > 1e-12) t = std::min(t, (x1 - ox) / sa);
  if (sa < -1e-12) t = std::min(t, (g.x_min - ox) / sa);
  if (ca > 1e-12) t = std::min(t, (g.y_max - oy) / ca);
  if (ca < -1e-12) t = std::min(t, (y0 - oy) / ca);
  return t;
}

struct Stats {
  double max_err_deg = 0;
  int n = 0;
};

// Compares the profile at every `every`-th azimuth in [az0, az1] (degrees) with ExactHorizon.
Stats CompareProfile(const HorizonProfile& p, const HeightFunction& h, const PostGrid& g, double ox,
                     double oy, double max_range, double az0_deg, double az1_deg, int every) {
  Stats s;
  for (size_t k = 0; k < p.size(); k += every) {
    const double az = p.start_azimuth_rad + k * p.azimuth_step_rad;
    const double az_deg = az / kDeg;
    if (az_deg < az0_deg || az_deg > az1_deg) continue;
    // Stop one post short of the edge, as the march does (its last sample lies inside).
    const double tmax = std::min(max_range, ExitDistance(g, ox, oy, az) - g.spacing);
    const Truth t = ExactHorizon(h, ox, oy, p.eye_z_m, az, tmax);
    const double err = std::abs(p.elevation_rad[k] - t.elevation_rad) / kDeg;
    s.max_err_deg = std::max(s.max_err_deg, err);
    ++s.n;
    EXPECT_LT(err, testing::kHorizonAnalyticDeg)
        << "azimuth " << az_deg << " deg: " << p.elevation_rad[k] / kDeg << " vs exact "
        << t.elevation_rad / kDeg;
  }
  return s;
}

HorizonRenderOptions FlatOptions(double range) {
  HorizonRenderOptions o;
  o.body_radius_m = 0;
  o.max_range_m = range;
  o.azimuth_step_rad = 1.0 * M_PI / 180.0;
  return o;
}

TEST(HorizonRenderAccuracyTest, Cone) {
  // Cone of height 120 m, slope 0.5, apex 600 m north of the observer.
  const HeightFunction cone = [](double x, double y) {
    return std::max(0.0, 120.0 - 0.5 * std::hypot(x, y - 600.0));
  };
  PostGrid g = CentredGrid(1000, 1);
  auto pyr = testing::MemoryPyramid(g, cone);
  for (Backend b : {Backend::kCpuReference, Backend::kCpu}) {
    auto r = HorizonRenderer::Create(pyr, FlatOptions(2000), b);
    const HorizonProfile p = r->Profile({0, 0, 1.5});
    // The apex azimuth: exactly atan((120 - 1.5) / 600).
    EXPECT_NEAR(p.elevation_rad[0], std::atan(118.5 / 600.0), testing::kHorizonAnalyticDeg * kDeg);
    EXPECT_NEAR(p.distance_m[0], 600.0, 1.0);
    const Stats s = CompareProfile(p, cone, g, 0, 0, 2000, 0, 360, 1);
    EXPECT_GT(s.n, 300);
    std::printf("[ accuracy ] cone (%s): max error %.5f deg over %d azimuths\n",
                std::string(BackendName(b)).c_str(), s.max_err_deg, s.n);
  }
}

TEST(HorizonRenderAccuracyTest, Ridge) {
  // North-south Gaussian ridge 80 m high, sigma 40 m, 500 m east of the observer.
  const HeightFunction ridge = [](double x, double) {
    return 80.0 * std::exp(-(x - 500) * (x - 500) / (2 * 1600.0));
  };
  PostGrid g = CentredGrid(800, 1);
  auto pyr = testing::MemoryPyramid(g, ridge);
  auto r = HorizonRenderer::Create(pyr, FlatOptions(5000), Backend::kCpu);
  const HorizonProfile p = r->Profile({0, 0, 1.5});
  const Stats s = CompareProfile(p, ridge, g, 0, 0, 5000, 40, 140, 1);
  EXPECT_GT(s.n, 100);
  std::printf("[ accuracy ] ridge: max error %.5f deg over %d azimuths\n", s.max_err_deg, s.n);
}

TEST(HorizonRenderAccuracyTest, CraterRimAroundObserver) {
  // Gaussian rim 60 m high, radius 400 m, sigma 30 m, centred on the observer.
  const HeightFunction rim = [](double x, double y) {
    const double r = std::hypot(x, y) - 400;
    return 60.0 * std::exp(-r * r / (2 * 900.0));
  };
  PostGrid g = CentredGrid(600, 1);
  auto pyr = testing::MemoryPyramid(g, rim);
  HorizonRenderOptions o = FlatOptions(550);
  o.azimuth_step_rad = 0.5 * M_PI / 180.0;
  auto r = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  const HorizonProfile p = r->Profile({0, 0, 1.5});
  const Truth t = ExactHorizon(rim, 0, 0, 1.5, 0, 550);
  double worst = 0;
  for (size_t k = 0; k < p.size(); ++k)
    worst = std::max(worst, std::abs(p.elevation_rad[k] - t.elevation_rad) / kDeg);
  std::printf("[ accuracy ] crater rim: max error %.5f deg over %zu azimuths\n", worst, p.size());
  for (size_t k = 0; k < p.size(); ++k) {
    ASSERT_NEAR(p.elevation_rad[k], t.elevation_rad, testing::kHorizonAnalyticDeg * kDeg)
        << "azimuth " << k * 0.5;
    ASSERT_NEAR(p.distance_m[k], t.distance_m, 2.0);
  }
}

TEST(HorizonRenderAccuracyTest, FlatPlainOnSphereDips) {
  PostGrid g = CentredGrid(6000, 10);
  auto pyr = testing::MemoryPyramid(g, [](double, double) { return 0.0; });
  for (double radius : {kMarsRadiusM, kMoonRadiusM, kEarthRadiusM}) {
    HorizonRenderOptions o;
    o.body_radius_m = radius;
    o.max_range_m = 5900;
    o.azimuth_step_rad = 5 * M_PI / 180.0;
    auto r = HorizonRenderer::Create(pyr, o, Backend::kCpu);
    for (double h : {1.5, 2.0}) {
      const HorizonProfile p = r->Profile({0, 0, h});
      const double dip = std::acos(radius / (radius + h));
      double worst = 0;
      for (size_t k = 0; k < p.size(); ++k)
        worst = std::max(worst, std::abs(p.elevation_rad[k] + dip) / kDeg);
      std::printf(
          "[ accuracy ] plain on sphere R=%.0f m, h=%.1f m: dip %.5f deg, max error %.6f deg\n",
          radius, h, dip / kDeg, worst);
      for (size_t k = 0; k < p.size(); ++k) {
        EXPECT_NEAR(p.elevation_rad[k], -dip, testing::kHorizonAnalyticDeg * kDeg)
            << "R " << radius << " h " << h << " azimuth " << k * 5;
        // Tangent point at arc length R * dip.
        EXPECT_NEAR(p.distance_m[k], radius * dip, 0.05 * radius * dip);
      }
    }
  }
  // No curvature: the plain's horizon is at the end of the range, just below 0.
  auto flat = HorizonRenderer::Create(pyr, FlatOptions(5000), Backend::kCpu);
  const HorizonProfile p = flat->Profile({0, 0, 1.5});
  EXPECT_NEAR(p.elevation_rad[0], -std::atan(1.5 / 5000), 1e-6);
}

TEST(HorizonRenderAccuracyTest, TwoSourcePyramidThroughGdal) {
  // Fine 1 m DEM (+-600 m) with a near rim, coarse 8 m DEM (+-3 km) with a far, higher rim:
  // the horizon comes from the far rim through the coarse levels, the near one through level 0.
  const HeightFunction terrain = [](double x, double y) {
    const double r = std::hypot(x, y);
    return 60.0 * std::exp(-(r - 400) * (r - 400) / (2 * 900.0)) +
           420.0 * std::exp(-(r - 2000) * (r - 2000) / (2 * 150.0 * 150.0)) + 0.02 * x;
  };
  const std::string dir = testing::TempDir();
  PostGrid gf = CentredGrid(600, 1), gc = CentredGrid(3000, 8);
  testing::WriteDemTiff(dir + "/fine.tif", gf, testing::SampleHeights(gf, terrain), 32633, 400000,
                        6000000);
  testing::WriteDemTiff(dir + "/coarse.tif", gc, testing::SampleHeights(gc, terrain), 32633, 400000,
                        6000000);
  terrain::TilePyramidBuildOptions bo;
  bo.dem_paths = {dir + "/fine.tif", dir + "/coarse.tif"};
  bo.has_origin = true;
  bo.origin_e = 400000;
  bo.origin_n = 6000000;
  bo.tile_size = 128;
  terrain::BuildTilePyramid(bo, dir + "/pyr");
  auto pyr = terrain::TilePyramid::Open(dir + "/pyr");
  ASSERT_GE(pyr->num_levels(), 5);
  HorizonRenderOptions o = FlatOptions(2900);
  o.azimuth_step_rad = 3 * M_PI / 180.0;
  auto r = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  // Observers inside the fine DEM, off-centre so that the two rims trade places by azimuth.
  for (auto [ox, oy] : {std::pair{0.0, 0.0}, std::pair{150.0, -90.0}, std::pair{-250.0, 260.0}}) {
    const HorizonProfile p = r->Profile({ox, oy, 1.5});
    Stats s;
    for (size_t k = 0; k < p.size(); ++k) {
      const double az = k * p.azimuth_step_rad;
      const Truth t = ExactHorizon(terrain, ox, oy, p.eye_z_m, az, 2900);
      const double err = std::abs(p.elevation_rad[k] - t.elevation_rad) / kDeg;
      s.max_err_deg = std::max(s.max_err_deg, err);
      EXPECT_LT(err, testing::kHorizonAnalyticDeg)
          << "observer " << ox << "," << oy << " azimuth " << az / kDeg;
    }
    std::printf("[ accuracy ] two-source pyramid, observer (%.0f, %.0f): max error %.5f deg\n", ox,
                oy, s.max_err_deg);
  }
}

TEST(HorizonRenderAccuracyTest, CameraCurveOfFlatPlainIsTheDipRow) {
  PostGrid g = CentredGrid(6000, 10);
  auto pyr = testing::MemoryPyramid(g, [](double, double) { return 0.0; });
  HorizonRenderOptions o;
  o.body_radius_m = kMarsRadiusM;
  o.max_range_m = 5900;
  auto r = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  CameraPose pose;
  pose.position = {0, 0, 1.5};
  pose.heading_rad = 30 * kDeg;
  pose.pitch_rad = 2 * kDeg;
  const HorizonCurve c = r->CameraCurve(cam, pose);
  ASSERT_EQ(c.row_px.size(), 320u);
  const double dip = std::acos(kMarsRadiusM / (kMarsRadiusM + 1.5));
  const Eigen::Matrix3d wfc = pose.WorldFromCameraRotation();
  for (int u = 0; u < 320; u += 7) {
    // Exact: the pixel in column u whose ray has elevation -dip (solve along the column).
    double lo = 0, hi = 239;
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      const Eigen::Vector3d d = wfc * cam.Unproject({double(u), mid});
      const double el = std::atan2(d.z(), std::hypot(d.x(), d.y()));
      (el > -dip ? lo : hi) = mid;
    }
    EXPECT_NEAR(c.row_px[u], 0.5 * (lo + hi), testing::kHorizonCurvePx) << "column " << u;
  }
  // Roll tilts the curve: the rows at the two image edges differ by about w * tan(roll).
  pose.roll_rad = 5 * kDeg;
  pose.pitch_rad = 0;
  const HorizonCurve rolled = r->CameraCurve(cam, pose);
  EXPECT_NEAR(rolled.row_px[319] - rolled.row_px[0], -319 * std::tan(5 * kDeg), 2.0);
  const Image<uint8_t> mask = SkyMaskFromCurve(rolled);
  EXPECT_EQ(mask(0, 0), 255);
  EXPECT_EQ(mask(319, 239), 0);
}

}  // namespace
}  // namespace terranav::horizon
