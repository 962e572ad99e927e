// Procedural terrain: determinism, the surface definition, crater and rock statistics
// (Golombek & Rapp 1997 coverage), GeoTIFF round trip, bad options; the planar terrain; the
// ground texture (rows from the alpha mask, the mirrored tiling at a ground resolution).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <utility>

#include "terranav/core/error.h"
#include "terranav/sim/terrain.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::sim {
namespace {

TerrainGenOptions Small(uint64_t seed) {
  TerrainGenOptions o;
  o.extent_m = 12;
  o.posting_m = 0.04;
  o.seed = seed;
  o.albedo_oversample = 2;
  return o;
}

bool SameBytes(const Terrain& a, const Terrain& b) {
  if (a.width() != b.width() || a.height() != b.height()) return false;
  for (int y = 0; y < a.height(); ++y) {
    for (int x = 0; x < a.width(); ++x) {
      if (std::memcmp(&a.height_m(x, y), &b.height_m(x, y), sizeof(float)) != 0) return false;
    }
  }
  for (int y = 0; y < a.albedo.height(); ++y) {
    for (int x = 0; x < a.albedo.width(); ++x) {
      if (a.albedo(x, y) != b.albedo(x, y)) return false;
    }
  }
  return true;
}

TEST(TerrainGenerator, SameSeedSameBytesAnyThreadCount) {
  TerrainGenOptions o = Small(3);
  o.threads = 1;
  const Terrain a = GenerateTerrain(o);
  o.threads = 2;
  const Terrain b = GenerateTerrain(o);
  EXPECT_TRUE(SameBytes(a, b));
  const Terrain c = GenerateTerrain(Small(4));
  EXPECT_FALSE(SameBytes(a, c));
  EXPECT_EQ(a.width(), 301);
  EXPECT_EQ(a.albedo.width(), 601);
  EXPECT_NEAR(a.HeightAt(0, 0), 0.0, 1e-6);  // the site origin is on the ground
}

TEST(TerrainGenerator, SurfaceIsTheTriangulatedGrid) {
  Terrain t;
  t.posting_m = 2;
  t.origin_x_m = 10;
  t.origin_y_m = 20;
  t.height_m = Image<float>(2, 2);
  t.height_m(0, 0) = 1;  // NW
  t.height_m(1, 0) = 2;  // NE
  t.height_m(0, 1) = 3;  // SW
  t.height_m(1, 1) = 5;  // SE
  EXPECT_DOUBLE_EQ(t.HeightAt(10, 20), 1);
  EXPECT_DOUBLE_EQ(t.HeightAt(12, 18), 5);
  EXPECT_DOUBLE_EQ(t.HeightAt(11, 19), 3);  // on the NW-SE diagonal: (1 + 5) / 2
  EXPECT_DOUBLE_EQ(t.HeightAt(11.5, 19.5), 1 + 0.75 * 1 + 0.25 * 3);  // north-east triangle
  EXPECT_DOUBLE_EQ(t.HeightAt(10.5, 18.5), 1 + 0.75 * 2 + 0.25 * 2);  // south-west triangle
  EXPECT_TRUE(std::isnan(t.HeightAt(9.9, 19)));
  // A ray straight down hits the surface at the height above.
  const double r =
      RayCastTerrain(t, Eigen::Vector3d(11.5, 19.5, 10), Eigen::Vector3d(0, 0, -1), 20);
  EXPECT_NEAR(10 - r, 2.5, 1e-9);
  EXPECT_TRUE(
      std::isinf(RayCastTerrain(t, Eigen::Vector3d(11, 19, 10), Eigen::Vector3d(0, 0, 1), 20)));
}

TEST(TerrainGenerator, CratersAreDepressionsWithRaisedRims) {
  TerrainGenOptions o = Small(1);
  o.relief_amplitude_m = 0;
  o.rock_k = 0;
  o.crater_sfd_a = 0;
  const Terrain flat = GenerateTerrain(o);
  o.crater_sfd_a = 0.05;
  o.crater_sfd_b = 2;
  TerrainGenStats stats;
  const Terrain cratered = GenerateTerrain(o, &stats);
  EXPECT_GT(stats.craters, 10);
  // Without relief, craters sum to zero volume far from a bias: below-datum bowls and
  // above-datum rims and ejecta both occur, the deepest bowl is deeper than the highest rim is
  // high.
  double lo = 0, hi = 0;
  for (int y = 0; y < flat.height(); ++y) {
    for (int x = 0; x < flat.width(); ++x) {
      const double d = cratered.height_m(x, y) - flat.height_m(x, y) -
                       (cratered.HeightAt(0, 0) - flat.HeightAt(0, 0));
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  EXPECT_LT(lo, -0.05);
  EXPECT_GT(hi, 0.01);
  EXPECT_GT(-lo, hi);
}

TEST(TerrainGenerator, RockCoverageFollowsGolombek) {
  // Rocks are the only relief: the area they cover is Golombek's F_k(D_min) = k exp(-q D_min),
  // less the buried rim (2.25 %), overlaps (about F^2 / 2) and discretisation.
  TerrainGenOptions o = Small(8);
  o.extent_m = 30;
  o.posting_m = 0.02;
  o.relief_amplitude_m = 0;
  o.crater_sfd_a = 0;
  o.rock_k = 0.15;
  o.rock_min_diameter_m = 0.1;
  o.albedo_oversample = 1;
  TerrainGenStats stats;
  const Terrain t = GenerateTerrain(o, &stats);
  long long covered = 0;
  for (int y = 0; y < t.height(); ++y) {
    for (int x = 0; x < t.width(); ++x) covered += t.height_m(x, y) > t.height_m(0, 0) + 1e-4f;
  }
  const double fraction =
      static_cast<double>(covered) / (static_cast<double>(t.width()) * t.height());
  const double q = 1.79 + 0.152 / o.rock_k;
  const double f = o.rock_k * (std::exp(-q * 0.1) - std::exp(-q * 2.0));
  const double expected = f * (1 - 0.15 * 0.15) * (1 - f / 2);
  EXPECT_NEAR(fraction, expected, 0.1 * expected) << stats.rocks << " rocks";
}

TEST(TerrainGenerator, RejectsBadOptions) {
  TerrainGenOptions o;
  o.posting_m = 0;
  EXPECT_THROW(GenerateTerrain(o), InvalidArgument);
  o = TerrainGenOptions{};
  o.extent_m = 1000;
  o.posting_m = 0.01;
  try {
    GenerateTerrain(o);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("posts per side"), std::string::npos) << e.what();
  }
  o = TerrainGenOptions{};
  o.rock_k = 0.9;
  EXPECT_THROW(GenerateTerrain(o), InvalidArgument);
}

TEST(PlaneTerrain, HeightsLieOnThePlane) {
  TerrainGenOptions o = Small(4);
  o.plane = true;
  o.plane_slope_rad = 40 * M_PI / 180;  // the steepest allowed: the largest float32 heights
  o.plane_uphill_azimuth_rad = 30 * M_PI / 180;
  const Terrain t = GenerateTerrain(o);
  ASSERT_EQ(t.width(), 301);
  const double g = std::tan(o.plane_slope_rad);
  const Eigen::Vector2d up(std::sin(o.plane_uphill_azimuth_rad),
                           std::cos(o.plane_uphill_azimuth_rad));
  auto plane = [&](double x, double y) { return g * up.dot(Eigen::Vector2d(x, y)); };
  double worst = 0;
  for (int r = 0; r < t.height(); ++r) {
    for (int c = 0; c < t.width(); ++c) {
      const double x = t.origin_x_m + c * t.posting_m, y = t.origin_y_m - r * t.posting_m;
      worst = std::max(worst, std::abs(t.height_m(c, r) - plane(x, y)));
    }
  }
  EXPECT_LE(worst, testing::kPlaneHeightM);
  // Between the posts too (the triangulated surface), and the normal is the plane's (a slope
  // from two heights, each within kPlaneHeightM, one posting apart).
  const double normal_tol = 2 * testing::kPlaneHeightM / t.posting_m;
  const Eigen::Vector3d n = Eigen::Vector3d(-g * up.x(), -g * up.y(), 1).normalized();
  for (double x : {-5.9, -2.013, 0.0, 0.37, 4.444}) {
    for (double y : {-5.5, -0.021, 0.0, 3.3}) {
      EXPECT_NEAR(t.HeightAt(x, y), plane(x, y), testing::kPlaneHeightM) << x << "," << y;
      EXPECT_LT((t.NormalAt(x, y) - n).norm(), normal_tol) << x << "," << y;
    }
  }
  EXPECT_EQ(t.HeightAt(0, 0), 0.0);
  EXPECT_FALSE(t.albedo.empty());  // the regolith albedo
  // Level by default: every post exactly 0, no relief, crater or rock.
  o.plane_slope_rad = 0;
  TerrainGenStats stats;
  stats.rocks = stats.craters = -1;
  const Terrain flat = GenerateTerrain(o, &stats);
  for (int r = 0; r < flat.height(); ++r) {
    for (int c = 0; c < flat.width(); ++c) ASSERT_EQ(flat.height_m(c, r), 0.0f) << c << "," << r;
  }
  EXPECT_EQ(stats.rocks, 0);
  EXPECT_EQ(stats.craters, 0);
}

TEST(PlaneTerrain, RejectsBadSlopes) {
  TerrainGenOptions o = Small(1);
  o.plane = true;
  for (double bad : {-0.1, 0.71, std::nan("")}) {
    o.plane_slope_rad = bad;
    try {
      GenerateTerrain(o);
      FAIL() << bad;
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("plane_slope_rad"), std::string::npos) << e.what();
    }
  }
  o.plane_slope_rad = 0.1;
  o.plane_uphill_azimuth_rad = INFINITY;
  EXPECT_THROW(GenerateTerrain(o), InvalidArgument);
}

// A 7x13 texture whose rows 0-3 are sky (transparent), row 10 has one sky pixel (a tree top):
// the ground is the longest run of opaque rows, 4-9.
struct TestTexture {
  Image<uint8_t> grey{7, 13}, alpha{7, 13, 1, 255};
  TestTexture() {
    for (int r = 0; r < 13; ++r) {
      for (int c = 0; c < 7; ++c) grey(c, r) = static_cast<uint8_t>(17 * r + c);
    }
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 7; ++c) alpha(c, r) = r == 3 ? 200 : 0;  // the horizon anti-aliased
    }
    alpha(5, 10) = 0;
  }
};

