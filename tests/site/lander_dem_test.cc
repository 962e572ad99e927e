// The lander DEM pipeline (terranav/site/lander_dem.h) on a small simulated acquisition: poses from
// the encoders through the head model against the simulator's true poses, disparity ranges from
// the footprint against the true disparities, and DEMs of both methods against the true terrain in
// the near range (a sanity bound; the accuracy table is the evaluation's). The test reads the
// truth; the pipeline never does.
#include "terranav/site/lander_dem.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/log.h"
#include "terranav/terrain/site_dem.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// One small acquisition for the whole file: 128 px cameras, the innermost ring (19 pairs, out to
// about 3 m), a 16 m terrain at 5 cm. Empty when there is no EGL context to simulate with.
const std::string& Dataset() {
  static const std::string dir = [] {
    const std::string d = testing::TempDir() + "/lander";
    const testing::CommandResult r = testing::RunCommand(
        std::string(TERRANAV_CLI) +
        " simulate lander --seed 5 --extent-m 16 --posting-m 0.05 --image-size-px 128 --rings 1 "
        "--max-range-m 6 -o " +
        d);
    const char* require = std::getenv("TERRANAV_REQUIRE_EGL");
    if (r.code == 4 && !(require && std::string(require) == "1")) return std::string();
    EXPECT_EQ(r.code, 0) << r.out;
    return r.code == 0 ? d : std::string();
  }();
  return dir;
}

#define REQUIRE_DATASET()                                                                  \
  do {                                                                                     \
    if (Dataset().empty()) {                                                               \
      GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 fails it)"; \
    }                                                                                      \
  } while (0)

nlohmann::json Truth() { return nlohmann::json::parse(Bytes(Dataset() + "/truth.json")); }

Rigid3d PoseFromJson(const nlohmann::json& j) {
  const auto& q = j["rotation_wxyz"];
  const auto& t = j["translation_m"];
  return Rigid3d(Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                                    q[3].get<double>()),
                 Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()));
}

DatasetPanTiltHead TrueHead(const nlohmann::json& truth) {
  return HeadModelFromJsonText(truth["head"].dump(), "truth.json (head)");
}

// The manifest with the true encoder angles in place of the readings.
DatasetManifest WithTrueEncoders(DatasetManifest m, const nlohmann::json& truth) {
  for (size_t i = 0; i < m.pairs.size(); ++i) {
    m.pairs[i].pan_encoder_rad = truth["pairs"][i]["encoder"]["pan_deg"].get<double>() * M_PI / 180;
    m.pairs[i].tilt_encoder_rad =
        truth["pairs"][i]["encoder"]["tilt_deg"].get<double>() * M_PI / 180;
  }
  return m;
}

TEST(LanderDem, PosesFromTrueHeadAndEncodersAreTheTruePoses) {
  REQUIRE_DATASET();
  const nlohmann::json truth = Truth();
  const DatasetManifest m = WithTrueEncoders(ReadDatasetManifest(Dataset()), truth);
  const DatasetPanTiltHead head = TrueHead(truth);
  LanderDemOptions o;
  o.posting_m = 0.05;
  const LanderDemPlan plan = PlanLanderDem(m, head, o);
  ASSERT_EQ(plan.pairs.size(), truth["pairs"].size());
  double worst_m = 0, worst_rad = 0;
  for (size_t i = 0; i < plan.pairs.size(); ++i) {
    const nlohmann::json& poses = truth["pairs"][i]["poses"];
    const Rigid3d left = PoseFromJson(poses["site_from_left_camera"]);
    const Rigid3d right = PoseFromJson(poses["site_from_right_camera"]);
    const Rigid3d rect = PoseFromJson(poses["site_from_rect_left"]);
    const Rigid3d head_pose = PoseFromJson(poses["site_from_head"]);
    const Rigid3d direct =
        SiteFromHead(head, m.pairs[i].pan_encoder_rad, m.pairs[i].tilt_encoder_rad);
    for (const auto& [mine, theirs] :
         {std::pair{direct, head_pose}, std::pair{plan.pairs[i].site_from_left_camera, left},
          std::pair{plan.pairs[i].site_from_right_camera, right},
          std::pair{plan.pairs[i].site_from_rect_left, rect}}) {
      worst_m = std::max(worst_m, (mine.translation() - theirs.translation()).norm());
      worst_rad = std::max(worst_rad, mine.rotation().angularDistance(theirs.rotation()));
    }
  }
  EXPECT_LE(worst_m, testing::kPoseFromEncodersM);
  EXPECT_LE(worst_rad, testing::kPoseFromEncodersRad);
  // The nominal head with the readings is not the truth: the test can tell them apart.
  const DatasetManifest read = ReadDatasetManifest(Dataset());
  const LanderDemPlan nominal = PlanLanderDem(read, read.head, o);
  const Rigid3d left0 = PoseFromJson(truth["pairs"][0]["poses"]["site_from_left_camera"]);
  EXPECT_GT(nominal.pairs[0].site_from_left_camera.rotation().angularDistance(left0.rotation()),
            1000 * testing::kPoseFromEncodersRad);
}

