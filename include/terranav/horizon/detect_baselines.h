// Two simple horizon detectors that the Bayesian/Viterbi detector (detect.h) is held against in
// the accuracy tests: (1) per column, the row of the largest vertical intensity gradient;
// (2) Otsu's threshold (Otsu 1979) and the largest 4-connected sky region. Both return, per
// column, the first ground row in [0, H] (the convention of HorizonDetectionResult::rows_int).
#pragma once

#include <cstdint>
#include <vector>

#include "terranav/core/image.h"

namespace terranav::horizon {

// Row r in [1, H-1] maximising |I(r, j) - I(r-1, j)| (first maximum); 0 for a one-row image.
std::vector<int> GradientBaselineHorizon(ImageView<const uint8_t> grey);

// Otsu threshold on the grey histogram; sky is the class that holds the brighter mean of the
// top image row (so dark skies are not handed to the ground), the largest 4-connected sky region
// is kept, and each column's row is the first row from the top not in that region.
std::vector<int> OtsuBaselineHorizon(ImageView<const uint8_t> grey);

}  // namespace terranav::horizon
