// Heightfield renderer against analytic truth: depth of a plane for a pinhole and a distorted
// camera, Lambert radiance, a cast shadow, the sensor model; bad input.
#include "terranav/render/heightfield_renderer.h"

#include <gtest/gtest.h>

#include <cmath>

#include "terranav/core/error.h"
#include "testing/egl_test.h"
#include "testing/tolerances.h"

namespace terranav::render {
namespace {

std::shared_ptr<EglContext> Context() {
  static std::shared_ptr<EglContext> ctx = EglContext::TryCreate();
  return ctx;
}
// Skips visibly without EGL; fails under TERRANAV_REQUIRE_EGL=1 (testing/egl_test.h).
#define TN_REQUIRE_EGL() TN_SKIP_WITHOUT_EGL(Context())

// Camera looking along azimuth 0 (north), optical axis at elevation `el`, at height h.
Rigid3d LookNorth(double el, double h) {
  const Eigen::Vector3d z(0, std::cos(el), std::sin(el)), x(1, 0, 0);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Rigid3d(r, Eigen::Vector3d(0.3, -0.2, h));
}

struct Plane {
  Image<float> h{3, 3, 1, 0.f};
  HeightfieldLayer Layer(double half_m) const {
    HeightfieldLayer l;
    l.height_m = h.view();
    l.origin_x_m = -half_m;
    l.origin_y_m = half_m;
    l.posting_m = half_m;
    l.albedo = 0.4;
    return l;
  }
};

// Analytic depth along the optical axis of the ray through `pixel` hitting z = 0; inf if none.
double PlaneDepth(const PinholeCamera& cam, const Rigid3d& world_from_cam, double x, double y) {
  const Eigen::Vector3d ray_cam = cam.Unproject({x, y});
  const Eigen::Vector3d ray = world_from_cam.rotation() * ray_cam;
  if (ray.z() >= 0) return std::numeric_limits<double>::infinity();
  const double t = -world_from_cam.translation().z() / ray.z();
  return t * ray_cam.z();
}

TEST(HeightfieldRenderer, PlaneDepthMatchesPinholeGeometry) {
  TN_REQUIRE_EGL();
  auto r = HeightfieldRenderer::Create(Context());
  Plane plane;
  r->SetLayers({plane.Layer(200)});
  PinholeCamera cam = PinholeCamera::FromFov(97, 61, 0.9);
  cam.cx = 45.3;  // off-centre principal point
  cam.cy = 33.7;
  const Rigid3d pose = LookNorth(-0.15, 1.7);
  RenderOptions o;
  o.shadows = false;
  const RenderedView v = r->Render(cam, pose, o);
  int checked = 0, sky = 0;
  double worst = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const double z = PlaneDepth(cam, pose, x, y);
      // The plane ends 200 m away: compare where the analytic hit lies well inside it.
      if (!(z < 100)) continue;
      ASSERT_EQ(v.sky_mask(x, y), 0) << "at " << x << "," << y;
      worst = std::max(worst, std::abs(v.depth_m(x, y) - z) / z);
      ++checked;
    }
    if (PlaneDepth(cam, pose, 0, y) == std::numeric_limits<double>::infinity() && v.sky_mask(0, y))
      ++sky;
  }
  EXPECT_GT(checked, cam.width * cam.height / 3);
  EXPECT_GT(sky, 3);
  EXPECT_LE(worst, testing::kRenderDepthAnalyticRel) << "largest relative depth error";
  EXPECT_TRUE(std::isinf(v.depth_m(0, 0)));
}

