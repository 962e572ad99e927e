// Simulator ground truth (accuracy): rendered depth vs an independent CPU ray cast of the same
// DEM (with and without curvature), GT disparity vs reprojection through the rig and as a warp of
// right onto left, sky mask vs the horizon ray cast; the gravity model and odometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "terranav/core/error.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"
#include "testing/egl_test.h"
#include "testing/tolerances.h"

namespace terranav::sim {
namespace {

std::shared_ptr<render::EglContext> Context() {
  static std::shared_ptr<render::EglContext> ctx = render::EglContext::TryCreate();
  return ctx;
}
// Skips visibly without EGL; fails under TERRANAV_REQUIRE_EGL=1 (testing/egl_test.h).
#define TN_REQUIRE_EGL() TN_SKIP_WITHOUT_EGL(Context())

Rigid3d Look(const Eigen::Vector3d& eye, double azimuth, double elevation) {
  const Eigen::Vector3d z(std::sin(azimuth) * std::cos(elevation),
                          std::cos(azimuth) * std::cos(elevation), std::sin(elevation));
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, eye);
}

Terrain SmallTerrain(uint64_t seed, double extent = 16, double posting = 0.04) {
  TerrainGenOptions o;
  o.extent_m = extent;
  o.posting_m = posting;
  o.seed = seed;
  o.albedo_oversample = 2;
  return GenerateTerrain(o);
}

// True when the rendered depth is smooth around (x, y), so the pixel is not on a silhouette.
bool Smooth(const Image<float>& d, int x, int y) {
  if (x < 1 || y < 1 || x + 1 >= d.width() || y + 1 >= d.height()) return false;
  float lo = d(x, y), hi = d(x, y);
  for (int j = -1; j <= 1; ++j) {
    for (int i = -1; i <= 1; ++i) {
      lo = std::min(lo, d(x + i, y + j));
      hi = std::max(hi, d(x + i, y + j));
    }
  }
  return std::isfinite(hi) && hi - lo < 0.05 * lo;
}

void CheckDepthAgainstRayCast(double body_radius_m) {
  const Terrain t = SmallTerrain(5);
  Scene scene(Context(), t);
  const PinholeCamera cam = PinholeCamera::FromFov(160, 120, 1.0);
  const Rigid3d pose = Look(Eigen::Vector3d(0.2, -5, 1.5), 0.3, -0.35);
  render::RenderOptions o;
  o.lod_error_px = 1e-3;  // full resolution: the oracle has no level of detail
  o.body_radius_m = body_radius_m;
  const render::RenderedView v = scene.Render(cam, pose, o);
  int checked = 0;
  double worst = 0;
  for (int y = 2; y < cam.height; y += 7) {
    for (int x = 2; x < cam.width; x += 7) {
      if (!Smooth(v.depth_m, x, y)) continue;
      const Eigen::Vector3d ray_cam = cam.Unproject({double(x), double(y)});
      const double range =
          RayCastTerrain(t, pose.translation(), pose.rotation() * ray_cam, 60, body_radius_m);
      ASSERT_TRUE(std::isfinite(range)) << "ray cast missed at " << x << "," << y;
      const double z = range * ray_cam.z() / ray_cam.norm();
      worst = std::max(worst, std::abs(v.depth_m(x, y) - z) / z);
      ++checked;
    }
  }
  std::printf("[ measured ] depth vs ray cast (R=%g m): worst relative error %.3g over %d pixels\n",
              body_radius_m, worst, checked);
  EXPECT_GT(checked, 150);
  EXPECT_LE(worst, testing::kRenderDepthRayCastRel)
      << "largest relative depth error over " << checked << " pixels";
}

TEST(SimGroundTruth, DepthMatchesCpuRayCast) {
  TN_REQUIRE_EGL();
  CheckDepthAgainstRayCast(0);
}

TEST(SimGroundTruth, DepthMatchesCpuRayCastWithCurvature) {
  TN_REQUIRE_EGL();
  CheckDepthAgainstRayCast(500);  // a tiny body, so that d^2 / 2R matters within 16 m
}

void CheckStereo(const StereoRig& rig, const Terrain& t, const Rigid3d& site_from_left) {
  Scene scene(Context(), t);
  StereoRenderOptions o;
  o.render.lod_error_px = 0.05;
  o.sensor.noise_sigma_dn = 0;
  const StereoFrame f = RenderStereo(scene, rig, site_from_left, o, 1);
  const Rectification& rect = f.rectification;
  const PinholeCamera& c = rect.camera;
  const Rigid3d site_from_rl = site_from_left * rect.left_from_rect_left;
  const Rigid3d site_from_rr =
      site_from_left * rig.right_from_left.Inverse() * rect.right_from_rect_right;
  const Rigid3d rr_from_rl = site_from_rr.Inverse() * site_from_rl;
  // (1) d = f B / Z equals the reprojection of the left pixel's 3D point into the right view.
  double worst = 0;
  int checked = 0;
  for (int y = 0; y < c.height; y += 5) {
    for (int x = 0; x < c.width; x += 5) {
      const float z = f.rect_left.depth_m(x, y);
      if (!std::isfinite(z)) continue;
      const Eigen::Vector3d p = z * Eigen::Vector3d((x - c.cx) / c.fx, (y - c.cy) / c.fy, 1);
      const Eigen::Vector2d q = c.Project(rr_from_rl * p);
      const double d = f.disparity_left(x, y);
      worst = std::max({worst, std::abs(q.x() - (x - d)), std::abs(q.y() - y)});
      ++checked;
    }
  }
  EXPECT_GT(checked, 200);
  EXPECT_LE(worst, testing::kDisparityReprojectionPx);
  // (2) Warping the right image by the GT disparity reproduces the left image where both views
  // see the same surface (left-right consistent); a 1.5 px wrong disparity does not.
  auto warp_error = [&](double offset) {
    double sum = 0;
    int n = 0;
    for (int y = 2; y < c.height - 2; ++y) {
      for (int x = 2; x < c.width - 2; ++x) {
        const double d = f.disparity_left(x, y);
        if (d <= 0) continue;
        const double xr = x - d;
        const int i = static_cast<int>(std::floor(xr));
        if (i < 1 || i + 2 >= c.width) continue;
        if (std::abs(f.disparity_right(static_cast<int>(std::lround(xr)), y) - d) > 0.5)
          continue;  // occluded
        const double a = xr + offset - i;
        const int j = static_cast<int>(std::floor(xr + offset));
        if (j < 0 || j + 1 >= c.width) continue;
        const double b = xr + offset - j;
        (void)a;
        const double v = (1 - b) * f.rect_right_image(j, y) + b * f.rect_right_image(j + 1, y);
        sum += std::abs(v - f.rect_left_image(x, y));
        ++n;
      }
    }
    EXPECT_GT(n, c.width * c.height / 4);
    return sum / std::max(n, 1);
  };
  const double good = warp_error(0), wrong = warp_error(1.5);
  std::printf(
      "[ measured ] disparity reprojection worst %.3g px over %d px; warp mean |error| %.3f DN "
      "(1.5 px off: %.3f DN)\n",
      worst, checked, good, wrong);
  EXPECT_LE(good, testing::kWarpMeanAbsDn);
  EXPECT_GT(wrong, 2 * good) << "the warp check cannot tell a wrong disparity";
}

TEST(SimGroundTruth, RoverDisparityIsReprojectionAndWarpsRightOntoLeft) {
  TN_REQUIRE_EGL();
  RoverOptions ro;
  ro.width_px = 240;
  ro.height_px = 180;
  ro.focal_px = 240 / 2.0 / std::tan(0.5);
  const StereoRig rig = RoverRig(ro);
  CheckStereo(rig, SmallTerrain(9), Look(Eigen::Vector3d(-0.15, -5, 1.4), 0.1, -0.4));
}

TEST(SimGroundTruth, VergedRigIsRectifiedAndDisparityWarps) {
  TN_REQUIRE_EGL();
  StereoRig rig;
  rig.left = rig.right = PinholeCamera::FromFov(200, 200, 23 * M_PI / 180 * 2);
  // Right camera 0.5 m to the right, toed in by 3 deg and rolled by 0.5 deg.
  const Eigen::Matrix3d r = (Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(3 * M_PI / 180, Eigen::Vector3d::UnitY()))
                                .toRotationMatrix();
  rig.right_from_left = Rigid3d(r, -(r * Eigen::Vector3d(0.5, 0.01, 0)));
  CheckStereo(rig, SmallTerrain(11), Look(Eigen::Vector3d(-0.25, -5, 1.5), 0.05, -0.45));
}

TEST(SimGroundTruth, SkyMaskMatchesHorizonRayCast) {
  TN_REQUIRE_EGL();
  TerrainGenOptions g;
  g.extent_m = 60;
  g.posting_m = 0.1;
  g.relief_amplitude_m = 3;
  g.relief_wavelength_m = 30;
  g.seed = 4;
  g.albedo_oversample = 1;
  const Terrain t = GenerateTerrain(g);
  Scene scene(Context(), t);
  const PinholeCamera cam = PinholeCamera::FromFov(160, 120, 1.2);
  const Rigid3d pose = Look(Eigen::Vector3d(0, 0, t.HeightAt(0, 0) + 0.6), 0.7, 0.02);
  render::RenderOptions o;
  o.lod_error_px = 0.1;
  o.shadows = false;
  const render::RenderedView v = scene.Render(cam, pose, o);
  int columns = 0, with_sky = 0;
  for (int x = 3; x < cam.width; x += 8) {
    int rendered = cam.height, oracle = cam.height;
    for (int y = 0; y < cam.height; ++y) {
      if (v.sky_mask(x, y) == 0) {
        rendered = y;
        break;
      }
    }
    for (int y = 0; y < cam.height; ++y) {
      const Eigen::Vector3d ray = pose.rotation() * cam.Unproject({double(x), double(y)});
      if (std::isfinite(RayCastTerrain(t, pose.translation(), ray, 90))) {
        oracle = y;
        break;
      }
    }
    EXPECT_LE(std::abs(rendered - oracle), testing::kSkyBoundaryPx) << "column " << x;
    with_sky += oracle > 0;
    ++columns;
  }
  EXPECT_GT(with_sky, columns / 2) << "the view must show sky for the check to mean something";
}

TEST(SimGroundTruth, GravityModelRestsOnATiltedPlane) {
  Terrain t;
  t.posting_m = 0.5;
  t.origin_x_m = -10;
  t.origin_y_m = 10;
  t.height_m = Image<float>(41, 41);
  const double slope = std::tan(10 * M_PI / 180);
  for (int r = 0; r < 41; ++r) {
    for (int c = 0; c < 41; ++c)
      t.height_m(c, r) = static_cast<float>(slope * (t.origin_x_m + c * t.posting_m));
  }
  RoverOptions o;
  const Rigid3d pose = SettleRover(t, 1.3, -2.1, 0.7, o);
  const Eigen::Vector3d n = Eigen::Vector3d(-slope, 0, 1).normalized();
  EXPECT_LT((pose.RotationMatrix().col(2) - n).norm(), 1e-6);
  EXPECT_NEAR(pose.translation().z(), slope * 1.3, 1e-5);
  // The rover's x axis is the path heading projected onto the plane.
  const Eigen::Vector3d fx = pose.RotationMatrix().col(0);
  EXPECT_NEAR(std::atan2(fx.y(), fx.x()), 0.7, 0.05);
  EXPECT_LT(std::abs(fx.dot(pose.RotationMatrix().col(2))), 1e-12);
  // Odometry without slip, drift or noise integrates the true poses.
  o.path_xy_m = {Eigen::Vector2d(-5, -5), Eigen::Vector2d(3, -4), Eigen::Vector2d(4, 4)};
  o.slip_mean = o.slip_sigma = 0;
  o.slip_slope_gain_per_deg = 0;
  o.gyro_bias_deg_per_s = o.gyro_noise_deg_per_sqrt_s = o.gravity_noise_deg = 0;
  const std::vector<RoverFrame> frames = PlanTraverse(t, o);
  ASSERT_GT(frames.size(), 20u);
  double worst = 0;
  for (const RoverFrame& f : frames) {
    worst =
        std::max(worst, (f.odometry.head<2>() - f.site_from_rover.translation().head<2>()).norm());
  }
  EXPECT_LT(worst, 0.35) << "dead reckoning over a corner cuts it by at most a step";
  // With slip the odometry over-reads the travelled distance.
  o.slip_mean = 0.1;
  const std::vector<RoverFrame> slipping = PlanTraverse(t, o);
  const Eigen::Vector2d start = slipping.front().odometry.head<2>();
  const double odo = (slipping[10].odometry.head<2>() - start).norm();
  const double truth = (slipping[10].site_from_rover.translation().head<2>() - start).norm();
  EXPECT_NEAR(odo / truth, 1 / 0.9, 0.02);
}

TEST(SimGroundTruth, LodKeepsSkyLineOnWideTerrain) {
  TN_REQUIRE_EGL();
  // The horizon setup of the rover paper: 10 x 10 km at 9 m around 0.8 x 0.8 km at 1 m.
  TerrainGenOptions wide;
  wide.extent_m = 9999;
  wide.posting_m = 9;
  wide.relief_amplitude_m = 120;
  wide.relief_wavelength_m = 3000;
  wide.crater_sfd_a = 0.0;
  wide.rock_k = 0;
  wide.albedo_oversample = 1;
  const Terrain coarse = GenerateTerrain(wide);
  TerrainGenOptions local = wide;
  local.extent_m = 800;
  local.posting_m = 1;
  local.crater_sfd_a = 0.002;
  local.crater_min_diameter_m = 5;
  Terrain fine = GenerateTerrain(local);
  // The fine model follows the coarse relief (same generator seed and first octaves).
  Scene lod_scene(Context(), fine, &coarse);
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 1.2);
  const Rigid3d pose = Look(Eigen::Vector3d(10, 20, fine.HeightAt(10, 20) + 2), 2.0, 0.0);
  render::RenderOptions o;
  o.body_radius_m = 3389500;
  o.shadows = false;
  o.lod_error_px = 0.5;
  const render::RenderedView lod = lod_scene.Render(cam, pose, o);
  o.lod_error_px = 1e-4;
  const render::RenderedView full = lod_scene.Render(cam, pose, o);
  std::printf("[ measured ] LOD triangles %lld vs full %lld\n", lod.triangles, full.triangles);
  EXPECT_LT(lod.triangles, full.triangles / 3)
      << "LOD " << lod.triangles << " vs full " << full.triangles;
  int within = 0;
  for (int x = 0; x < cam.width; ++x) {
    int a = cam.height, b = cam.height;
    for (int y = 0; y < cam.height; ++y) {
      if (a == cam.height && !lod.sky_mask(x, y)) a = y;
      if (b == cam.height && !full.sky_mask(x, y)) b = y;
    }
    within += std::abs(a - b) <= 1;
  }
  EXPECT_GE(within, cam.width * 98 / 100);
}

}  // namespace
}  // namespace terranav::sim
