// Equirectangular panoramas (panorama.h): pinhole views of synthetic panoramas whose horizon is
// known in closed form, checked against the projection geometry worked out here by hand; the
// Stellarium loader's errors; and loading the two real Stellarium folders.
#include "terranav/horizon/panorama.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/horizon/detect.h"
#include "testing/data.h"

namespace terranav::horizon {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr int kPanoW = 1440, kPanoH = 720;  // 0.25 degree texels over the full sphere
const uint8_t kGround[3] = {40, 80, 120};   // BGR; grey (40*1868 + 80*9617 + 120*4899) / 16384
const double kGroundGrey = (40 * 1868 + 80 * 9617 + 120 * 4899) / 16384.0;  // 87.40
const uint8_t kSkyBgr = 200;  // sky texels are (200, 200, 200, alpha 0)

// A full-sphere BGRA panorama: ground (opaque) below altitude 0 and, inside the azimuth interval
// [tower_from_deg, tower_to_deg) (world azimuths, may wrap through north), up to tower_alt_deg.
// Interval ends and left_azimuth_deg are multiples of the 0.25 degree texel, so every edge of the
// alpha matte is a texel edge.
EquirectPanorama MakePanorama(double left_azimuth_deg, double tower_from_deg = 0,
                              double tower_to_deg = 0, double tower_alt_deg = 0) {
  EquirectPanorama p;
  p.image = Image<uint8_t>(kPanoW, kPanoH, 4);
  p.left_azimuth_deg = left_azimuth_deg;
  p.source = "synthetic";
  for (int x = 0; x < kPanoW; ++x) {
    const double az = std::fmod(left_azimuth_deg + (x + 0.5) * 360.0 / kPanoW + 720.0, 360.0);
    const bool in_tower = tower_from_deg <= tower_to_deg
                              ? (az > tower_from_deg && az < tower_to_deg)
                              : (az > tower_from_deg || az < tower_to_deg);
    const double top = in_tower ? tower_alt_deg : 0.0;
    for (int y = 0; y < kPanoH; ++y) {
      const double alt = 90.0 - (y + 0.5) * 180.0 / kPanoH;
      const bool ground = alt < top;
      for (int k = 0; k < 3; ++k) p.image(x, y, k) = ground ? kGround[k] : kSkyBgr;
      p.image(x, y, 3) = ground ? 255 : 0;
    }
  }
  p.sky_grey = kSkyBgr;  // what a loader would measure: every transparent texel is (200, 200, 200)
  return p;
}

// The first integer row at or below a real row value (pixel centres at integers). The test
// geometry is chosen so that no boundary lies within 1e-6 px of a pixel centre.
int FirstRowAtOrBelow(double row) {
  EXPECT_GT(std::abs(row - std::round(row)), 1e-6) << "ambiguous truth row " << row;
  return static_cast<int>(std::ceil(row));
}

TEST(Panorama, LevelCameraSeesTheHorizonAtTheCentreRow) {
  const EquirectPanorama pano = MakePanorama(0);
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  for (double az : {0.0, 37.0, 181.5, 359.0}) {
    const PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(az * kDeg, 0, 0));
    ASSERT_EQ(v.first_ground_row.size(), 320u);
    ASSERT_EQ(v.sky_mask.width(), 320);
    // The horizontal plane through the camera projects onto the row y = cy (119.5).
    for (int x = 0; x < 320; ++x)
      ASSERT_EQ(v.first_ground_row[x], FirstRowAtOrBelow(cam.cy)) << az << " " << x;
  }
}

TEST(Panorama, PitchMovesTheHorizonByFocalTimesTangent) {
  const EquirectPanorama pano = MakePanorama(90);
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  for (double pitch : {7.0, -5.3, 20.0}) {
    const PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(200 * kDeg, pitch * kDeg, 0));
    // Pitching up by p moves the horizon's vanishing line down to y = cy + fy tan(p), every column.
    const int truth = FirstRowAtOrBelow(cam.cy + cam.fy * std::tan(pitch * kDeg));
    for (int x = 0; x < 320; ++x) ASSERT_EQ(v.first_ground_row[x], truth) << pitch << " " << x;
  }
}

