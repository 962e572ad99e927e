// Procedural terrain: determinism, the surface definition, crater and rock statistics
// (Golombek & Rapp 1997 coverage), GeoTIFF round trip, bad options.
#include <gtest/gtest.h>

#include <cmath>

#include "terranav/core/error.h"
#include "terranav/sim/terrain.h"
#include "testing/data.h"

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
