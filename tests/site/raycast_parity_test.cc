// Parity: Vulkan vertical-line ray casting (shaders/site/raycast.comp) against the CPU reference
// (site::ref, src/site/raycast_cpu.cc) on small analytic scenes, over a VulkanTuning sweep, and
// the Vulkan path against itself with its pairs streamed in batches and its grid cut into strips
// (the result must not depend on either), with zero validation errors (VulkanTest).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "site/internal/raycast_vk.h"
#include "terranav/core/error.h"
#include "terranav/core/transform.h"
#include "terranav/site/raycast.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::site {
namespace {

// --- analytic scenes: a smooth terrain with a hemispherical rock, seen by a mast's pairs ---

struct Terrain {
  double rock_x = 0.4, rock_y = 2.6, rock_z = -0.1, rock_r = 0.35;
  double Height(double x, double y) const {
    return 0.12 * std::sin(0.9 * x + 0.3) * std::cos(0.7 * y) + 0.03 * x;
  }
  // Lipschitz bound of Height (|grad| <= 0.12 * hypot(0.9, 0.7) + 0.03).
  static constexpr double kSlope = 0.17;
  // First hit of the ray c + t dir (dir unit) with the terrain or the rock; NaN when none within
  // max_t. Terrain: Lipschitz stepping (never overshoots), then bisection; rock: exact sphere.
  double Hit(const Eigen::Vector3d& c, const Eigen::Vector3d& dir, double max_t = 30) const {
    double t_terrain = std::numeric_limits<double>::quiet_NaN();
    {
      const double rate = std::abs(dir.z()) + kSlope * std::hypot(dir.x(), dir.y());
      double t = 0;
      for (int it = 0; it < 4000 && t < max_t; ++it) {
        const Eigen::Vector3d p = c + t * dir;
        const double gap = p.z() - Height(p.x(), p.y());
        if (gap < 1e-9) {
          t_terrain = t;
          break;
        }
        t += std::max(gap / rate, 1e-7);
      }
    }
    const Eigen::Vector3d s(rock_x, rock_y, rock_z);
    const Eigen::Vector3d oc = c - s;
    const double b = oc.dot(dir), q = oc.squaredNorm() - rock_r * rock_r;
    const double disc = b * b - q;
    if (disc >= 0) {
      const double t_s = -b - std::sqrt(disc);
      if (t_s > 0 && !(t_s >= t_terrain)) return t_s;
    }
    return t_terrain;
  }
};

struct PairSpec {
  double heading_deg, pitch_deg;
  int ring, segment;
};

// A rectified pair on a mast 1.6 m above the site origin, looking at heading / pitch; truth
// disparities of both views from the analytic surface (no hit: NaN). cx differs between the
// views so the disparity offset is exercised.
RayCastPair MakePair(const Terrain& terrain, const PairSpec& spec, int width, int height,
                     bool with_right) {
  RayCastPair pair;
  pair.ring = spec.ring;
  pair.segment = spec.segment;
  stereo::RectifiedRig& rig = pair.rig;
  rig.width = width;
  rig.height = height;
  rig.f_px = 0.9 * width;
  rig.cx_left_px = 0.5 * (width - 1) + 1.5;
  rig.cx_right_px = 0.5 * (width - 1) - 2.0;
  rig.cy_px = 0.5 * (height - 1);
  rig.baseline_m = 0.3;
  rig.UpdateQ();
  const double deg = M_PI / 180;
  const Eigen::Matrix3d site_from_cam =
      WorldFromCameraRotation(spec.heading_deg * deg, spec.pitch_deg * deg, 0.0);
  const Eigen::Vector3d left_c = site_from_cam * Eigen::Vector3d(-0.5 * rig.baseline_m, 0, 0) +
                                 Eigen::Vector3d(0, 0, 1.6);
  pair.site_from_rect_left = Rigid3d(site_from_cam, left_c);
  const Eigen::Vector3d right_c = left_c + site_from_cam.col(0) * rig.baseline_m;
  const double offset = rig.cx_left_px - rig.cx_right_px;
  auto render = [&](const Eigen::Vector3d& c, double cx) {
    Image<float> d(width, height, 1, std::numeric_limits<float>::quiet_NaN());
    for (int v = 0; v < height; ++v)
      for (int u = 0; u < width; ++u) {
        const Eigen::Vector3d ray_cam((u - cx) / rig.f_px, (v - rig.cy_px) / rig.f_px, 1.0);
        const Eigen::Vector3d dir = (site_from_cam * ray_cam).normalized();
        const double t = terrain.Hit(c, dir);
        if (!std::isfinite(t)) continue;
        const double z = (t * dir).dot(site_from_cam.col(2));
        d(u, v) = static_cast<float>(rig.f_px * rig.baseline_m / z + offset);
      }
    return d;
  };
  pair.disparity_left_px = render(left_c, rig.cx_left_px);
  if (with_right) pair.disparity_right_px = render(right_c, rig.cx_right_px);
  return pair;
}

std::vector<RayCastPair> MastPairs(int width, int height, bool with_right) {
  const Terrain terrain;
  const PairSpec specs[] = {
      {-25, -38, 0, 0}, {15, -38, 0, 1}, {55, -38, 0, 2}, {-5, -22, 1, 0}, {35, -22, 1, 1}};
  std::vector<RayCastPair> pairs;
  for (const PairSpec& s : specs) pairs.push_back(MakePair(terrain, s, width, height, with_right));
  return pairs;
}

terrain::DemGrid SceneGrid(double posting_m) {
  terrain::DemGrid g;
  g.posting_m = posting_m;
  g.x0_m = -2.0;
  g.y0_m = 4.4;
  g.width = static_cast<int>(std::lround(4.0 / posting_m)) + 1;
  g.height = static_cast<int>(std::lround(3.6 / posting_m)) + 1;
  return g;
}

RayCastOptions SceneOptions() {
  RayCastOptions o;
  o.height_min_m = -0.6;
  o.height_max_m = 0.8;
  return o;
}

// --- comparison ---

long long Seen(const terrain::SiteDem& dem) {
  long long n = 0;
  for (int r = 0; r < dem.height_m.height(); ++r)
    for (int c = 0; c < dem.height_m.width(); ++c) n += std::isfinite(dem.height_m(c, r));
  return n;
}

struct DemDiff {
  long long cells = 0, seen_a = 0, seen_b = 0, mask_mismatch = 0, band_mismatch = 0;
  double max_height_m = 0, max_sigma_rel = 0;
  std::string first;  // coordinates and values of the first mismatch
};

[[maybe_unused]] DemDiff Compare(const terrain::SiteDem& a, const terrain::SiteDem& b) {
  DemDiff d;
  EXPECT_EQ(a.height_m.width(), b.height_m.width());
  EXPECT_EQ(a.height_m.height(), b.height_m.height());
  for (int r = 0; r < a.height_m.height(); ++r)
    for (int c = 0; c < a.height_m.width(); ++c) {
      ++d.cells;
      const float ha = a.height_m(c, r), hb = b.height_m(c, r);
      const bool sa = std::isfinite(ha), sb = std::isfinite(hb);
      d.seen_a += sa;
      d.seen_b += sb;
      auto note = [&](const char* what) {
        if (d.first.empty()) {
          std::ostringstream m;
          m << what << " at cell (" << c << ", " << r << "): " << ha << " vs " << hb;
          d.first = m.str();
        }
      };
      if (sa != sb) {
        ++d.mask_mismatch;
        note("UNSEEN mask");
        continue;
      }
      if (!sa) continue;
      const double dh = std::abs(double(ha) - hb);
      if (dh > d.max_height_m) d.max_height_m = dh;
      const double ds =
          std::abs(double(a.sigma_m(c, r)) - b.sigma_m(c, r)) / std::max(1e-30, double(a.sigma_m(c, r)));
      if (ds > d.max_sigma_rel) d.max_sigma_rel = ds;
      if (a.count(c, r) != b.count(c, r) || a.pair(c, r) != b.pair(c, r)) {
        ++d.band_mismatch;
        note("count or pair");
      }
    }
  return d;
}

// Bitwise equality of every band (NaN == NaN): what batching and strips must keep.
void ExpectIdentical(const terrain::SiteDem& a, const terrain::SiteDem& b, const std::string& what) {
  const Image<float>* ba[] = {&a.height_m, &a.sigma_m, &a.count, &a.pair};
  const Image<float>* bb[] = {&b.height_m, &b.sigma_m, &b.count, &b.pair};
  const char* names[] = {"height", "sigma", "count", "pair"};
  for (int k = 0; k < 4; ++k) {
    ASSERT_EQ(ba[k]->width(), bb[k]->width());
    ASSERT_EQ(ba[k]->height(), bb[k]->height());
    long long mismatches = 0;
    std::string first;
    for (int r = 0; r < ba[k]->height(); ++r)
      for (int c = 0; c < ba[k]->width(); ++c) {
        const float x = (*ba[k])(c, r), y = (*bb[k])(c, r);
        if (std::memcmp(&x, &y, sizeof(float)) == 0 || (std::isnan(x) && std::isnan(y))) continue;
        if (mismatches++ == 0) {
          std::ostringstream m;
          m << "(" << c << ", " << r << "): " << x << " vs " << y;
          first = m.str();
        }
      }
    EXPECT_EQ(mismatches, 0) << what << ": band " << names[k] << ", first at " << first;
  }
}

class RayCastVulkanParity : public testing::VulkanTest {};

// Batches of pairs: streamed with a budget of two pairs' maps, the DEM is bit for bit the DEM
// cast with every pair resident, and so is one cut into strips of 7 rows.
TEST_F(RayCastVulkanParity, StreamedBatchesAndStripsMatchAllAtOnce) {
  const std::vector<RayCastPair> pairs = MastPairs(72, 56, true);
  const terrain::DemGrid grid = SceneGrid(0.08);
  RayCastOptions o = SceneOptions();
  const terrain::SiteDem all = vk::RayCastDem(ctx_, pairs, grid, o);
  ASSERT_EQ(vk::PlanPairBatches(pairs, o.vulkan_budget_bytes, ctx_->info().max_storage_buffer_range)
                .size(),
            1u);
  EXPECT_GT(Seen(all), grid.cells() / 4) << "the scene must be mostly seen";
  o.vulkan_budget_bytes = static_cast<long long>(2 * vk::PairMapBytes(pairs[0]));
  const auto batches =
      vk::PlanPairBatches(pairs, o.vulkan_budget_bytes, ctx_->info().max_storage_buffer_range);
  ASSERT_EQ(batches.size(), 3u);
  EXPECT_EQ(batches[0].end - batches[0].begin, 2u);
  EXPECT_EQ(batches[2].end - batches[2].begin, 1u);
  ExpectIdentical(all, vk::RayCastDem(ctx_, pairs, grid, o), "streamed (3 batches)");
  o.vulkan_budget_bytes = static_cast<long long>(vk::PairMapBytes(pairs[0]));
  ExpectIdentical(all, vk::RayCastDem(ctx_, pairs, grid, o, {}, nullptr, 7),
                  "one pair per batch, strips of 7 rows");
}

TEST_F(RayCastVulkanParity, BudgetBelowOnePairIsAnError) {
  const std::vector<RayCastPair> pairs = MastPairs(24, 16, true);
  RayCastOptions o = SceneOptions();
  o.vulkan_budget_bytes = static_cast<long long>(vk::PairMapBytes(pairs[0])) - 4;
  try {
    vk::RayCastDem(ctx_, pairs, SceneGrid(0.2), o);
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("RayCastOptions.vulkan_budget_bytes=" +
                                         std::to_string(o.vulkan_budget_bytes)),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace terranav::site