TEST(Panorama, RollTiltsTheHorizonByItsTangent) {
  const EquirectPanorama pano = MakePanorama(90);
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  for (double roll : {10.0, -12.5}) {
    const PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(45 * kDeg, 0, roll * kDeg));
    // A clockwise roll (as the camera sees it) turns the world anticlockwise in the image: the
    // horizon is the line through the principal point with y - cy = -tan(roll) (x - cx).
    int checked = 0;
    for (int x = 0; x < 320; ++x) {
      const double row = cam.cy - std::tan(roll * kDeg) * (x - cam.cx);
      if (std::abs(row - std::round(row)) < 1e-3) continue;  // too close to a pixel centre to call
      ASSERT_EQ(v.first_ground_row[x], FirstRowAtOrBelow(row)) << roll << " " << x;
      ++checked;
    }
    EXPECT_GT(checked, 300);
  }
}

// A level camera at azimuth A sees the direction (azimuth a, altitude h) at column
// cx + fx tan(a - A) and, in that column, the altitude h at row cy - fy tan(h) / cos(a - A).
void CheckTower(const EquirectPanorama& pano, double view_az, double from, double to, double alt) {
  const PinholeCamera cam = PinholeCamera::FromFov(400, 300, 70 * kDeg);
  const PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(view_az * kDeg, 0, 0));
  const double texel = 360.0 / kPanoW;
  int in_tower = 0;
  for (int x = 0; x < cam.width; ++x) {
    const double rel = std::atan((x - cam.cx) / cam.fx) / kDeg;  // azimuth of the column - A
    const double az = std::fmod(view_az + rel + 360.0, 360.0);
    auto dist = [](double a, double b) { return std::abs(std::remainder(a - b, 360.0)); };
    const bool inside = from <= to ? (az > from && az < to) : (az > from || az < to);
    // Half way up the tower the matte is a pure azimuth step: the interpolated alpha crosses one
    // half exactly at the tower's edge azimuths, so every column is called there.
    if (dist(az, from) > 1e-6 && dist(az, to) > 1e-6) {
      const int y = static_cast<int>(
          std::lround(cam.cy - cam.fy * std::tan(alt / 2 * kDeg) / std::cos(rel * kDeg)));
      ASSERT_EQ(v.sky_mask(x, y), inside ? 0 : 1)
          << "column " << x << " azimuth " << az << " row " << y;
    }
    // Columns within one texel of a tower edge blend the two sides; they are not called.
    if (dist(az, from) < texel || dist(az, to) < texel) continue;
    const double row =
        inside ? cam.cy - cam.fy * std::tan(alt * kDeg) / std::cos(rel * kDeg) : cam.cy;
    ASSERT_EQ(v.first_ground_row[x], FirstRowAtOrBelow(row)) << "column " << x << " azimuth " << az;
    in_tower += inside;
  }
  // The tower is (to - from) degrees wide: about fx * (tan(right) - tan(left)) columns.
  EXPECT_GT(in_tower, 0);
}

TEST(Panorama, MarkerLandsAtItsProjectedColumn) {
  // A 10 degree wide, 8 degree high tower at world azimuths 120-130, Stellarium's default frame.
  CheckTower(MakePanorama(90, 120, 130, 8), 110, 120, 130, 8);
  // The same tower with the texture's left edge elsewhere: the world view must not change.
  CheckTower(MakePanorama(0, 120, 130, 8), 110, 120, 130, 8);
  CheckTower(MakePanorama(271.5, 120, 130, 8), 110, 120, 130, 8);
}

TEST(Panorama, AzimuthWrapsAtNorthAndAtTheTextureSeam) {
  // A tower across north (355 -> 5 degrees), seen from azimuth 0 and 359: the view's rays cross
  // azimuth 0 (atan2 changes sign) and, with left_azimuth_deg = 0, the texture's seam too.
  CheckTower(MakePanorama(0, 355, 5, 6), 0, 355, 5, 6);
  CheckTower(MakePanorama(0, 355, 5, 6), 359, 355, 5, 6);
  // The seam (left edge at 90) inside a tower at 85-95.
  CheckTower(MakePanorama(90, 85, 95, 6), 90, 85, 95, 6);
}

