// Parity: Vulkan vertical-line ray casting (shaders/site/raycast.comp) against the CPU reference
// (site::ref::RayCastCells, src/site/raycast_cpu.cc) on small analytic scenes (a tilted plane
// with hemisphere and box rocks seen from a mast: occlusions from the left and from the right,
// sky, ring and segment overlaps), awkward grid and image sizes, with and without right maps,
// over a VulkanTuning sweep; and the Vulkan path against itself with its pairs streamed in
// batches and its grid cut into strips (the result must not depend on either). Zero validation
// errors (VulkanTest).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <span>
#include <sstream>
#include <string>
#include <vector>

#include "analytic_scene.h"
#include "site/internal/raycast_stages.h"
#include "site/internal/raycast_vk.h"
#include "terranav/core/error.h"
#include "terranav/core/transform.h"
#include "terranav/site/raycast.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::site {
namespace {

using testing::MakeGrid;

using testing::AnalyticRock;
using testing::AnalyticScene;

AnalyticScene RockScene() {
  AnalyticScene s;
  s.slope_x = 0.04;
  s.slope_y = -0.03;
  s.z0_m = 0.02;
  s.rocks.push_back({AnalyticRock::Kind::kHemisphere, 0.5, 2.6, 0.3, 0.3});
  s.rocks.push_back({AnalyticRock::Kind::kBox, -0.9, 2.2, 0.2, 0.35});
  s.rocks.push_back({AnalyticRock::Kind::kHemisphere, 1.6, 1.7, 0.15, 0.15});
  return s;
}

// What a matcher leaves invalid (non-finite disparities): isolated pixels, 2 % of them, and a
// block of 7 x 5 pixels, NaN and +inf, so that lines cross holes above the surface and meet the
// surface inside one (contract steps 6, 7a and 7e).
void PunchHoles(Image<float>& map, int seed) {
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::uniform_int_distribution<int> col(0, map.width() - 1), row(0, map.height() - 1);
  const int isolated = map.width() * map.height() / 50;
  for (int i = 0; i < isolated; ++i) map(col(rng), row(rng)) = std::nanf("");
  const int c0 = col(rng) * 3 / 4, r0 = row(rng) * 3 / 4;
  for (int r = r0; r < std::min(r0 + 5, map.height()); ++r)
    for (int c = c0; c < std::min(c0 + 7, map.width()); ++c)
      map(c, r) = (c + r) % 2 ? std::numeric_limits<float>::infinity() : std::nanf("");
}

// A pair on a mast 1.5 m above the site origin: left camera 0.25 m left of the mast axis,
// looking at heading / pitch (rectified views share the orientation, ARCHITECTURE.md,
// Conventions). cx_right differs from cx_left so the disparity offset dcx is exercised.
RayCastPair MastPair(const AnalyticScene& scene, int width, int height, double heading_deg,
                     double pitch_deg, bool with_right, int ring, int segment) {
  stereo::RectifiedRig rig = testing::MakeRectifiedRig(width, height, 0.85 * width, 0.5);
  rig.cx_right_px = rig.cx_left_px - 2.5;
  rig.UpdateQ();
  const double deg = M_PI / 180;
  const Eigen::Matrix3d rot = WorldFromCameraRotation(heading_deg * deg, pitch_deg * deg, 0.0);
  const Eigen::Vector3d centre = Eigen::Vector3d(0, 0, 1.5) + rot.col(0) * -0.25;
  RayCastPair pair = testing::RenderAnalyticPair(scene, rig, Rigid3d(rot, centre), with_right);
  pair.ring = ring;
  pair.segment = segment;
  PunchHoles(pair.disparity_left_px, 11 * ring + segment);
  if (with_right) PunchHoles(pair.disparity_right_px, 11 * ring + segment + 101);
  return pair;
}

// Two rings of overlapping segments.
std::vector<RayCastPair> MastPairs(const AnalyticScene& scene, int width, int height,
                                   bool with_right) {
  struct Spec {
    double heading, pitch;
    int ring, segment;
  };
  const Spec specs[] = {
      {-28, -40, 0, 0}, {0, -40, 0, 1}, {28, -40, 0, 2}, {-14, -24, 1, 0}, {14, -24, 1, 1}};
  std::vector<RayCastPair> pairs;
  for (const Spec& s : specs)
    pairs.push_back(
        MastPair(scene, width, height, s.heading, s.pitch, with_right, s.ring, s.segment));
  return pairs;
}

// With the second-choice pairs (the default): the cases exercise both candidate passes
// (DispatcherRunsTheVulkanStage checks them off too).
RayCastOptions SceneOptions() {
  RayCastOptions o;
  o.height_min_m = -0.8;
  o.height_max_m = 1.0;
  o.second_choice_pairs = true;
  return o;
}

// --- comparison ---

long long Seen(const terrain::SiteDem& dem) {
  long long n = 0;
  for (int r = 0; r < dem.height_m.height(); ++r)
    for (int c = 0; c < dem.height_m.width(); ++c) n += std::isfinite(dem.height_m(c, r));
  return n;
}

bool SameFloat(float a, float b) {
  return std::memcmp(&a, &b, sizeof(float)) == 0 || (std::isnan(a) && std::isnan(b));
}

// Parity bounds of one device (tests/testing/tolerances.h).
struct RayCastBounds {
  double height_m, sigma_rel, flip_fraction;
};

RayCastBounds BoundsFor(const gpu::Context& ctx) {
  if (ctx.info().name.find("llvmpipe") != std::string::npos)
    return {testing::kRayCastVulkanLavapipeExact, testing::kRayCastVulkanLavapipeExact,
            testing::kRayCastVulkanLavapipeExact};
  return {testing::kRayCastVulkanHeightM, testing::kRayCastVulkanSigmaRel,
          testing::kRayCastVulkanFlipFraction};
}

struct DemDiff {
  long long cells = 0, seen = 0;
  // Cells where a pair's decision (crossing, jump, right check) went the other way: the UNSEEN
  // mask, the count or the best pair differs, or the height by more than the bound.
  long long mask_flips = 0, band_flips = 0, height_flips = 0;
  long long height_bits = 0;  // cells within the bound whose heights still differ in their bits
  double max_height_m = 0, max_sigma_rel = 0;  // over the cells that agree
  std::string first;  // the first difference of any kind, with its cell and values
  long long flips() const { return mask_flips + band_flips + height_flips; }
};

DemDiff Compare(const terrain::SiteDem& expected, const terrain::SiteDem& actual,
                double height_bound_m) {
  DemDiff d;
  EXPECT_EQ(expected.height_m.width(), actual.height_m.width());
  EXPECT_EQ(expected.height_m.height(), actual.height_m.height());
  for (int r = 0; r < expected.height_m.height(); ++r)
    for (int c = 0; c < expected.height_m.width(); ++c) {
      ++d.cells;
      const float he = expected.height_m(c, r), ha = actual.height_m(c, r);
      const bool se = std::isfinite(he), sa = std::isfinite(ha);
      d.seen += se;
      auto note = [&](const char* what) {
        if (!d.first.empty()) return;
        std::ostringstream m;
        m << what << " at cell (" << c << ", " << r << "): height " << he << " vs " << ha
          << ", count " << expected.count(c, r) << " vs " << actual.count(c, r) << ", pair "
          << expected.pair(c, r) << " vs " << actual.pair(c, r);
        d.first = m.str();
      };
      if (se != sa) {
        ++d.mask_flips;
        note("UNSEEN mask");
        continue;
      }
      if (!se) continue;
      if (expected.count(c, r) != actual.count(c, r) || expected.pair(c, r) != actual.pair(c, r)) {
        ++d.band_flips;
        note("count or pair");
        continue;
      }
      const double dh = std::abs(double(he) - ha);
      if (dh > height_bound_m) {
        ++d.height_flips;
        note("height");
        continue;
      }
      if (!SameFloat(he, ha)) ++d.height_bits;
      d.max_height_m = std::max(d.max_height_m, dh);
      const double s = expected.sigma_m(c, r);
      d.max_sigma_rel = std::max(d.max_sigma_rel, std::abs(s - actual.sigma_m(c, r)) / s);
    }
  return d;
}

// Cells whose best pair is not a first-choice candidate there: they came from the second-choice
// pass (contract steps 2 and 9), which the cases must exercise.
long long SecondChoiceCells(const terrain::SiteDem& dem, const std::vector<PairConstants>& consts,
                            const CastParams& params) {
  long long n = 0;
  for (int r = 0; r < dem.grid.height; ++r)
    for (int c = 0; c < dem.grid.width; ++c) {
      const int i = static_cast<int>(dem.pair(c, r));
      if (i < 0) continue;
      const PairConstants& pc = consts[static_cast<size_t>(i)];
      n += !(pc.InBox(c, r) && ref::IsCandidate(pc, params, static_cast<float>(dem.grid.X(c)),
                                                static_cast<float>(dem.grid.Y(r))));
    }
  return n;
}

// Bitwise equality of every band (NaN == NaN): what batching and strips must keep.
void ExpectIdentical(const terrain::SiteDem& a, const terrain::SiteDem& b,
                     const std::string& what) {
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
        if (SameFloat(x, y)) continue;
        if (mismatches++ == 0) {
          std::ostringstream m;
          m << "(" << c << ", " << r << "): " << x << " vs " << y;
          first = m.str();
        }
      }
    EXPECT_EQ(mismatches, 0) << what << ": band " << names[k] << ", first at " << first;
  }
}