TEST(HeightfieldRenderer, DistortedCameraDepthMatchesUnprojection) {
  TN_REQUIRE_EGL();
  auto r = HeightfieldRenderer::Create(Context());
  Plane plane;
  r->SetLayers({plane.Layer(5000)});
  PinholeCamera cam = PinholeCamera::FromFov(120, 90, 1.0);
  cam.distortion.k1 = -0.15;
  cam.distortion.k2 = 0.02;
  const Rigid3d pose = LookNorth(-0.6, 1.5);
  RenderOptions o;
  o.shadows = false;
  const RenderedView v = r->Render(cam, pose, o);
  int checked = 0, bad = 0;
  for (int y = 0; y < cam.height; y += 3) {
    for (int x = 0; x < cam.width; x += 3) {
      const double z = PlaneDepth(cam, pose, x, y);
      if (!(z < 100)) continue;
      // Depth is resampled by nearest neighbour from an undistorted canvas: allow the depth
      // change over 0.75 px around the pixel.
      const double zx = PlaneDepth(cam, pose, x + 0.75, y), zy = PlaneDepth(cam, pose, x, y + 0.75);
      const double tol = std::abs(zx - z) + std::abs(zy - z) + testing::kRenderDepthAnalyticRel * z;
      if (std::abs(v.depth_m(x, y) - z) > tol) ++bad;
      ++checked;
    }
  }
  EXPECT_GT(checked, 300);
  EXPECT_EQ(bad, 0) << "of " << checked << " pixels";
}

TEST(HeightfieldRenderer, LambertRadianceAndCastShadow) {
  TN_REQUIRE_EGL();
  auto r = HeightfieldRenderer::Create(Context());
  Plane plane;
  r->SetLayers({plane.Layer(200)});
  // A 1 m cube 4 m north of the camera's ground point; the sun in the east at 30 deg elevation,
  // so the cube's shadow falls to its west.
  MeshObject box = MakeBox({-0.5f, -0.5f, 0.f}, {0.5f, 0.5f, 1.f}, 0.9);
  box.world_from_object = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 6, 0));
  r->SetObjects({box});
  RenderOptions o;
  o.sun_direction_world = Eigen::Vector3d(std::cos(M_PI / 6), 0, std::sin(M_PI / 6));
  o.ambient = 0.1;
  o.sun_irradiance = 0.8;
  o.shadow_radius_m = 20;
  PinholeCamera cam = PinholeCamera::FromFov(200, 200, 1.2);
  // Looking straight down from 12 m above (0, 6): image x = east, image y = south.
  Eigen::Matrix3d rot;
  rot.col(0) = Eigen::Vector3d(1, 0, 0);
  rot.col(1) = Eigen::Vector3d(0, -1, 0);
  rot.col(2) = Eigen::Vector3d(0, 0, -1);
  const Rigid3d pose(rot, Eigen::Vector3d(0, 6, 12));
  const RenderedView v = r->Render(cam, pose, o);
  auto pixel_of = [&](double x, double y) {
    const Eigen::Vector2d p = cam.Project(pose.Inverse() * Eigen::Vector3d(x, y, 0));
    return Eigen::Vector2i(static_cast<int>(std::lround(p.x())),
                           static_cast<int>(std::lround(p.y())));
  };
  const double lit = 0.4 * (0.1 + 0.8 * std::sin(M_PI / 6));
  const double shadowed = 0.4 * 0.1;
  const Eigen::Vector2i east = pixel_of(2.5, 6), west = pixel_of(-1.2, 6);
  EXPECT_NEAR(v.radiance(east.x(), east.y()), lit, testing::kRenderRadianceAbs);
  EXPECT_NEAR(v.radiance(west.x(), west.y()), shadowed, testing::kRenderRadianceAbs);
  // The cube's top faces up: 0.9 * (0.1 + 0.8 * sin 30) seen at its centre, 11 m away.
  const Eigen::Vector2i top = pixel_of(0, 6);
  EXPECT_NEAR(v.radiance(top.x(), top.y()), 0.9 * (0.1 + 0.8 * 0.5), 1e-3);
  EXPECT_NEAR(v.depth_m(top.x(), top.y()), 11.0, 1e-4);
  // Without shadows the west side is lit.
  o.shadows = false;
  const RenderedView u = r->Render(cam, pose, o);
  EXPECT_NEAR(u.radiance(west.x(), west.y()), lit, testing::kRenderRadianceAbs);
}

