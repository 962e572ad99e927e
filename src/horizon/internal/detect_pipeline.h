// The CPU stages of HorizonDetector::Detect (detect.cc), in the order it chains them around the
// dense stages (detect_dense.h); each is unit-tested on its own (detect_test.cc):
//  1. FitClassModel: the class model, by multi-start hard EM with one Gaussian per side, then
//     MAP-EM with two (clear/cloudy sky, lit/shadowed ground), on a decimated grid; with the
//     fallbacks of an image without a curve-based split (black image, all sky, all ground);
//  2. DescribeSky: is the sky brighter than the ground, is it black, its level and noise;
//  3. ApplySkyConnectivity / ApplyColumnSkyConnectivity: the sky prior on the prefix sums;
//  4. ViterbiHorizon (viterbi.h);
//  5. per column, RefineRowByIntensity and BlackSkyFallbackRow: the integer boundary;
//  6. HalfCoverageBoundary: the sub-pixel boundary;
//  7. confidence and the image-level decision (detect.cc).
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/core/thread_pool.h"
#include "terranav/horizon/detect.h"

namespace terranav::horizon {

struct ModelFit {
  SkyGroundModel model = SkyGroundModel::Prior();
  bool split_valid = false;       // sky and ground told apart
  bool black_image = false;       // modelled by the black-image fallback (Otsu classes)
  double image_edge_density = 0;  // mean over the image (the all-sky / all-ground decision)
  int median_curve_row = 0;       // [px] median row of the model's coarse curve
  double otsu_threshold_dn = 0;   // Otsu threshold of the detrended intensity (+ 0.5)
};
// Stage 1. edges: the edge counts of grey (features.h). pool runs the starting curves of the
// split selection in parallel (each start is independent; the choice among them is made in a
// fixed order afterwards, so the result does not depend on the number of threads); null: serial.
ModelFit FitClassModel(ImageView<const uint8_t> grey, ImageView<const uint8_t> edges,
                       const HorizonDetectorOptions& options, ThreadPool* pool);

struct SkyLevels {
  bool sky_brighter = false;  // the sky's mean detrended intensity above the ground's
  bool black_sky = false;     // darker than the ground and raw level <= black_sky_max_dn
  double mean_dn = 0;         // the sky classes' mean detrended intensity [DN]
  double sd_dn = 0;           // their mixture's standard deviation [DN]
  double raw_level_dn = 0;    // the sky's raw brightness at the median curve row [DN]
};
// Stage 2.
SkyLevels DescribeSky(const ModelFit& fit, int width, int height,
                      const HorizonDetectorOptions& options);

// Stage 3, on the column prefix sums (W x (H + 1)) in place; llr(x, y) = prefix(x, y + 1) -
// prefix(x, y). A pixel counts as sky evidence (llr > 0) only where a path of sky-like pixels
// reaches it from the top row moving down, left or right; elsewhere its evidence is removed.
void ApplySkyConnectivity(ImageView<float> prefix);
// Under a black sky: sky evidence only above each column's first ground-like pixel (llr <= 0)
// whose detrended intensity reaches ground_from_dn.
void ApplyColumnSkyConnectivity(ImageView<float> prefix, ImageView<const uint8_t> grey,
                                const SkyTrend& trend, double ground_from_dn);

// Stage 5. intensity_llr: per row of one column, the intensity-only sky-minus-ground
// log-likelihood ratio. Returns the first ground row k' within radius of k (k in (0, H)) that
// maximises sum_{i < k'} llr(i) - sum_{k' <= i} llr(i) over the rows within radius + reach of k,
// when it gains at least min_gain over k; else k.
int RefineRowByIntensity(const std::vector<float>& intensity_llr, int k, int radius, int reach,
                         double min_gain);
// Black sky: the first row of [from, to) whose intensity reaches ground_from_dn, if any.
std::optional<int> FirstRowAtOrAbove(const std::vector<double>& column, int from, int to,
                                     double ground_from_dn);

// Stage 6. column: one column's detrended intensity; k in (0, H): the integer first ground
// row. Returns the half-coverage boundary (HorizonDetectorOptions, "Sub-pixel boundary") in
// pixel-centre rows, or nothing where the two levels differ by less than the minimum contrast or
// the intensity does not cross their midpoint near k.
// black_sky: DescribeSky's verdict (HorizonDetectorOptions::subpixel_reread_levels_black_sky).
std::optional<double> HalfCoverageBoundary(const std::vector<double>& column, int k,
                                           const HorizonDetectorOptions& options,
                                           bool black_sky = false);

}  // namespace terranav::horizon