std::string TuningText(const VulkanTuning& t) {
  return std::to_string(t.local_x) + "x" + std::to_string(t.local_y);
}

// The parity harness of ray casting: on one case the reference stage (ref::RayCastCells) and
// the Vulkan stage over every tuning, on the same PairConstants and CastParams, held to the
// device's bounds (BoundsFor: bit-identical on lavapipe).
void RunRayCastParity(const std::string& name, const std::vector<RayCastPair>& pairs,
                      const terrain::DemGrid& grid, const RayCastOptions& options,
                      const std::shared_ptr<gpu::Context>& ctx,
                      std::span<const VulkanTuning> tunings, long long min_seen) {
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, options);
  const CastParams params = MakeCastParams(options);
  terrain::SiteDem expected = UnseenDem(grid);
  ref::RayCastCells(pairs, consts, params, expected);
  const RayCastBounds bounds = BoundsFor(*ctx);
  if (min_seen >= 300) {
    EXPECT_GT(SecondChoiceCells(expected, consts, params), 0)
        << name << ": the case must exercise the second-choice pass";
  }
  for (const VulkanTuning& t : tunings) {
    const terrain::SiteDem actual =
        vk::RayCastDem(pairs, consts, params, grid, options.vulkan_budget_bytes, ctx, nullptr, t);
    const DemDiff d = Compare(expected, actual, bounds.height_m);
    const std::string what = name + ", tuning " + TuningText(t);
    EXPECT_GE(d.seen, min_seen) << what << ": the case must see cells";
    EXPECT_LE(d.flips(), bounds.flip_fraction * d.seen)
        << what << ": " << d.mask_flips << " UNSEEN-mask, " << d.band_flips << " count/pair and "
        << d.height_flips << " height (> " << bounds.height_m << " m) differences of " << d.seen
        << " seen cells; first: " << d.first;
    EXPECT_LE(d.max_sigma_rel, bounds.sigma_rel) << what;
    if (bounds.height_m == 0) {
      EXPECT_EQ(d.height_bits, 0) << what << ": " << d.first;
    }
  }
}

