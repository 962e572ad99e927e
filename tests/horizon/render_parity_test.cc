// Parity: the fast CPU march (bit-exact) and Vulkan horizon ray casting
// (shaders/horizon/render_raycast.comp) against the plain CPU reference, from one harness, on the
// same multi-level pyramid: elevation within kHorizonParityRad, distances
// equal where both pick the same sample, over observers, curvature on and off, awkward azimuth
// counts, a VulkanTuning sweep, an atlas budget that forces eviction and batch splitting, and
// zero validation errors (VulkanTest).
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "terrain/synthetic_dem.h"
#include "terranav/core/error.h"
#include "terranav/horizon/render.h"
#include "testing/data.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::horizon {
namespace {

using testing::CentredGrid;
using testing::PostGrid;

double Hills(double x, double y) {
  return 25 * std::sin(x / 83.0 + 0.4) * std::cos(y / 57.0) + 12 * std::sin((x - 2 * y) / 41.0) +
         60 * std::exp(-((x + 700) * (x + 700) + (y - 900) * (y - 900)) / 90000.0);
}

std::shared_ptr<terrain::TilePyramid> HillsPyramid() {
  static std::shared_ptr<terrain::TilePyramid> pyr;
  if (pyr) return pyr;
  const std::string dir = testing::TempDir();
  PostGrid gf = CentredGrid(300, 2), gc = CentredGrid(2000, 16);
  Image<float> hf = testing::SampleHeights(gf, Hills);
  for (int j = 40; j < 60; ++j)
    for (int i = 200; i < 230; ++i) hf(i, j) = std::nanf("");
  testing::WriteDemTiff(dir + "/fine.tif", gf, hf, 32610, 560000, 5120000);
  testing::WriteDemTiff(dir + "/coarse.tif", gc, testing::SampleHeights(gc, Hills), 32610, 560000,
                        5120000);
  terrain::TilePyramidBuildOptions o;
  o.dem_paths = {dir + "/fine.tif", dir + "/coarse.tif"};
  o.has_origin = true;
  o.origin_e = 560000;
  o.origin_n = 5120000;
  o.tile_size = 32;
  terrain::BuildTilePyramid(o, dir + "/pyr");
  pyr = terrain::TilePyramid::Open(dir + "/pyr");
  return pyr;
}

struct ParityStats {
  int compared = 0, distance_mismatch = 0;
  double max_diff_rad = 0;
  size_t worst = 0;
  std::string detail;
};

ParityStats CompareProfiles(const std::vector<HorizonProfile>& ref,
                            const std::vector<HorizonProfile>& gpu) {
  ParityStats s;
  for (size_t o = 0; o < ref.size(); ++o) {
    EXPECT_EQ(ref[o].size(), gpu[o].size());
    for (size_t k = 0; k < ref[o].size(); ++k) {
      const float a = ref[o].elevation_rad[k], b = gpu[o].elevation_rad[k];
      if (std::isnan(a) || std::isnan(b)) {
        EXPECT_EQ(std::isnan(a), std::isnan(b)) << "observer " << o << " azimuth " << k;
        continue;
      }
      ++s.compared;
      const double d = std::abs(double(a) - b);
      if (d > s.max_diff_rad) {
        s.max_diff_rad = d;
        s.worst = k;
        s.detail = "observer " + std::to_string(o) + ": " + std::to_string(a) + " at " +
                   std::to_string(ref[o].distance_m[k]) + " m vs " + std::to_string(b) + " at " +
                   std::to_string(gpu[o].distance_m[k]) + " m";
      }
      if (std::abs(ref[o].distance_m[k] - gpu[o].distance_m[k]) > 1e-3 * (1 + ref[o].distance_m[k]))
        ++s.distance_mismatch;
    }
  }
  return s;
}

class HorizonRenderParity : public testing::VulkanTest {};

// The parity harness of horizon rendering: on one case (pyramid, observers, options) it runs the
// plain reference march (ref::), the fast CPU march (fast::, bit-exact: kHorizonFastExact) and,
// with a context, the Vulkan march over every tuning (kHorizonParityRad, distances within
// kHorizonParityDistanceMismatchFraction), and compares each with the reference.
void RenderParity(const std::shared_ptr<terrain::TilePyramid>& pyr,
                  const std::vector<Observer>& obs, const HorizonRenderOptions& o,
                  const std::shared_ptr<gpu::Context>& ctx, std::span<const VulkanTuning> tunings,
                  const std::string& what) {
  auto ref = HorizonRenderer::Create(pyr, o, Backend::kCpuReference);
  ASSERT_EQ(ref->backend(), Backend::kCpuReference);
  const std::vector<HorizonProfile> expected = ref->Profiles(obs);
  {
    auto fast = HorizonRenderer::Create(pyr, o, Backend::kCpu);
    const std::vector<HorizonProfile> actual = fast->Profiles(obs);
    ASSERT_EQ(actual.size(), expected.size());
    for (size_t i = 0; i < obs.size(); ++i) {
      ASSERT_EQ(actual[i].size(), expected[i].size());
      for (size_t k = 0; k < expected[i].size(); ++k) {
        const auto same = [](float a, float b) {
          return a == b || (std::isnan(a) && std::isnan(b));
        };
        ASSERT_TRUE(std::abs(double(expected[i].elevation_rad[k]) - actual[i].elevation_rad[k]) <=
                        testing::kHorizonFastExact ||
                    same(expected[i].elevation_rad[k], actual[i].elevation_rad[k]))
            << what << ": fast:: observer " << i << " azimuth " << k << ": "
            << expected[i].elevation_rad[k] << " vs " << actual[i].elevation_rad[k];
        ASSERT_TRUE(same(expected[i].distance_m[k], actual[i].distance_m[k]))
            << what << ": fast:: observer " << i << " azimuth " << k << ": "
            << expected[i].distance_m[k] << " m vs " << actual[i].distance_m[k] << " m";
      }
    }
  }
  if (!ctx) return;
  for (const VulkanTuning& t : tunings) {
    auto vk = HorizonRenderer::Create(pyr, o, Backend::kVulkan, ctx, t);
    ASSERT_EQ(vk->backend(), Backend::kVulkan);
    const std::vector<HorizonProfile> actual = vk->Profiles(obs);
    const ParityStats s = CompareProfiles(expected, actual);
    EXPECT_GT(s.compared, 100);
    EXPECT_LE(s.max_diff_rad, testing::kHorizonParityRad)
        << what << " tuning " << t.local_x << "x" << t.local_y << ": worst azimuth " << s.worst
        << ", " << s.detail;
    EXPECT_LE(s.distance_mismatch, testing::kHorizonParityDistanceMismatchFraction * s.compared);
  }
}

TEST_F(HorizonRenderParity, RaycastMatchesCpuReference) {
  auto pyr = HillsPyramid();
  const std::vector<Observer> obs = {{0, 0, 1.5},
                                     {-211.3, 150.7, 2.0},
                                     {250.5, -270.1, 0.0},
                                     {-1500, 1100, 10.0},
                                     {117, 214, 1.5}};
  const VulkanTuning tunings[] = {{16, 8}, {64, 1}, {7, 3}};
  for (double radius : {0.0, kMarsRadiusM}) {
    for (double step : {1.7, 0.9}) {
      HorizonRenderOptions o;
      o.body_radius_m = radius;
      o.azimuth_step_rad = step * M_PI / 180.0;
      o.max_range_m = 2500;
      o.lod_error_rad = 0.5 * M_PI / 180.0;  // several bands
      ASSERT_NO_FATAL_FAILURE(
          RenderParity(pyr, obs, o, ctx_, tunings,
                       "R " + std::to_string(radius) + " step " + std::to_string(step)));
    }
  }
}

TEST_F(HorizonRenderParity, SmallAtlasEvictsAndSplitsBatches) {
  auto pyr = HillsPyramid();
  HorizonRenderOptions o;
  o.body_radius_m = 0;
  o.azimuth_step_rad = 3 * M_PI / 180.0;
  o.max_range_m = 600;
  const size_t slot = (33 * 33 + 32 * 32 + 16 * 16 + 8 * 8 + 4 * 4 + 2 * 2 + 1) * sizeof(float);
  o.gpu_tile_budget_bytes = 230 * slot;  // one observer needs about 220 tiles here, all four more
  const std::vector<Observer> obs = {
      {-250, -250, 1.5}, {250, 250, 1.5}, {-250, 250, 1.5}, {250, -250, 1.5}};
  auto ref = HorizonRenderer::Create(pyr, o, Backend::kCpuReference);
  auto vk = HorizonRenderer::Create(pyr, o, Backend::kVulkan, ctx_);
  const std::vector<HorizonProfile> expected = ref->Profiles(obs);
  for (int round = 0; round < 2; ++round) {
    const ParityStats s = CompareProfiles(expected, vk->Profiles(obs));
    EXPECT_LE(s.max_diff_rad, testing::kHorizonParityRad) << "round " << round;
  }
  // A budget below one slot is refused; one too small for a single observer's tiles too.
  o.gpu_tile_budget_bytes = slot - 1;
  EXPECT_THROW(HorizonRenderer::Create(pyr, o, Backend::kVulkan, ctx_), InvalidArgument);
  o.gpu_tile_budget_bytes = 2 * slot;
  auto tiny = HorizonRenderer::Create(pyr, o, Backend::kVulkan, ctx_);
  EXPECT_THROW(tiny->Profile(obs[0]), InvalidArgument);
}

TEST_F(HorizonRenderParity, CameraCurvesMatchCpu) {
  auto pyr = HillsPyramid();
  HorizonRenderOptions o;
  o.max_range_m = 2500;
  auto cpu = HorizonRenderer::Create(pyr, o, Backend::kCpu);
  auto vk = HorizonRenderer::Create(pyr, o, Backend::kVulkan, ctx_);
  PinholeCamera cam = PinholeCamera::FromFov(139, 104, 1.2);
  std::vector<CameraPose> poses;
  for (int k = 0; k < 3; ++k) {
    CameraPose p;
    p.position = {-100.0 + 60 * k, 40.0 * k, 1.5};
    p.heading_rad = 0.7 * k;
    p.pitch_rad = 0.05 * k;
    p.roll_rad = -0.03 * k;
    poses.push_back(p);
  }
  const auto a = cpu->CameraCurves(cam, poses);
  const auto b = vk->CameraCurves(cam, poses);
  for (size_t k = 0; k < poses.size(); ++k) {
    for (int u = 0; u < cam.width; ++u) {
      // kHorizonParityRad in angle is well below 0.01 px at this focal length; a sentinel
      // (horizon_curve.h) must be the same sentinel.
      const float ra = a[k].row_px[u], rb = b[k].row_px[u];
      if (!a[k].HasBoundary(u) || !b[k].HasBoundary(u)) {
        EXPECT_EQ(ra, rb) << "pose " << k << " column " << u;
        continue;
      }
      EXPECT_NEAR(ra, rb, 0.01) << "pose " << k << " column " << u;
    }
  }
}

}  // namespace
}  // namespace terranav::horizon
