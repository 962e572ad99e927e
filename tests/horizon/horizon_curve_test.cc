// The shared horizon curve (horizon_curve.h): its row convention (pixel-centre rows) and
// sentinels, conversions, sky masks, the horizon CSV, and a rendered and a detected curve of the
// same synthetic image agreeing in that convention.
#include "terranav/horizon/horizon_curve.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "terranav/horizon/detect.h"
#include "terranav/horizon/render.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(HorizonCurve, EdgeAndCentreRowsRoundTripAndKeepTheSentinels) {
  // Pixel v covers [v, v + 1) in edge rows and [v - 0.5, v + 0.5) in centre rows.
  EXPECT_EQ(CentreRowFromEdgeRow(0.0f), -0.5f);   // the top edge of the image
  EXPECT_EQ(CentreRowFromEdgeRow(12.5f), 12.0f);  // the middle of pixel 12
  EXPECT_EQ(EdgeRowFromCentreRow(-0.5f), 0.0f);
  for (float b : {0.25f, 3.0f, 41.75f, 239.5f})
    EXPECT_EQ(EdgeRowFromCentreRow(CentreRowFromEdgeRow(b)), b);
  EXPECT_EQ(CentreRowFromEdgeRow(HorizonCurve::kNoSky), HorizonCurve::kNoSky);
  EXPECT_EQ(CentreRowFromEdgeRow(HorizonCurve::kNoGround), HorizonCurve::kNoGround);
  EXPECT_EQ(EdgeRowFromCentreRow(HorizonCurve::kNoSky), HorizonCurve::kNoSky);
  EXPECT_EQ(EdgeRowFromCentreRow(HorizonCurve::kNoGround), HorizonCurve::kNoGround);

  HorizonCurve c;
  c.width = 5;
  c.height = 10;
  c.row_px = {HorizonCurve::kNoSky, -0.5f, 3.0f, 3.01f, HorizonCurve::kNoGround};
  EXPECT_FALSE(c.HasSky(0));
  EXPECT_TRUE(c.HasGround(0));
  EXPECT_TRUE(c.HasBoundary(1));
  EXPECT_FALSE(c.HasGround(4));
  EXPECT_FALSE(c.HasBoundary(4));
  // v < row is sky: a boundary on a pixel centre leaves that pixel ground.
  EXPECT_EQ(c.FirstGroundRow(0), 0);
  EXPECT_EQ(c.FirstGroundRow(1), 0);
  EXPECT_EQ(c.FirstGroundRow(2), 3);
  EXPECT_EQ(c.FirstGroundRow(3), 4);
  EXPECT_EQ(c.FirstGroundRow(4), 10);
  const Image<uint8_t> mask = SkyMaskFromCurve(c);
  for (int u = 0; u < 5; ++u) {
    for (int v = 0; v < 10; ++v)
      EXPECT_EQ(mask(u, v), v < c.FirstGroundRow(u) ? 255 : 0) << u << "," << v;
  }
}

TEST(HorizonCurve, FirstGroundRowsMaskAndCurveRoundTrip) {
  std::mt19937 rng(4);
  const int w = 97, h = 31;
  std::uniform_int_distribution<int> row(0, h);
  std::vector<int> first(w);
  for (int& v : first) v = row(rng);
  first[0] = 0;
  first[1] = h;
  const HorizonCurve c = HorizonCurveFromFirstGroundRows(first, h);
  EXPECT_EQ(c.row_px[0], HorizonCurve::kNoSky);
  EXPECT_EQ(c.row_px[1], HorizonCurve::kNoGround);
  const Image<uint8_t> mask = SkyMaskFromCurve(c);
  for (int u = 0; u < w; ++u) {
    EXPECT_EQ(c.FirstGroundRow(u), first[u]) << u;
    if (first[u] > 0 && first[u] < h) {
      EXPECT_EQ(c.row_px[u], first[u] - 0.5f) << u;
    }
    for (int v = 0; v < h; ++v) ASSERT_EQ(mask(u, v) != 0, v < first[u]) << u << "," << v;
  }
  EXPECT_THROW(HorizonCurveFromFirstGroundRows({h + 1}, h), InvalidArgument);
}

