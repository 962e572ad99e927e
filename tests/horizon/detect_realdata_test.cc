// Accuracy of horizon detection on virtual pinhole views cut from the two real Stellarium
// panoramas (Mars, Spirit at Husband Hill; Grossmugl, Austria), the alpha mask's horizon being
// the ground truth, against the two baselines of detect_baselines.h.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "horizon/eval.h"
#include "horizon/scenes.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/detect_baselines.h"
#include "testing/data.h"

namespace terranav::horizon::testing {
namespace {

struct PanoSet {
  const char* folder;
  SkyStyle sky;
  const char* label;
  double pitch_lo, pitch_hi;  // keeps the panorama's horizon inside the view
};

MethodStats Evaluate(const Panorama& pano, const PanoSet& set, int views, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> az(0, 360), pitch(set.pitch_lo, set.pitch_hi),
      roll(-15, 15), fov(50, 66);
  auto detector = HorizonDetector::Create({}, Backend::kCpu);
  MethodStats m;
  for (int i = 0; i < views; ++i) {
    ViewSpec spec{az(rng), pitch(rng), roll(rng), fov(rng), 320, 240, set.sky, seed + i, 2.0};
    const TruthView v = RenderPanoramaView(pano, spec);
    const HorizonDetectionResult r = detector->Detect(v.grey.view());
    m.viterbi.Add(r.rows_int, v.truth_row);
    m.gradient.Add(GradientBaselineHorizon(v.grey.view()), v.truth_row);
    m.otsu.Add(OtsuBaselineHorizon(v.grey.view()), v.truth_row);
    EXPECT_TRUE(r.success) << v.name << ": " << HorizonTerminationName(r.termination);
  }
  return m;
}

// One test per data set, so that a failure names it. 12 views each, 320x240, seeds fixed.
void CheckSet(const PanoSet& set, uint32_t seed) {
  TN_REQUIRE_DATA_DIR();
  const Panorama pano = LoadStellariumPanorama(set.folder);
  const MethodStats m = Evaluate(pano, set, 12, seed);
  PrintHeader();
  PrintSet(set.label, m);
  EXPECT_LT(m.viterbi.Mean(), m.gradient.Mean()) << set.label;
  EXPECT_LT(m.viterbi.Mean(), m.otsu.Mean()) << set.label;
  EXPECT_GE(m.viterbi.ShareWithin(2), m.gradient.ShareWithin(2))
      << set.label;  // ties at 100 % happen
  EXPECT_GE(m.viterbi.ShareWithin(2), m.otsu.ShareWithin(2)) << set.label;
}

TEST(HorizonDetectRealdata, MarsFileSky) {
  CheckSet({"stellarium-mars-spirit-husband-hill", SkyStyle::kFile, "mars, file sky", -12, 12},
           200);
}
TEST(HorizonDetectRealdata, MarsBrightSky) {
  CheckSet({"stellarium-mars-spirit-husband-hill", SkyStyle::kBrightGradient, "mars, bright sky",
            -12, 12},
           300);
}
TEST(HorizonDetectRealdata, GrossmuglFileSkyBlack) {
  CheckSet({"stellarium-earth-grossmugl", SkyStyle::kFile, "grossmugl, file sky (black)", -8, 14},
           400);
}
TEST(HorizonDetectRealdata, GrossmuglBrightSky) {
  CheckSet(
      {"stellarium-earth-grossmugl", SkyStyle::kBrightGradient, "grossmugl, bright sky", -8, 14},
      500);
}

}  // namespace
}  // namespace terranav::horizon::testing
