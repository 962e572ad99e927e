// Issue 12's accuracy targets (section "Accuracy"; metrics in dem_metrics.h) on a small simulated
// lander acquisition generated at test time (`terranav simulate lander`, generated terrain with
// craters and rocks): first vertical-line ray casting and the gridding baseline on the TRUE
// disparities and true poses (truth/pairs/*_disp_*.pfm, pairs[i].poses.site_from_rect_left: the
// DEM algorithm alone), then the whole pipeline from the raw images (ComputeLanderDem, the
// library behind `terranav dem`) with the true head model, so that only stereo and the DEM
// algorithm are measured (the nominal head's cost is the bench's, bench/dem_full_acquisition.sh).
//
// Seeds. Development seed 101 (kDevelopmentSeed): the acquisition the metrics and this file were
// written and debugged on. Test seed kTestSeed (2027): held out, first run only once the assertions
// below were fixed at the targets; neither the ray caster's defaults (chosen on analytic
// scenes, tests/site/raycast_test.cc) nor the pipeline's were chosen on it.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dem_metrics.h"
#include "terranav/core/dataset.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/site/lander_dem.h"
#include "terranav/site/raycast.h"
#include "testing/data.h"

namespace terranav::site {
namespace {

using dem_eval::BandMetrics;
using dem_eval::DemMetrics;

constexpr uint64_t kTestSeed = 2027;
constexpr uint64_t kDevelopmentSeed = 101;
// TERRANAV_DEM_ACCURACY_DEV=1 runs the development seed instead (for work on the DEM code, so
// that the held-out seed stays unseen by it).
uint64_t Seed() {
  const char* dev = std::getenv("TERRANAV_DEM_ACCURACY_DEV");
  return dev && std::string(dev) == "1" ? kDevelopmentSeed : kTestSeed;
}
// 256 px cameras (the paper's head at a quarter of its 1024 px), rings out to 10 m: two rings of
// 19 pairs, the "within 10 m" targets covered, generated in about 10 s.
constexpr int kImageSizePx = 256;
constexpr double kMaxRangeM = 10;
constexpr double kEvalHalfSideM = 10;  // the DEM: the square of side 20 m around the mast

std::string Cli() {
  const char* bin = std::getenv("TERRANAV_BINARY_DIR");
  return std::string(bin ? bin : TERRANAV_BINARY_DIR_DEFAULT) + "/tools/terranav";
}

Rigid3d PoseOf(const nlohmann::json& j) {
  const nlohmann::json& q = j.at("rotation_wxyz");
  const nlohmann::json& t = j.at("translation_m");
  return Rigid3d(
      Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                         q.at(3).get<double>())
          .normalized(),
      Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>()));
}

struct Acquisition {
  std::string dir;
  nlohmann::json truth_json;
  dem_eval::DemTruth truth;
  std::vector<RayCastPair> true_pairs;  // true poses, true disparities (sky: d = 0, infinitely far)
};