TEST(LanderDem, DisparityRangesHoldTheTrueDisparities) {
  REQUIRE_DATASET();
  const nlohmann::json truth = Truth();
  const DatasetManifest m = WithTrueEncoders(ReadDatasetManifest(Dataset()), truth);
  LanderDemOptions o;
  o.rectify.alpha = 0;  // the simulator's rectification, which its true disparity maps are in
  const LanderDemPlan plan = PlanLanderDem(m, TrueHead(truth), o);
  long long inside = 0, total = 0;
  for (size_t i = 0; i < plan.pairs.size(); ++i) {
    const LanderPairPlan& p = plan.pairs[i];
    EXPECT_EQ(p.num_disparities % 16, 0);
    EXPECT_FALSE(p.span_clamped);
    EXPECT_LE(p.min_disparity_px + p.num_disparities, plan.rectified.width);
    const Image<float> d = ReadPfm(
        Dataset() + "/" + truth["pairs"][i]["rectified"]["disparity_left"].get<std::string>());
    for (int y = 0; y < d.height(); ++y) {
      for (int x = 0; x < d.width(); ++x) {
        if (!(d(x, y) > 0)) continue;  // sky
        ++total;
        inside +=
            d(x, y) >= p.min_disparity_px && d(x, y) <= p.min_disparity_px + p.num_disparities - 1;
      }
    }
  }
  ASSERT_GT(total, 0);
  // Every true disparity of this site (its heights lie inside the default band, its rings inside
  // the default range) is inside its pair's search range.
  EXPECT_EQ(inside, total);
}

// The analytic span of the paper's innermost ring (SPEC.md 1: 1024 px, 23 degrees, 0.5 m, ring
// edges at 1.3 m and 3.1 m): about 280 px of disparity for level ground (issue 12, item 5). No
// image is needed to plan.
TEST(LanderDem, InnermostRingAt1024PxSpansAbout280Px) {
  DatasetManifest m;
  m.folder = "synthetic";
  m.scenario = "lander";
  DatasetPanTiltHead& h = m.head;
  h.mast_height_m = 1.5;
  h.pan_axis.direction = Eigen::Vector3d(0, 0, -1);
  h.tilt_axis.direction = Eigen::Vector3d(1, 0, 0);
  auto camera = [](double x_m, double yaw_rad) {
    const Eigen::Vector3d z(std::sin(yaw_rad), std::cos(yaw_rad), 0);
    const Eigen::Vector3d x(std::cos(yaw_rad), -std::sin(yaw_rad), 0);
    Eigen::Matrix3d r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    return Rigid3d(r, Eigen::Vector3d(x_m, 0.1, 0.15));
  };
  h.head_from_left_camera = camera(-0.25, 1.5 * M_PI / 180);
  h.head_from_right_camera = camera(0.25, -1.5 * M_PI / 180);
  h.rig.left = h.rig.right = PinholeCamera::FromFov(1024, 1024, 23 * M_PI / 180);
  h.rig.right_from_left = h.head_from_right_camera.Inverse() * h.head_from_left_camera;
  DatasetLanderPair pair;
  pair.tilt_encoder_rad = -(std::atan2(1.5, 1.3) - 11.5 * M_PI / 180);  // lower edge at 1.3 m
  m.pairs = {pair};
  LanderDemOptions o;
  o.rectify.alpha = 0;   // views cropped inside the raw ones (the ranges below)
  o.band_min_m = -1e-3;  // level ground alone
  o.band_max_m = 1e-3;
  o.disparity_margin_px = 0;
  std::vector<std::string> warnings;
  SetLogSink([&](LogLevel level, std::string_view text) {
    if (level == LogLevel::kWarning) warnings.emplace_back(text);
  });
  const LanderDemPlan plan = PlanLanderDem(m, m.head, o);
  SetLogSink(nullptr);
  const LanderPairPlan& p = plan.pairs[0];
  const double span = p.disparity_max_px - p.disparity_min_px;
  EXPECT_GT(span, 250);
  EXPECT_LT(span, 310);
  // The rectified view (alpha 0) lies inside the raw one, whose ground band is 1.3-3.1 m from
  // the head's foot; the cameras sit 0.17 m ahead of the mast and 0.06 m above the head.
  EXPECT_GT(p.nearest_range_m, 1.3);
  EXPECT_LT(p.nearest_range_m, 1.8);
  EXPECT_GT(p.farthest_range_m, 2.6);
  EXPECT_LT(p.farthest_range_m, 3.1 + 0.3);
  // A span the matcher cannot take is cut to its limit, with a warning; one it can is not.
  if (p.needed_num_disparities > plan.max_num_disparities) {
    EXPECT_TRUE(p.span_clamped);
    EXPECT_EQ(p.num_disparities, plan.max_num_disparities);
    ASSERT_EQ(warnings.size(), 1u);
    EXPECT_NE(warnings[0].find("r0 s00"), std::string::npos) << warnings[0];
  } else {
    EXPECT_FALSE(p.span_clamped);
    EXPECT_LE(p.min_disparity_px, p.disparity_min_px);
    EXPECT_GE(p.min_disparity_px + p.num_disparities - 1, p.disparity_max_px);
    EXPECT_TRUE(warnings.empty());
  }
  // The default extent covers the ring's farthest ground range.
  EXPECT_GE(-plan.grid.X(0), p.reference_farthest_range_m - o.posting_m);
}