// Aerial perspective on a plane of known albedo: every ground pixel equals
// L * exp(-d / V) + L_h * (1 - exp(-d / V)) with d the analytic range along its ray; a mesh's face
// is hazed the same way; the sky is unchanged; visibility 0 leaves the Lambert radiance.
TEST(HeightfieldRenderer, HazeFollowsRangeAlongTheRay) {
  TN_REQUIRE_EGL();
  auto r = HeightfieldRenderer::Create(Context());
  Plane plane;
  r->SetLayers({plane.Layer(2000)});
  RenderOptions o;
  o.shadows = false;
  o.sun_direction_world = Eigen::Vector3d(0.3, -0.4, 0.6);
  o.sun_irradiance = 0.9;
  o.ambient = 0.2;
  o.sky_radiance = 0.6;
  o.sky_horizon_gain = 0.25;
  const double lambert = 0.4 * (0.2 + 0.9 * o.sun_direction_world.normalized().z());
  const double horizon_sky = 0.6 * 1.25;
  // Wide, off-centre camera: pixels at the image edges have ranges well above their depth.
  PinholeCamera cam = PinholeCamera::FromFov(160, 100, 1.4);
  cam.cx = 70.2;
  const Rigid3d pose = LookNorth(-0.25, 1.6);
  const RenderedView clear = r->Render(cam, pose, o);
  o.haze_visibility_m = 40;
  const RenderedView hazy = r->Render(cam, pose, o);
  int checked = 0;
  double worst_clear = 0, worst_hazy = 0, min_f = 1;
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const double z = PlaneDepth(cam, pose, x, y);
      if (!(z < 1000)) {
        if (hazy.sky_mask(x, y)) {
          EXPECT_EQ(hazy.radiance(x, y), clear.radiance(x, y)) << "sky at " << x << "," << y;
        }
        continue;
      }
      ASSERT_EQ(hazy.sky_mask(x, y), 0) << "at " << x << "," << y;
      const double range = z * cam.Unproject({double(x), double(y)}).norm() /
                           cam.Unproject({double(x), double(y)}).z();
      const double f = std::exp(-range / 40.0);
      min_f = std::min(min_f, f);
      worst_clear = std::max(worst_clear, std::abs(clear.radiance(x, y) - lambert));
      worst_hazy = std::max(worst_hazy,
                            std::abs(hazy.radiance(x, y) - (lambert * f + horizon_sky * (1 - f))));
      ++checked;
    }
  }
  EXPECT_GT(checked, cam.width * cam.height / 3);
  EXPECT_LT(min_f, 0.2) << "the view must reach well into the haze";
  EXPECT_LE(worst_clear, testing::kRenderRadianceAbs) << "visibility 0: Lambert radiance";
  EXPECT_LE(worst_hazy, testing::kRenderRadianceAbs) << "hazed radiance vs the formula";

  // A mesh face: the top of a 1 m cube seen from 11 m straight above.
  MeshObject box = MakeBox({-0.5f, -0.5f, 0.f}, {0.5f, 0.5f, 1.f}, 0.9);
  box.world_from_object = Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(0, 6, 0));
  r->SetObjects({box});
  Eigen::Matrix3d down;
  down.col(0) = Eigen::Vector3d(1, 0, 0);
  down.col(1) = Eigen::Vector3d(0, -1, 0);
  down.col(2) = Eigen::Vector3d(0, 0, -1);
  const PinholeCamera top_cam = PinholeCamera::FromFov(101, 101, 0.8);
  const Rigid3d top_pose(down, Eigen::Vector3d(0, 6, 12));
  const RenderedView top = r->Render(top_cam, top_pose, o);
  const Eigen::Vector2d centre = top_cam.Project(top_pose.Inverse() * Eigen::Vector3d(0, 6, 1));
  const int cx = static_cast<int>(std::lround(centre.x())),
            cy = static_cast<int>(std::lround(centre.y()));
  EXPECT_NEAR(top.depth_m(cx, cy), 11.0, 1e-4);
  const double f_top = std::exp(-11.0 / 40.0);
  const double box_lambert = 0.9 * (0.2 + 0.9 * o.sun_direction_world.normalized().z());
  EXPECT_NEAR(top.radiance(cx, cy), box_lambert * f_top + horizon_sky * (1 - f_top),
              testing::kRenderRadianceAbs);

  o.haze_visibility_m = -1;
  EXPECT_THROW(r->Render(cam, pose, o), InvalidArgument);
  o.haze_visibility_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(r->Render(cam, pose, o), InvalidArgument);
}