int Mirrored(int i, int n) {  // 0 1 .. n-1 n-1 .. 1 0 0 1 .. (written out, not the library's)
  const int m = i % (2 * n);
  return m < n ? m : 2 * n - 1 - m;
}

TEST(GroundTexture, RowsFromTheAlphaMask) {
  const TestTexture tex;
  EXPECT_EQ(GroundTextureRows(tex.grey, tex.alpha, {}), std::make_pair(4, 9));
  EXPECT_EQ(GroundTextureRows(tex.grey, {}, {}), std::make_pair(0, 12));  // no alpha: all rows
  GroundTextureOptions o;
  o.first_row = 11;
  o.last_row = 12;
  EXPECT_EQ(GroundTextureRows(tex.grey, tex.alpha, o), std::make_pair(11, 12));
}

TEST(GroundTexture, TiledAtTheGroundResolutionMirrored) {
  const TestTexture tex;
  Terrain t = GenerateTerrain(Small(1));  // 12 m, posts at 0.04 m
  GroundTextureOptions o;
  o.texel_m = 0.25;
  DrapeGroundTexture(t, tex.grey, tex.alpha, o);
  // 48 texels of 0.25 m between the first and the last post (the renderer's texel centres).
  ASSERT_EQ(t.albedo.width(), 49);
  ASSERT_EQ(t.albedo.height(), 49);
  for (int r = 0; r < t.albedo.height(); ++r) {
    for (int c = 0; c < t.albedo.width(); ++c) {
      ASSERT_EQ(t.albedo(c, r), tex.grey(Mirrored(c, 7), 4 + Mirrored(r, 6))) << c << "," << r;
    }
  }
  // A texel that does not divide the side: the nearest that does (12 / 37 m).
  o.texel_m = 0.33;
  DrapeGroundTexture(t, tex.grey, tex.alpha, o);
  EXPECT_EQ(t.albedo.width(), 37);
  // 0: the rows span the terrain, one copy (the former --texture behaviour).
  o.texel_m = 0;
  DrapeGroundTexture(t, tex.grey, tex.alpha, o);
  ASSERT_EQ(t.albedo.width(), 7);
  ASSERT_EQ(t.albedo.height(), 6);
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 7; ++c) EXPECT_EQ(t.albedo(c, r), tex.grey(c, 4 + r));
  }
}

