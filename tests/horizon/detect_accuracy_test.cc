// Accuracy of horizon detection on synthetic views ray-cast over a generated heightfield
// (tests/horizon/scenes.cc: sun from low to high with cast shadows; black, clear, dusty and hazy
// skies, the last two brighter than much of the ground), against the two baselines. Truth: the
// half-coverage crossing of the binary matte (eval.h). The development views (terrain seed 7, view
// azimuths 30 and 200 degrees) are the ones the detector's defaults were chosen on; the bounds are
// asserted on the test views (terrain seed 8, view azimuths 110 and 290 degrees, other noise).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "horizon/eval.h"
#include "horizon/scenes.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/detect_baselines.h"
#include "testing/tolerances.h"

namespace terranav::horizon::testing {
namespace {

// One test per sky, so that a failure names it: 8 views each (sun elevation 5, 20, 45, 70
// degrees, two view azimuths), 256x192.
void CheckSky(SynthSky sky, const AccuracyBounds& bounds) {
  const bool dev = DevSetRequested();
  auto detector = HorizonDetector::Create({}, Backend::kCpu);
  MethodStats m;
  int views = 0, unscored = 0, invisible = 0, columns = 0;
  for (double sun_el : {5.0, 20.0, 45.0, 70.0}) {
    for (double view_az :
         dev ? std::vector<double>{30.0, 200.0} : std::vector<double>{110.0, 290.0}) {
      SynthSpec spec{sky, sun_el, 120.0, view_az + sun_el, -2.0 + 0.05 * sun_el, 3.0};
      spec.seed = static_cast<uint32_t>(views + (dev ? 1 : 101));
      spec.terrain_seed = dev ? 7 : 8;
      const TruthView v = RenderSyntheticView(spec);
      const HorizonDetectionResult r = detector->Detect(v.grey.view());
      const int h = v.grey.height();
      // Observability, as in detect_sim_accuracy_test.cc, from the noise-free view alone: a
      // column's horizon is visible when a pixel of its first 10 ground rows differs from the
      // mean of the 3 sky rows above by at least 4 noise sigmas (8 DN); invisible columns (terrain
      // in full shadow under a black sky, the sun low ahead) are scored for no method, and a view
      // with fewer than half of its columns visible is not scored at all.
      const std::vector<double> rows = RowsOf(r.curve);
      const std::vector<double> gradient =
          RowsFromFirstGround(GradientBaselineHorizon(v.grey.view()));
      const std::vector<double> otsu = RowsFromFirstGround(OtsuBaselineHorizon(v.grey.view()));
      std::vector<double> vt, vv, vg, vo;
      for (int x = 0; x < v.grey.width(); ++x) {
        const int t = v.truth_row[x];
        bool visible = true;
        if (t >= 3 && t < h) {
          const double sky_dn = (v.clean(x, t - 1) + v.clean(x, t - 2) + v.clean(x, t - 3)) / 3.0;
          visible = false;
          for (int y = t; y < std::min(h, t + 10) && !visible; ++y) {
            visible = std::abs(v.clean(x, y) - sky_dn) >= 8.0;
          }
        }
        if (!visible) continue;
        vt.push_back(v.truth_row_px[x]);
        vv.push_back(rows[x]);
        vg.push_back(gradient[x]);
        vo.push_back(otsu[x]);
      }
      ++views;
      if (2 * vt.size() < static_cast<size_t>(v.grey.width())) {
        ++unscored;
        std::printf("[ view     ] %s: horizon invisible in most columns, not scored\n",
                    v.name.c_str());
        continue;
      }
      invisible += v.grey.width() - static_cast<int>(vt.size());
      columns += v.grey.width();
      m.viterbi.Add(vv, vt, h);
      m.gradient.Add(vg, vt, h);
      m.otsu.Add(vo, vt, h);
      EXPECT_TRUE(r.success) << v.name << ": " << HorizonTerminationName(r.termination);
    }
  }
  const std::string label =
      std::string("synthetic, ") + SynthSkyName(sky) + " sky" + (dev ? " [dev]" : " [test]");
  std::printf("[ measured ] %s: %d of %d views not scored, %d of %d columns of the others\n",
              label.c_str(), unscored, views, invisible, columns);
  // The exclusion is for the dark corner of the sun sweep; most of the set must be scored.
  EXPECT_LE(unscored, views / 4) << label;
  EXPECT_LE(invisible, columns / 5) << label;
  PrintHeader();
  PrintSet(label, m);
  if (!dev) ExpectWithinBounds(label, m, bounds);
}

// Bounds on the test views, from the development views' figures by one rule (the same for every
// set): mean |error| <= 2 dev + 0.25 px, p95 <= 2 dev + 1 px, share within 2 px >= dev - 8
// points, |bias| <= kHorizonMaxBiasPx where the development set meets it, else 2 |dev bias|
// (the sets that miss the target; README.md "Horizon detection" says why).
using ::terranav::testing::kHorizonMaxBiasPx;

TEST(HorizonDetectAccuracy, BlackSky) { CheckSky(SynthSky::kBlack, {1.83, 9.0, 0.845, 1.32}); }
TEST(HorizonDetectAccuracy, ClearSky) { CheckSky(SynthSky::kClear, {0.95, 3.0, 0.903, 0.48}); }
TEST(HorizonDetectAccuracy, DustySky) {
  CheckSky(SynthSky::kDusty, {0.49, 1.8, 0.919, kHorizonMaxBiasPx});
}
TEST(HorizonDetectAccuracy, HazySky) { CheckSky(SynthSky::kHazy, {2.51, 11.72, 0.738, 2.18}); }

}  // namespace
}  // namespace terranav::horizon::testing