// True surface point (x, y, z) inside both rectified views of some pair, 5 px from their borders
// (the 9x7 census window's reach and a pixel of rounding).
bool InStereoOverlap(const LanderDemPlan& plan, const Eigen::Vector3d& point_m) {
  const stereo::RectifiedRig& r = plan.rectified;
  for (const LanderPairPlan& p : plan.pairs) {
    const Eigen::Vector3d q = p.site_from_rect_left.Inverse() * point_m;
    if (q.z() <= 0) continue;
    const double u = r.f_px * q.x() / q.z() + r.cx_left_px, v = r.f_px * q.y() / q.z() + r.cy_px;
    const double d = r.f_px * r.baseline_m / q.z() + r.cx_left_px - r.cx_right_px;
    const double lo = 5, hi_u = r.width - 6.0, hi_v = r.height - 6.0;
    if (u >= lo && u <= hi_u && v >= lo && v <= hi_v && u - d >= lo && u - d <= hi_u) return true;
  }
  return false;
}

// Heights against the true terrain between 1.5 m and 3 m of the mast, where the 128 px ring sees
// the ground, with the true head (the pipeline's own error, not the nominal head's). Completeness
// over the cells the truth says both cameras of a pair saw (truth/visibility.tif) that also lie
// inside both rectified views of a pair: at this range the right view overlaps only about half
// of the left one (d / width = B / (2 Z tan(fov / 2)) = 0.5 to 0.7), and rectification removes
// the cameras' toe-in, so half of the truly visible cells are outside every rectified overlap.
void ExpectNearRangeHeights(DemMethod method) {
  const nlohmann::json truth = Truth();
  const DatasetManifest m = ReadDatasetManifest(Dataset());
  LanderDemOptions o;
  o.method = method;
  o.posting_m = 0.05;
  o.bounds_m = std::array<double, 4>{-3, -3, 3, 3};
  const LanderDemPlan plan = PlanLanderDem(m, TrueHead(truth), o);
  const LanderDemResult r = ComputeLanderDem(m, plan, o, Backend::kCpu);
  const terrain::SiteDem t = terrain::ReadSiteDemGeoTiff(Dataset() + "/truth/terrain.tif");
  const terrain::SiteDem visible = terrain::ReadSiteDemGeoTiff(Dataset() + "/truth/visibility.tif");
  std::vector<double> errors;
  long long cells = 0, visible_cells = 0, visible_filled = 0;
  for (int row = 0; row < r.dem.grid.height; ++row) {
    for (int col = 0; col < r.dem.grid.width; ++col) {
      const double x = r.dem.grid.X(col), y = r.dem.grid.Y(row), range = std::hypot(x, y);
      if (range < 1.5 || range > 3.0) continue;
      ++cells;
      const float z = r.dem.height_m(col, row);
      const int vc = static_cast<int>(std::lround(visible.grid.Col(x)));
      const int vr = static_cast<int>(std::lround(visible.grid.Row(y)));
      if (visible.height_m(vc, vr) == 1 &&
          InStereoOverlap(
              plan, Eigen::Vector3d(x, y,
                                    t.height_m(static_cast<int>(std::lround(t.grid.Col(x))),
                                               static_cast<int>(std::lround(t.grid.Row(y))))))) {
        ++visible_cells;
        visible_filled += std::isfinite(z);
      }
      if (!std::isfinite(z)) continue;
      const double tc = t.grid.Col(x), tr = t.grid.Row(y);
      const int c0 = static_cast<int>(std::floor(tc)), r0 = static_cast<int>(std::floor(tr));
      const double fx = tc - c0, fy = tr - r0;
      const double truth_z =
          (1 - fy) * ((1 - fx) * t.height_m(c0, r0) + fx * t.height_m(c0 + 1, r0)) +
          fy * ((1 - fx) * t.height_m(c0, r0 + 1) + fx * t.height_m(c0 + 1, r0 + 1));
      errors.push_back(std::abs(z - truth_z));
    }
  }
  ASSERT_GT(visible_cells, 1000);
  const double filled = static_cast<double>(visible_filled) / visible_cells;
  std::sort(errors.begin(), errors.end());
  const double median = errors[errors.size() / 2], p90 = errors[errors.size() * 9 / 10];
  std::printf(
      "%s: %lld cells 1.5-3 m, %lld truly visible in an overlap, %.1f%% of those filled, "
      "%zu heights, "
      "|error| median %.4f m, p90 %.4f m\n",
      std::string(DemMethodName(method)).c_str(), cells, visible_cells, 100 * filled, errors.size(),
      median, p90);
  EXPECT_GE(filled, testing::kLanderDemNearFilled);
  EXPECT_LE(median, testing::kLanderDemNearMedianM);
  EXPECT_LE(p90, testing::kLanderDemNearP90M);
  // Stage timings of the pipeline.
  for (const char* stage : {"read", "rectify", "stereo"})
    EXPECT_GT(r.timing.Get(stage), 0) << stage;
  EXPECT_GT(r.timing.Get(method == DemMethod::kVerticalLine ? "raycast" : "gridding"), 0);
  EXPECT_EQ(r.density.size(), m.pairs.size());
  EXPECT_TRUE(r.views.empty());
}