// Generated once per seed and binary.
const Acquisition& Acquire(uint64_t seed) {
  static std::map<uint64_t, std::unique_ptr<Acquisition>> cache;
  auto& slot = cache[seed];
  if (slot) return *slot;
  auto a = std::make_unique<Acquisition>();
  a->dir = terranav::testing::TempDir() + "/lander_" + std::to_string(seed);
  const std::string cmd = Cli() + " simulate lander -o " + a->dir + " --image-size-px " +
                          std::to_string(kImageSizePx) + " --max-range-m " +
                          std::to_string(kMaxRangeM) + " --seed " + std::to_string(seed);
  const auto t0 = std::chrono::steady_clock::now();
  const terranav::testing::CommandResult r = terranav::testing::RunCommand(cmd);
  if (r.code != 0) {
    ADD_FAILURE() << cmd << " failed (" << r.code << "):\n" << r.out;
    slot = std::move(a);
    return *slot;
  }
  std::printf("simulated seed %llu in %.1f s\n", static_cast<unsigned long long>(seed),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const std::string truth_path = a->dir + "/truth.json";
  a->truth_json = ParseJsonText(ReadFileToString(truth_path), truth_path);
  a->truth = dem_eval::ReadDemTruth(a->dir);
  const nlohmann::json& rect = a->truth_json.at("rectified");
  const nlohmann::json& cam = rect.at("camera");
  stereo::RectifiedRig rig;
  rig.width = cam.at("width").get<int>();
  rig.height = cam.at("height").get<int>();
  rig.f_px = cam.at("fx").get<double>();
  rig.cx_left_px = rig.cx_right_px = cam.at("cx").get<double>();
  rig.cy_px = cam.at("cy").get<double>();
  rig.baseline_m = rect.at("baseline_m").get<double>();
  rig.UpdateQ();
  for (const nlohmann::json& p : a->truth_json.at("pairs")) {
    RayCastPair pair;
    pair.ring = p.at("ring").get<int>();
    pair.segment = p.at("segment").get<int>();
    pair.rig = rig;
    pair.site_from_rect_left = PoseOf(p.at("poses").at("site_from_rect_left"));
    pair.disparity_left_px =
        ReadPfm(a->dir + "/" + p.at("rectified").at("disparity_left").get<std::string>());
    pair.disparity_right_px =
        ReadPfm(a->dir + "/" + p.at("rectified").at("disparity_right").get<std::string>());
    a->true_pairs.push_back(std::move(pair));
  }
  slot = std::move(a);
  return *slot;
}

terrain::DemGrid EvalGrid(double posting_m) {
  return terrain::DemGrid::FromBounds(-kEvalHalfSideM, -kEvalHalfSideM, kEvalHalfSideM,
                                      kEvalHalfSideM, posting_m, 1ll << 26);
}

void PrintTables(const std::string& what, const DemMetrics& vl, const DemMetrics& gr) {
  std::printf("%s\n%s%s", what.c_str(), dem_eval::FormatDemTable("vertical-line", vl).c_str(),
              dem_eval::FormatDemTable("gridding", gr).c_str());
}

// The targets within 10 m, and the vertical-line method ahead of the baseline on every
// figure in each band the targets cover.
void ExpectTargets(const DemMetrics& vl, const DemMetrics& gr, bool check_sigma) {
  const BandMetrics& v10 = vl.Band(0, 10);
  EXPECT_LE(v10.rms_m, 0.05) << "RMS within 10 m";
  EXPECT_GE(v10.completeness(), 0.90) << "completeness within 10 m";
  EXPECT_GE(v10.occlusion(), 0.90) << "occlusion correctness within 10 m";
  if (check_sigma) {
    EXPECT_GE(v10.sigma_calibration(), 0.63) << "sigma calibration within 10 m";
    EXPECT_LE(v10.sigma_calibration(), 0.73) << "sigma calibration within 10 m";
  }
  for (const auto& [r0, r1] : std::vector<std::pair<double, double>>{{0, 5}, {5, 10}, {0, 10}}) {
    const BandMetrics& v = vl.Band(r0, r1);
    const BandMetrics& g = gr.Band(r0, r1);
    const std::string band = std::to_string(int(r0)) + "-" + std::to_string(int(r1)) + " m";
    EXPECT_LT(v.rms_m, g.rms_m) << "RMS, " << band;
    EXPECT_LT(v.p95_m, g.p95_m) << "95th percentile, " << band;
    EXPECT_LT(v.max_m, g.max_m) << "maximum, " << band;
    EXPECT_GT(v.completeness(), g.completeness()) << "completeness, " << band;
    EXPECT_GT(v.occlusion(), g.occlusion()) << "occlusion correctness, " << band;
  }
}

// The posting of the pipeline's default, 2 cm, is finer than the points' spacing along range
// beyond about 4 m at 256 px (1.6 mrad a pixel, 1.5 m mast); 5 cm is about their spacing at 7 m.
class DemAccuracyPosting : public ::testing::TestWithParam<double> {};

TEST_P(DemAccuracyPosting, TrueDisparities) {
  const Acquisition& a = Acquire(Seed());
  ASSERT_FALSE(a.true_pairs.empty());
  const terrain::DemGrid grid = EvalGrid(GetParam());
  const auto t0 = std::chrono::steady_clock::now();
  const terrain::SiteDem vl = RayCastDem(a.true_pairs, grid, {}, Backend::kCpu);
  const auto t1 = std::chrono::steady_clock::now();
  const terrain::SiteDem gr = GridPointsDem(a.true_pairs, grid);
  const auto t2 = std::chrono::steady_clock::now();
  const DemMetrics mv = dem_eval::EvaluateDem(vl, a.truth), mg = dem_eval::EvaluateDem(gr, a.truth);
  char what[200];
  std::snprintf(what, sizeof(what),
                "seed %llu, %d px, true disparities and poses, posting %.3f m (%dx%d); ray cast "
                "%.1f s, gridding %.1f s",
                static_cast<unsigned long long>(Seed()), kImageSizePx, grid.posting_m, grid.width,
                grid.height, std::chrono::duration<double>(t1 - t0).count(),
                std::chrono::duration<double>(t2 - t1).count());
  PrintTables(what, mv, mg);
  // True disparities carry no matching error, so a sigma from disparity_sigma_px says nothing
  // here: the calibration is asserted on the matcher's disparities below.
  ExpectTargets(mv, mg, /*check_sigma=*/false);
}

// The pipeline at its default posting, 2 cm (stereo dominates its time: one posting only).
TEST(DemAccuracy, PipelineFromImagesWithTheTrueHead) {
  const Acquisition& a = Acquire(Seed());
  ASSERT_FALSE(a.true_pairs.empty());
  const DatasetManifest manifest = ReadDatasetManifest(a.dir);
  const DatasetPanTiltHead true_head =
      HeadModelFromJsonText(a.truth_json.at("head").dump(), a.dir + "/truth.json");
  LanderDemOptions o;
  o.posting_m = 0.02;
  o.bounds_m = {-kEvalHalfSideM, -kEvalHalfSideM, kEvalHalfSideM, kEvalHalfSideM};
  o.max_range_m = kMaxRangeM;
  std::map<DemMethod, DemMetrics> m;
  std::string timings;
  for (DemMethod method : {DemMethod::kVerticalLine, DemMethod::kGridding}) {
    o.method = method;
    const LanderDemPlan plan = PlanLanderDem(manifest, true_head, o);
    const auto t0 = std::chrono::steady_clock::now();
    const LanderDemResult r = ComputeLanderDem(manifest, plan, o, Backend::kCpu);
    timings += std::string(" ") + std::string(DemMethodName(method)) + " " +
               std::to_string(
                   std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()) +
               " s";
    m[method] = dem_eval::EvaluateDem(r.dem, a.truth);
  }
  char what[200];
  std::snprintf(
      what, sizeof(what), "seed %llu, %d px, pipeline from images, true head, posting %.3f m;%s",
      static_cast<unsigned long long>(Seed()), kImageSizePx, o.posting_m, timings.c_str());
  PrintTables(what, m[DemMethod::kVerticalLine], m[DemMethod::kGridding]);
  ExpectTargets(m[DemMethod::kVerticalLine], m[DemMethod::kGridding], /*check_sigma=*/true);
}

INSTANTIATE_TEST_SUITE_P(Postings, DemAccuracyPosting, ::testing::Values(0.05, 0.02));

}  // namespace
}  // namespace terranav::site