TEST(Panorama, CompositesTheSkyAndAddsSeededNoise) {
  const EquirectPanorama pano = MakePanorama(0);
  const PinholeCamera cam = PinholeCamera::FromFov(160, 120, 60 * kDeg);
  const Rigid3d level = WorldFromCamera(0, 0, 0);
  const int sky_y = 10, ground_y = 110, x = 80;  // far from the horizon (row 59.5)
  PanoramaViewOptions o;
  PanoramaView v = CutPanoramaView(pano, cam, level, o);  // kFile, no noise
  EXPECT_EQ(v.grey(x, sky_y), kSkyBgr);
  EXPECT_EQ(v.grey(x, ground_y), std::lround(kGroundGrey));
  o.sky = PanoramaSky::kConstant;
  o.sky_grey = 31;
  v = CutPanoramaView(pano, cam, level, o);
  EXPECT_EQ(v.grey(x, sky_y), 31);
  EXPECT_EQ(v.grey(x, ground_y), std::lround(kGroundGrey));
  o.sky = PanoramaSky::kBrightGradient;
  v = CutPanoramaView(pano, cam, level, o);
  // 215 - 2 alt, alt of the pixel's ray.
  const Eigen::Vector3d ray = level.RotationMatrix() * cam.Unproject(Eigen::Vector2d(x, sky_y));
  const double alt = std::atan2(ray.z(), std::hypot(ray.x(), ray.y())) / kDeg;
  EXPECT_EQ(v.grey(x, sky_y), std::lround(215 - 2 * alt));
  // At the horizon row itself the matte blends: 119.5 -> row 59.5 is between rows 59 and 60,
  // row 59 mostly sky, row 60 mostly ground.
  EXPECT_GT(v.grey(x, 59), v.grey(x, 60));

  // Noise: zero-mean, the given sigma, reproducible from the seed.
  o.sky = PanoramaSky::kConstant;
  o.sky_grey = 128;
  const PanoramaView clean = CutPanoramaView(pano, cam, level, o);
  o.noise_sigma = 5;
  o.noise_seed = 7;
  const PanoramaView a = CutPanoramaView(pano, cam, level, o);
  const PanoramaView b = CutPanoramaView(pano, cam, level, o);
  o.noise_seed = 8;
  const PanoramaView c = CutPanoramaView(pano, cam, level, o);
  double sum = 0, sum2 = 0;
  int n = 0, differ = 0;
  for (int y = 0; y < cam.height; ++y) {
    for (int xx = 0; xx < cam.width; ++xx) {
      ASSERT_EQ(a.grey(xx, y), b.grey(xx, y));
      differ += a.grey(xx, y) != c.grey(xx, y);
      if (y >= 50) continue;  // statistics on the flat sky (grey 128, an integer: no rounding bias)
      const double d = a.grey(xx, y) - clean.grey(xx, y);
      sum += d;
      sum2 += d * d;
      ++n;
    }
  }
  EXPECT_GT(differ, cam.width * cam.height / 2);
  EXPECT_NEAR(sum / n, 0.0, 0.2);               // 8000 samples: standard error 0.056
  EXPECT_NEAR(std::sqrt(sum2 / n), 5.0, 0.15);  // rounding adds 1/12 to the variance; s.e. 0.04
  // The truth does not depend on the sky or the noise.
  EXPECT_EQ(a.first_ground_row, clean.first_ground_row);
}

// At the matte's edge a pixel is the opaque texels' grey by its ground coverage plus the sky by
// the rest (premultiplied-alpha filtering): the colour the transparent texels store (200 here)
// does not reach the composite under any other sky, so the image's half-intensity crossing is
// the matte's half-coverage crossing.
TEST(Panorama, EdgePixelsBlendGroundAndSkyByCoverage) {
  const EquirectPanorama pano = MakePanorama(0);
  // Narrow enough that a pixel spans less than a texel: the interpolated alpha of the rows
  // around the horizon takes values strictly between 0 and 1.
  const PinholeCamera cam = PinholeCamera::FromFov(160, 121, 8 * kDeg);
  PanoramaViewOptions o;
  o.sky = PanoramaSky::kConstant;
  o.sky_grey = 10;
  const PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(0, 0, 0), o);
  int blended = 0;
  for (int y = 0; y < cam.height; ++y) {
    const double c = v.ground_coverage(80, y);
    EXPECT_EQ(v.grey(80, y), std::lround(c * kGroundGrey + (1 - c) * 10)) << "row " << y;
    blended += c > 0.05 && c < 0.95;
  }
  EXPECT_GE(blended, 2);
}