TEST(SensorModel, VignettingGradientAndNoiseStatistics) {
  Image<float> flat(101, 81, 1, 0.5f);
  SensorOptions s;
  s.vignetting = 0.2;
  Image<uint8_t> a = ApplySensorModel(flat, s, 3);
  EXPECT_EQ(a(50, 40), static_cast<uint8_t>(std::lround(255 * 0.5)));
  EXPECT_EQ(a(0, 0), static_cast<uint8_t>(std::lround(255 * 0.5 * 0.8)));
  s.vignetting = 0;
  s.gradient_x = 0.1;
  a = ApplySensorModel(flat, s, 3);
  EXPECT_EQ(a(0, 10), static_cast<uint8_t>(std::lround(255 * 0.5 * 0.95)));
  EXPECT_EQ(a(100, 10), static_cast<uint8_t>(std::lround(255 * 0.5 * 1.05)));
  s.gradient_x = 0;
  s.noise_sigma_dn = 4;
  a = ApplySensorModel(flat, s, 7);
  const Image<uint8_t> b = ApplySensorModel(flat, s, 7), c = ApplySensorModel(flat, s, 8);
  double sum = 0, sum2 = 0;
  int differ = 0;
  for (int y = 0; y < 81; ++y) {
    for (int x = 0; x < 101; ++x) {
      const double d = a(x, y) - 127.5;
      sum += d;
      sum2 += d * d;
      ASSERT_EQ(a(x, y), b(x, y));
      differ += a(x, y) != c(x, y);
    }
  }
  const double n = 101 * 81;
  const double sigma = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_NEAR(sigma, std::sqrt(16 + 1.0 / 12), 0.25);  // Gaussian plus rounding
  EXPECT_GT(differ, n / 2);
  s.vignetting = 1.5;
  EXPECT_THROW(ApplySensorModel(flat, s, 1), InvalidArgument);
}

TEST(HeightfieldRenderer, RejectsBadInput) {
  TN_REQUIRE_EGL();
  auto r = HeightfieldRenderer::Create(Context());
  Image<float> tiny(1, 5, 1, 0.f);
  HeightfieldLayer l;
  l.height_m = tiny.view();
  EXPECT_THROW(r->SetLayers({l}), InvalidArgument);
  Image<float> nan(4, 4, 1, 0.f);
  nan(2, 1) = std::numeric_limits<float>::quiet_NaN();
  l.height_m = nan.view();
  try {
    r->SetLayers({l});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("height_m(2,1)"), std::string::npos) << e.what();
  }
  const PinholeCamera cam = PinholeCamera::FromFov(32, 32, 1.0);
  EXPECT_THROW(r->Render(cam, Rigid3d(), RenderOptions{}), InvalidArgument);  // nothing set
  Image<float> ok(4, 4, 1, 0.f);
  l.height_m = ok.view();
  r->SetLayers({l});
  RenderOptions bad;
  bad.near_m = 0;
  EXPECT_THROW(r->Render(cam, LookNorth(-0.2, 1), bad), InvalidArgument);
  PinholeCamera bad_cam = cam;
  bad_cam.fx = -1;
  EXPECT_THROW(r->Render(bad_cam, LookNorth(-0.2, 1), RenderOptions{}), InvalidArgument);
  // A framebuffer larger than the context can hold is a bad argument naming the size and the
  // limit, before any GL object is made (it was an untyped "incomplete framebuffer" error).
  const int too_wide = Context()->max_texture_size() + 1;
  const PinholeCamera wide = PinholeCamera::FromFov(too_wide, 8, 1.0);
  try {
    r->Render(wide, LookNorth(-0.2, 1), RenderOptions{});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(too_wide) + "x8"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("GL_MAX_TEXTURE_SIZE"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(r->Render(cam, LookNorth(-0.2, 1), RenderOptions{}));  // and it still renders
}

}  // namespace
}  // namespace terranav::render