class RayCastVulkanParity : public testing::VulkanTest {};

const VulkanTuning kTunings[] = {{16, 8}, {7, 3}, {64, 1}};

TEST_F(RayCastVulkanParity, RocksSeenFromTwoRings) {
  const AnalyticScene scene = RockScene();
  const std::vector<RayCastPair> pairs = MastPairs(scene, 80, 64, true);
  RunRayCastParity("rocks, two rings, right maps", pairs, MakeGrid(-2.0, 4.2, 0.05, 81, 67),
                   SceneOptions(), ctx_, kTunings, 2000);
}

TEST_F(RayCastVulkanParity, LeftMapsOnlyAwkwardSizes) {
  const AnalyticScene scene = RockScene();
  // Odd image sizes, no right maps (step 7e skipped), maps with padded row strides, a grid one
  // cell wider than a tile of 16 and a 7 x 5 grid, and a single cell.
  std::vector<RayCastPair> pairs = MastPairs(scene, 67, 45, false);
  for (size_t i = 0; i < pairs.size(); i += 2) {
    const Image<float>& m = pairs[i].disparity_left_px;
    Image<float> padded(m.width(), m.height(), 1, -7.0f, m.width() + 5);
    for (int r = 0; r < m.height(); ++r)
      for (int c = 0; c < m.width(); ++c) padded(c, r) = m(c, r);
    pairs[i].disparity_left_px = std::move(padded);
  }
  RunRayCastParity("left maps only, 67x45 px", pairs, MakeGrid(-1.9, 4.0, 0.07, 17, 53),
                   SceneOptions(), ctx_, kTunings, 300);
  RunRayCastParity("7x5 grid", pairs, MakeGrid(0.1, 2.9, 0.09, 7, 5), SceneOptions(), ctx_,
                   kTunings, 10);
  RunRayCastParity("1x1 grid", pairs, MakeGrid(0.2, 2.0, 0.1, 1, 1), SceneOptions(), ctx_, kTunings,
                   1);
}