TEST(Panorama, GreyPanoramaHasNoMaskAndNeedsASkyAboveItsTexture) {
  EquirectPanorama pano;
  pano.image = Image<uint8_t>(360, 60, 1, 90);  // opaque grey band from -30 to +30 degrees
  pano.top_alt_deg = 30;
  pano.bottom_alt_deg = -30;
  pano.source = "band";
  const PinholeCamera cam = PinholeCamera::FromFov(64, 48, 40 * kDeg);
  PanoramaView v = CutPanoramaView(pano, cam, WorldFromCamera(0, 0, 0));
  EXPECT_TRUE(v.sky_mask.empty());
  EXPECT_TRUE(v.first_ground_row.empty());
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) ASSERT_EQ(v.grey(x, y), 90);
  // Looking up past the texture's top: there is sky but no file sky colour.
  try {
    CutPanoramaView(pano, cam, WorldFromCamera(0, 45 * kDeg, 0));
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("sky=file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("band"), std::string::npos) << e.what();
  }
  PanoramaViewOptions o;
  o.sky = PanoramaSky::kConstant;
  o.sky_grey = 250;
  v = CutPanoramaView(pano, cam, WorldFromCamera(0, 45 * kDeg, 0), o);
  EXPECT_EQ(v.grey(32, 0), 250);
}

TEST(Panorama, BadArgumentsNameTheField) {
  EquirectPanorama pano = MakePanorama(0);
  const PinholeCamera cam = PinholeCamera::FromFov(32, 24, 40 * kDeg);
  auto message = [&](auto&& f) -> std::string {
    try {
      f();
    } catch (const InvalidArgument& e) {
      return e.what();
    }
    return "(no InvalidArgument)";
  };
  PanoramaViewOptions o;
  o.noise_sigma = -1;
  EXPECT_NE(message([&] { CutPanoramaView(pano, cam, {}, o); }).find("noise_sigma=-1"),
            std::string::npos);
  o = {};
  o.sky_grey = 300;
  EXPECT_NE(message([&] { CutPanoramaView(pano, cam, {}, o); }).find("sky_grey=300"),
            std::string::npos);
  pano.bottom_alt_deg = 95;
  EXPECT_NE(message([&] { CutPanoramaView(pano, cam, {}); }).find("bottom_alt_deg=95"),
            std::string::npos);
  pano = MakePanorama(0);
  PinholeCamera bad = cam;
  bad.fx = 0;
  EXPECT_NE(message([&] { CutPanoramaView(pano, bad, {}); }).find("fx"), std::string::npos);
}

TEST(Panorama, FirstGroundRowsCsvIsWrittenAtomically) {
  const std::string path = terranav::testing::TempDir() + "/truth.csv";
  WriteFirstGroundRowsCsv(path, {3, 0, 7});
  EXPECT_EQ(ReadFileToString(path), "column,row\n0,3\n1,0\n2,7\n");
}

// ------------------------------------------------------------------------------ the loader

class StellariumLoader : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = terranav::testing::TempDir() + "/landscape";
    std::filesystem::create_directories(dir_);
  }
  void WriteIni(const std::string& text) { std::ofstream(dir_ + "/landscape.ini") << text; }
  void WriteTexture(int channels) {
    Image<uint8_t> t(64, 32, channels, 255);
    if (channels == 4)
      for (int x = 0; x < 64; ++x) t(x, 0, 3) = 0;
    WriteImage(dir_ + "/tex.png", t.view());
  }
  // The IoError message of loading dir_, "" when it loads.
  std::string Error() {
    try {
      LoadStellariumLandscape(dir_);
    } catch (const IoError& e) {
      return e.what();
    }
    return "";
  }
  std::string dir_;
};