TEST(HorizonCurve, CsvRoundTripWithSentinelsAnglesAndPoses) {
  const PinholeCamera cam = PinholeCamera::FromFov(6, 8, 50 * kDeg);
  HorizonCurve a;
  a.width = 6;
  a.height = 8;
  a.row_px = {HorizonCurve::kNoSky, -0.5f, 2.125f, 3.5f, 7.5f, HorizonCurve::kNoGround};
  a.confidence = {0, 0.5f, 1, 0.25f, 0.75f, 0};
  SetCurveAngles(a, cam, WorldFromCamera(200 * kDeg, 3 * kDeg, -2 * kDeg));
  HorizonCurve b = a;  // a second pose: no confidence, no angles
  b.confidence.clear();
  b.azimuth_rad.clear();
  b.elevation_rad.clear();
  b.row_px[2] = 5.0f;
  const std::string path = testing::TempDir() + "/curves.csv";
  WriteHorizonCurveCsv(path, {a, b});
  const std::vector<HorizonCurve> back = ReadHorizonCurveCsv(path, 8);
  ASSERT_EQ(back.size(), 2u);
  for (size_t k = 0; k < 2; ++k) {
    const HorizonCurve& want = k == 0 ? a : b;
    const HorizonCurve& got = back[k];
    EXPECT_EQ(got.width, 6);
    EXPECT_EQ(got.height, 8);
    ASSERT_EQ(got.row_px.size(), 6u);
    for (size_t u = 0; u < 6; ++u) {
      if (!want.HasBoundary(u)) {
        EXPECT_EQ(got.row_px[u], want.row_px[u]) << k << "," << u;  // the same sentinel
      } else {
        EXPECT_NEAR(got.row_px[u], want.row_px[u], 0.0005) << k << "," << u;
      }
    }
    EXPECT_EQ(got.confidence.empty(), want.confidence.empty());
    EXPECT_EQ(got.HasAngles(), want.HasAngles());
  }
  for (size_t u = 0; u < 6; ++u) {
    EXPECT_NEAR(back[0].confidence[u], a.confidence[u], 0.0005);
    if (!a.HasBoundary(u)) {
      EXPECT_TRUE(std::isnan(back[0].azimuth_rad[u])) << u;
      continue;
    }
    EXPECT_NEAR(back[0].azimuth_rad[u], a.azimuth_rad[u], 1e-6) << u;
    EXPECT_NEAR(back[0].elevation_rad[u], a.elevation_rad[u], 1e-6) << u;
  }
  EXPECT_THROW(ReadHorizonCurveCsv(testing::TempDir() + "/no-such.csv", 8), IoError);
}

// Rolling hills on a 10 m grid (2.56 km square), as the CLI's selftest uses.
std::shared_ptr<terrain::TilePyramid> Hills() {
  const int n = 257;
  const double spacing = 10.0;
  Image<float> heights(n, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = (i - n / 2) * spacing, y = (n / 2 - j) * spacing;
      heights(i, j) = static_cast<float>(60 * std::sin(x / 300.0) * std::cos(y / 410.0) +
                                         0.02 * std::hypot(x, y));
    }
  }
  return terrain::TilePyramid::FromImage(heights, spacing, -(n / 2) * spacing, (n / 2) * spacing,
                                         64);
}

TEST(HorizonCurve, RenderedAndDetectedCurvesOfOneImageAgree) {
  // The image is made from the rendered curve: each pixel's sky share is the part of its extent
  // [v - 0.5, v + 0.5) above row_px, a bright sky over a textured ground. The detector, which
  // works in edge rows internally, must return the same rows: a half-pixel slip in either
  // conversion would show as a mean offset of 0.5 px.
  HorizonRenderOptions o;
  o.azimuth_step_rad = 0.1 * M_PI / 180.0;
  auto renderer = HorizonRenderer::Create(Hills(), o, Backend::kCpu);
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  int checked_views = 0;
  for (const double heading_deg : {30.0, 160.0, 250.0}) {
    CameraPose pose;
    pose.position = {15, -20, 1.5};
    pose.heading_rad = heading_deg * kDeg;
    pose.pitch_rad = 1 * kDeg;
    const HorizonCurve rendered = renderer->CameraCurve(cam, pose);
    ASSERT_EQ(rendered.width, 320);
    ASSERT_TRUE(rendered.HasAngles());

    Image<uint8_t> img(cam.width, cam.height);
    std::mt19937 rng(11 + checked_views);
    std::normal_distribution<double> noise(0, 2.0);
    std::uniform_int_distribution<int> texture(40, 120);
    for (int u = 0; u < cam.width; ++u) {
      const double b = rendered.row_px[static_cast<size_t>(u)];
      for (int v = 0; v < cam.height; ++v) {
        const double sky = std::clamp(b - (v - 0.5), 0.0, 1.0);
        const double value = sky * (170 + 0.3 * v + noise(rng)) + (1 - sky) * texture(rng);
        img(u, v) = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
      }
    }
    auto detector = HorizonDetector::Create({}, Backend::kCpu);
    const HorizonDetectionResult r = detector->Detect(img.view());
    ASSERT_TRUE(r.success) << HorizonTerminationName(r.termination);
    ASSERT_EQ(r.curve.width, rendered.width);
    ASSERT_EQ(r.curve.height, rendered.height);

    double sum = 0, sum_abs = 0;
    int n = 0, within = 0;
    for (size_t u = 1; u + 1 < rendered.row_px.size(); ++u) {
      const float b = rendered.row_px[u];
      // Columns with a boundary well inside the image and no occlusion step beside them.
      if (!rendered.HasBoundary(u) || b < 8 || b > cam.height - 8) continue;
      if (std::abs(rendered.row_px[u - 1] - b) > 2 || std::abs(rendered.row_px[u + 1] - b) > 2)
        continue;
      ASSERT_TRUE(r.curve.HasBoundary(u)) << "column " << u;
      const double d = r.curve.row_px[u] - b;
      sum += d;
      sum_abs += std::abs(d);
      within += std::abs(d) <= 1.0;
      ++n;
    }
    ASSERT_GT(n, 200) << "heading " << heading_deg;
    std::printf(
        "[ curve ] heading %.0f: %d columns, mean detected - rendered %+.3f px, mean |d| %.3f px, "
        "%.1f %% within 1 px\n",
        heading_deg, n, sum / n, sum_abs / n, 100.0 * within / n);
    EXPECT_LT(std::abs(sum / n), testing::kHorizonConventionBiasPx) << "heading " << heading_deg;
    EXPECT_GE(within, 0.95 * n) << "heading " << heading_deg;
    ++checked_views;
  }
  EXPECT_EQ(checked_views, 3);
}

}  // namespace
}  // namespace terranav::horizon
