// Accuracy of horizon detection on virtual pinhole views cut from the two real Stellarium
// panoramas (Mars, Spirit at Husband Hill; Grossmugl, Austria), the alpha matte's half-coverage
// crossing being the sub-pixel truth (eval.h), against the two baselines of detect_baselines.h.
// Each data set has a development set of views (the seeds the detector's defaults were chosen
// on) and a test set of other seeds, on which the bounds are asserted (eval.h, DevSetRequested).
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "horizon/eval.h"
#include "horizon/scenes.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/detect_baselines.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::horizon::testing {
namespace {

struct PanoSet {
  const char* folder;
  SkyStyle sky;
  const char* label;
  double pitch_lo, pitch_hi;  // keeps the panorama's horizon inside the view
  uint32_t dev_seed, test_seed;
  AccuracyBounds bounds;  // on the test set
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
    const int h = v.grey.height();
    m.viterbi.Add(RowsOf(r.curve), v.truth_row_px, h);
    m.gradient.Add(RowsFromFirstGround(GradientBaselineHorizon(v.grey.view())), v.truth_row_px, h);
    m.otsu.Add(RowsFromFirstGround(OtsuBaselineHorizon(v.grey.view())), v.truth_row_px, h);
    EXPECT_TRUE(r.success) << v.name << ": " << HorizonTerminationName(r.termination);
  }
  return m;
}

// One test per data set, so that a failure names it. 12 views each, 320x240, seeds fixed.
void CheckSet(const PanoSet& set) {
  TN_REQUIRE_DATA_DIR();
  const Panorama pano = LoadStellariumPanorama(set.folder);
  const bool dev = DevSetRequested();
  const MethodStats m = Evaluate(pano, set, 12, dev ? set.dev_seed : set.test_seed);
  const std::string label = std::string(set.label) + (dev ? " [dev]" : " [test]");
  PrintHeader();
  PrintSet(label, m);
  if (!dev) ExpectWithinBounds(label, m, set.bounds);
}

// Bounds on the test views, from the development views' figures by one rule (the same for every
// set): mean |error| <= 2 dev + 0.25 px, p95 <= 2 dev + 1 px, share within 2 px >= dev - 8
// points, |bias| <= kHorizonMaxBiasPx where the development set meets it, else 2 |dev bias|
// (the sets that miss the target; README.md "Horizon detection" says why). Grossmugl over black
// from its development figures with the black-sky sub-pixel rules (-0.15 px bias, 0.18 mean,
// 0.49 p95, 99.74 %); the other three from their development figures before the views' edge
// pixels were composited with premultiplied alpha (their development figures are within 0.08 px
// of those since, the same or better).
using ::terranav::testing::kHorizonMaxBiasPx;

TEST(HorizonDetectRealdata, MarsFileSky) {
  CheckSet({"stellarium-mars-spirit-husband-hill",
            SkyStyle::kFile,
            "mars, file sky",
            -12,
            12,
            200,
            1200,
            {1.73, 3.78, 0.91, 1.48}});
}
TEST(HorizonDetectRealdata, MarsBrightSky) {
  CheckSet({"stellarium-mars-spirit-husband-hill",
            SkyStyle::kBrightGradient,
            "mars, bright sky",
            -12,
            12,
            300,
            1300,
            {0.61, 1.64, 0.92, kHorizonMaxBiasPx}});
}
TEST(HorizonDetectRealdata, GrossmuglFileSkyBlack) {
  CheckSet({"stellarium-earth-grossmugl",
            SkyStyle::kFile,
            "grossmugl, file sky (black)",
            -8,
            14,
            400,
            1400,
            {0.61, 1.98, 0.917, kHorizonMaxBiasPx}});
}
TEST(HorizonDetectRealdata, GrossmuglBrightSky) {
  CheckSet({"stellarium-earth-grossmugl",
            SkyStyle::kBrightGradient,
            "grossmugl, bright sky",
            -8,
            14,
            500,
            1500,
            {0.47, 1.66, 0.919, kHorizonMaxBiasPx}});
}

}  // namespace
}  // namespace terranav::horizon::testing