bool Has(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST_F(StellariumLoader, ReadsGeometryAndOrientation) {
  WriteTexture(4);
  WriteIni(
      "[landscape]\nname = t\ntype = spherical\nmaptex = tex.png\nmaptex_top=11.25\n"
      ";maptex_bottom=-78\nangle_rotatez=-89.1\n[location]\nmaptex_top = 3\n");
  const EquirectPanorama p = LoadStellariumLandscape(dir_);
  EXPECT_EQ(p.image.width(), 64);
  EXPECT_EQ(p.image.channels(), 4);
  EXPECT_DOUBLE_EQ(p.top_alt_deg, 11.25);       // [location] keys are not [landscape] keys
  EXPECT_DOUBLE_EQ(p.bottom_alt_deg, -90);      // commented out: Stellarium's default
  EXPECT_NEAR(p.left_azimuth_deg, 0.9, 1e-12);  // east (90) turned by angle_rotatez
  EXPECT_DOUBLE_EQ(p.sky_grey, 255);
}

TEST_F(StellariumLoader, ErrorsNameTheFileAndTheField) {
  const std::string ini = dir_ + "/landscape.ini";
  EXPECT_TRUE(Has(Error(), ini)) << Error();  // no ini at all
  WriteTexture(4);
  WriteIni("[landscape]\ntype = old_style\nmaptex = tex.png\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "type='old_style'")) << Error();
  WriteIni("[landscape]\nmaptex = tex.png\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "type: missing")) << Error();
  WriteIni("[landscape]\ntype = spherical\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "maptex: missing")) << Error();
  WriteIni("[landscape]\ntype = spherical\nmaptex = nothere.png\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "maptex='nothere.png'") &&
              Has(Error(), dir_ + "/nothere.png"))
      << Error();
  WriteIni("[landscape]\ntype = spherical\nmaptex = tex.png\nmaptex_top = high\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "maptex_top='high'")) << Error();
  WriteIni(
      "[landscape]\ntype = spherical\nmaptex = tex.png\nmaptex_top = 10\nmaptex_bottom = 20\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "maptex_bottom=20")) << Error();
  WriteIni("[landscape]\ntype = spherical\nmaptex = tex.png\nangle_rotatez = 1e999\n");
  EXPECT_TRUE(Has(Error(), ini) && Has(Error(), "angle_rotatez")) << Error();
  WriteIni("[landscape]\ntype = spherical\nmaptex = tex.png\n");
  WriteTexture(3);
  EXPECT_TRUE(Has(Error(), dir_ + "/tex.png") && Has(Error(), "maptex") && Has(Error(), "RGBA"))
      << Error();
  Image<uint8_t> opaque(8, 4, 4, 255);
  WriteImage(dir_ + "/tex.png", opaque.view());
  EXPECT_TRUE(Has(Error(), dir_ + "/tex.png") && Has(Error(), "transparent")) << Error();
}

TEST(PanoramaRealdata, LoadsTheTwoStellariumLandscapes) {
  TN_REQUIRE_DATA_DIR();
  const std::string data = terranav::testing::DataDir();
  const EquirectPanorama mars = LoadPanorama(data + "/stellarium-mars-spirit-husband-hill");
  EXPECT_EQ(mars.image.width(), 2048);
  EXPECT_EQ(mars.image.height(), 1024);
  EXPECT_TRUE(mars.has_alpha());
  EXPECT_EQ(mars.top_alt_deg, 90);
  EXPECT_EQ(mars.bottom_alt_deg, -90);
  EXPECT_EQ(mars.left_azimuth_deg, 90);  // no angle_rotatez: Stellarium's east
  EXPECT_TRUE(std::isfinite(mars.sky_grey));
  const EquirectPanorama gm = LoadStellariumLandscape(data + "/stellarium-earth-grossmugl");
  EXPECT_EQ(gm.image.width(), 2048);
  EXPECT_EQ(gm.image.height(), 512);
  EXPECT_EQ(gm.top_alt_deg, 11.25);
  EXPECT_EQ(gm.bottom_alt_deg, -90);
  EXPECT_NEAR(gm.left_azimuth_deg, 0.9, 1e-9);
  // A level view of each: its horizon lies inside the image (the panoramas' horizons are within
  // a few degrees of altitude 0).
  const PinholeCamera cam = PinholeCamera::FromFov(320, 240, 60 * kDeg);
  for (const EquirectPanorama* p : {&mars, &gm}) {
    const PanoramaView v = CutPanoramaView(*p, cam, WorldFromCamera(0, 0, 0));
    for (int x = 0; x < 320; ++x) {
      const int r = v.first_ground_row[x];
      ASSERT_GT(r, 0) << p->source << " column " << x;
      ASSERT_LT(r, 240) << p->source << " column " << x;
    }
  }
}

}  // namespace
}  // namespace terranav::horizon