// The harness's exactness check fails on one ulp: the top of the search band moved by one ulp
// moves every sample, and the comparison must see it.
TEST_F(RayCastVulkanParity, OneUlpOfInputIsDetected) {
  const AnalyticScene scene = RockScene();
  const std::vector<RayCastPair> pairs = MastPairs(scene, 48, 40, true);
  const terrain::DemGrid grid = MakeGrid(-1.5, 3.6, 0.1, 31, 29);
  const RayCastOptions o = SceneOptions();
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, o);
  CastParams params = MakeCastParams(o);
  terrain::SiteDem expected = UnseenDem(grid);
  ref::RayCastCells(pairs, consts, params, expected);
  params.z_max_m = std::nextafter(params.z_max_m, 2 * params.z_max_m);
  const terrain::SiteDem actual =
      vk::RayCastDem(pairs, consts, params, grid, o.vulkan_budget_bytes, ctx_, nullptr, {});
  const DemDiff d = Compare(expected, actual, testing::kRayCastVulkanLavapipeExact);
  EXPECT_GT(d.seen, 300);
  EXPECT_GT(d.flips(), 0) << "a one-ulp change of z_max went unnoticed";
}

// Batches of pairs: streamed with a budget of two pairs' maps, the DEM is bit for bit the DEM
// cast with every pair resident, and so is one cut into strips of 7 rows.
TEST_F(RayCastVulkanParity, StreamedBatchesAndStripsMatchAllAtOnce) {
  const AnalyticScene scene = RockScene();
  const std::vector<RayCastPair> pairs = MastPairs(scene, 64, 48, true);
  const terrain::DemGrid grid = MakeGrid(-2.0, 4.2, 0.06, 67, 61);
  const RayCastOptions o = SceneOptions();
  const std::vector<PairConstants> consts = PreparePairs(pairs, grid, o);
  const CastParams params = MakeCastParams(o);
  const uint64_t range = ctx_->info().max_storage_buffer_range;
  ASSERT_EQ(vk::PlanPairBatches(pairs, consts, o.vulkan_budget_bytes, range).size(), 1u);
  const terrain::SiteDem all =
      vk::RayCastDem(pairs, consts, params, grid, o.vulkan_budget_bytes, ctx_, nullptr, {});
  EXPECT_GT(Seen(all), grid.cells() / 3) << "the scene must be mostly seen";
  EXPECT_GT(SecondChoiceCells(all, consts, params), 0) << "streamed second-choice pass untested";

  const long long two = static_cast<long long>(2 * vk::PairMapBytes(pairs[0]));
  const std::vector<vk::PairBatch> batches = vk::PlanPairBatches(pairs, consts, two, range);
  ASSERT_EQ(batches.size(), 3u);
  EXPECT_EQ(batches[0].pairs, (std::vector<size_t>{0, 1}));
  EXPECT_EQ(batches[2].pairs, (std::vector<size_t>{4}));
  ExpectIdentical(all, vk::RayCastDem(pairs, consts, params, grid, two, ctx_, nullptr, {}),
                  "streamed, 3 batches");
  const long long one = static_cast<long long>(vk::PairMapBytes(pairs[0]));
  ExpectIdentical(all, vk::RayCastDem(pairs, consts, params, grid, one, ctx_, nullptr, {7, 3}, 7),
                  "one pair per batch, strips of 7 rows, tuning 7x3");
}

