// Accuracy of horizon detection on synthetic views ray-cast over a generated heightfield
// (tests/horizon/scenes.cc: sun from low to high with cast shadows; black, clear, dusty and hazy
// skies, the last two brighter than much of the ground), against the two baselines.
#include <gtest/gtest.h>

#include <cstdio>

#include "horizon/eval.h"
#include "horizon/scenes.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/detect_baselines.h"

namespace terranav::horizon::testing {
namespace {

// One test per sky, so that a failure names it: 8 views each (sun elevation 5, 20, 45, 70
// degrees, two view azimuths), 256x192.
void CheckSky(SynthSky sky) {
  auto detector = HorizonDetector::Create({}, Backend::kCpu);
  MethodStats m;
  int views = 0;
  for (double sun_el : {5.0, 20.0, 45.0, 70.0}) {
    for (double view_az : {30.0, 200.0}) {
      SynthSpec spec{sky, sun_el, 120.0, view_az + sun_el, -2.0 + 0.05 * sun_el, 3.0};
      spec.seed = static_cast<uint32_t>(views + 1);
      const TruthView v = RenderSyntheticView(spec);
      const HorizonDetectionResult r = detector->Detect(v.grey.view());
      m.viterbi.Add(r.rows_int, v.truth_row);
      m.gradient.Add(GradientBaselineHorizon(v.grey.view()), v.truth_row);
      m.otsu.Add(OtsuBaselineHorizon(v.grey.view()), v.truth_row);
      EXPECT_TRUE(r.success) << v.name << ": " << HorizonTerminationName(r.termination);
      ++views;
    }
  }
  const std::string label = std::string("synthetic, ") + SynthSkyName(sky) + " sky";
  PrintHeader();
  PrintSet(label, m);
  EXPECT_LT(m.viterbi.Mean(), m.gradient.Mean()) << label;
  EXPECT_LT(m.viterbi.Mean(), m.otsu.Mean()) << label;
  EXPECT_GE(m.viterbi.ShareWithin(2), m.gradient.ShareWithin(2)) << label;  // ties at 100 % happen
  EXPECT_GE(m.viterbi.ShareWithin(2), m.otsu.ShareWithin(2)) << label;
}

TEST(HorizonDetectAccuracy, BlackSky) { CheckSky(SynthSky::kBlack); }
TEST(HorizonDetectAccuracy, ClearSky) { CheckSky(SynthSky::kClear); }
TEST(HorizonDetectAccuracy, DustySky) { CheckSky(SynthSky::kDusty); }
TEST(HorizonDetectAccuracy, HazySky) { CheckSky(SynthSky::kHazy); }

}  // namespace
}  // namespace terranav::horizon::testing