TEST(LanderDem, VerticalLineHeightsMatchTheTerrainNearTheMast) {
  REQUIRE_DATASET();
  ExpectNearRangeHeights(DemMethod::kVerticalLine);
}

TEST(LanderDem, GriddingHeightsMatchTheTerrainNearTheMast) {
  REQUIRE_DATASET();
  ExpectNearRangeHeights(DemMethod::kGridding);
}

TEST(LanderDem, TextureViewsArePairsRawLeftImagesAndPoses) {
  REQUIRE_DATASET();
  const DatasetManifest m = ReadDatasetManifest(Dataset());
  LanderDemOptions o;
  o.posting_m = 0.1;
  o.texture_views = true;
  const LanderDemPlan plan = PlanLanderDem(m, m.head, o);
  const LanderDemResult r = ComputeLanderDem(m, plan, o, Backend::kCpu);
  ASSERT_EQ(r.views.size(), m.pairs.size());
  for (size_t i = 0; i < m.pairs.size(); ++i) {
    const Image<uint8_t> raw = ReadImage8(m.pairs[i].left_image);
    ASSERT_EQ(r.views[i].image.width(), raw.width());
    EXPECT_TRUE(std::equal(raw.view().data(), raw.view().data() + raw.width() * raw.height(),
                           r.views[i].image.view().data()));
    EXPECT_LT((r.views[i].site_from_camera.translation() -
               plan.pairs[i].site_from_left_camera.translation())
                  .norm(),
              1e-15);
    EXPECT_EQ(r.views[i].camera.fx, m.head.rig.left.fx);
  }
  // The DEM's pair band indexes the same pairs.
  float max_pair = -1;
  for (int row = 0; row < r.dem.grid.height; ++row)
    for (int col = 0; col < r.dem.grid.width; ++col)
      max_pair = std::max(max_pair, r.dem.pair(col, row));
  EXPECT_GE(max_pair, 0);
  EXPECT_LT(max_pair, static_cast<float>(m.pairs.size()));
}

TEST(LanderDem, RefusesWhatItCannotUse) {
  DatasetManifest m;
  m.folder = "terrain_dataset";
  m.scenario = "terrain";
  try {
    PlanLanderDem(m, m.head, LanderDemOptions{});
    ADD_FAILURE() << "a terrain dataset was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("scenario 'terrain'"), std::string::npos) << e.what();
  }
  m.scenario = "lander";
  try {
    PlanLanderDem(m, m.head, LanderDemOptions{});
    ADD_FAILURE() << "a dataset with no pair was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("'pairs' holds no pair"), std::string::npos) << e.what();
  }
  LanderDemOptions o;
  o.posting_m = 0;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o = LanderDemOptions{};
  o.band_min_m = 1;
  o.band_max_m = 0;
  EXPECT_THROW(o.Validate(), InvalidArgument);
  o = LanderDemOptions{};
  o.bounds_m = std::array<double, 4>{0, 0, -1, 1};
  EXPECT_THROW(o.Validate(), InvalidArgument);
  EXPECT_EQ(ParseDemMethod("gridding"), DemMethod::kGridding);
  EXPECT_THROW(ParseDemMethod("kriging", "--method"), InvalidArgument);
}

}  // namespace
}  // namespace terranav::site