// The public entry point: Backend::kVulkan runs this stage (same bits as calling it directly),
// and its budget check.
TEST_F(RayCastVulkanParity, DispatcherRunsTheVulkanStage) {
  const AnalyticScene scene = RockScene();
  const std::vector<RayCastPair> pairs = MastPairs(scene, 48, 40, true);
  const terrain::DemGrid grid = MakeGrid(-1.5, 3.6, 0.1, 31, 29);
  const RayCastOptions o = SceneOptions();
  terrain::SiteDem direct = vk::RayCastDem(pairs, PreparePairs(pairs, grid, o), MakeCastParams(o),
                                           grid, o.vulkan_budget_bytes, ctx_, nullptr, {});
  GateSecondChoice(PreparePairs(pairs, grid, o), MakeCastParams(o), direct);  // step 10
  TimingReport timing;
  const terrain::SiteDem via = RayCastDem(pairs, grid, o, Backend::kVulkan, ctx_, &timing);
  ExpectIdentical(direct, via, "RayCastDem(kVulkan)");
  EXPECT_GT(timing.Get("raycast wait"), 0.0);
  EXPECT_GT(Seen(via), 0);
  // Without the second-choice pairs: the reference's bits, and no cell from them.
  RayCastOptions first_only = o;
  first_only.second_choice_pairs = false;
  const terrain::SiteDem reference = RayCastDem(pairs, grid, first_only, Backend::kCpuReference);
  ExpectIdentical(reference, RayCastDem(pairs, grid, first_only, Backend::kVulkan, ctx_),
                  "RayCastDem(kVulkan), first-choice pairs only");
  EXPECT_EQ(SecondChoiceCells(reference, PreparePairs(pairs, grid, first_only),
                              MakeCastParams(first_only)),
            0);
  EXPECT_LT(Seen(reference), Seen(via));
  // A budget below one pair's maps is refused, naming the field and its value.
  RayCastOptions small = o;
  small.vulkan_budget_bytes = static_cast<long long>(vk::PairMapBytes(pairs[0])) - 4;
  try {
    RayCastDem(pairs, grid, small, Backend::kVulkan, ctx_);
    ADD_FAILURE() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("RayCastOptions.vulkan_budget_bytes=" +
                                         std::to_string(small.vulkan_budget_bytes)),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace terranav::site