TEST(GroundTexture, RejectsSkyRowsOutsideRowsAndTinyTexels) {
  const TestTexture tex;
  Terrain t = GenerateTerrain(Small(1));
  auto message = [&](const GroundTextureOptions& o, const Image<uint8_t>& alpha) {
    try {
      DrapeGroundTexture(t, tex.grey, alpha, o, "pano.png");
    } catch (const InvalidArgument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  GroundTextureOptions o;
  o.first_row = 2;  // sky
  o.last_row = 6;
  EXPECT_NE(message(o, tex.alpha).find("pano.png: rows 2:6: row 2 has transparent"),
            std::string::npos)
      << message(o, tex.alpha);
  o.first_row = 8;
  o.last_row = 10;  // row 10's sky pixel
  EXPECT_NE(message(o, tex.alpha).find("row 10"), std::string::npos) << message(o, tex.alpha);
  o.first_row = 5;
  o.last_row = 13;
  EXPECT_NE(message(o, tex.alpha).find("outside the image's 13 rows"), std::string::npos);
  o.first_row = 5;
  o.last_row = 4;
  EXPECT_NE(message(o, tex.alpha).find("first_row=5, last_row=4"), std::string::npos);
  o = GroundTextureOptions{};
  const Image<uint8_t> all_sky(7, 13, 1, 0);
  EXPECT_NE(message(o, all_sky).find("no row is opaque"), std::string::npos);
  o.texel_m = 1e-4;  // 120001 texels over 12 m
  EXPECT_NE(message(o, tex.alpha).find("more than 16383"), std::string::npos)
      << message(o, tex.alpha);
  o.texel_m = -1;
  EXPECT_NE(message(o, tex.alpha).find("texel_m=-1"), std::string::npos);
  o.texel_m = 0;
  const Image<uint8_t> wrong_size(6, 13, 1, 255);
  EXPECT_NE(message(o, wrong_size).find("not the image's size"), std::string::npos);
}

TEST(TerrainGeoTiff, RoundTripKeepsGridAndHeights) {
  const Terrain a = GenerateTerrain(Small(2));
  const std::string path = testing::TempDir() + "/t.tif";
  WriteTerrainGeoTiff(path, a);
  const Terrain b = ReadTerrainGeoTiff(path);
  ASSERT_EQ(b.width(), a.width());
  EXPECT_NEAR(b.origin_x_m, a.origin_x_m, 1e-9);
  EXPECT_NEAR(b.origin_y_m, a.origin_y_m, 1e-9);
  EXPECT_NEAR(b.posting_m, a.posting_m, 1e-12);
  EXPECT_NEAR(b.body_radius_m, 3389500, 1e-3);
  for (int y = 0; y < a.height(); y += 7) {
    for (int x = 0; x < a.width(); x += 7) ASSERT_EQ(a.height_m(x, y), b.height_m(x, y));
  }
  EXPECT_THROW(ReadTerrainGeoTiff(testing::TempDir() + "/missing.tif"), IoError);
}

}  // namespace
}  // namespace terranav::sim
