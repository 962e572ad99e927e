// Viterbi (Viterbi 1967) over image columns for the one-transition horizon model of Nefian et
// al. 2019: state k of column j is its first ground row, k in [0, H] (0: no sky, H: no ground);
// the column score of state k is prefix(j, k) = sum_{i<k} llr(i, j) (sky-minus-ground
// log-likelihood ratio), computed once per column with prefix sums (O(H) per column).
// Transitions: free when |k - l| <= N (the paper's P = 1/N inside the band is the same constant
// for every path and drops out); into or out of the states 0 and H from any row at a cost of
// switch_penalty; otherwise impossible. The band maximum comes from running maxima over windows
// doubling in length, so the whole search is O(W * H log N) in vectorised passes (the log N of
// the doubling costs less than the branches of a monotone deque, which is O(W * H)).
#pragma once

#include <vector>

#include "terranav/core/image.h"

namespace terranav::horizon {

struct ViterbiResult {
  std::vector<int> rows;  // per column, the state k of the best path
  double score = 0;       // its total log-likelihood (sum of column scores minus penalties)
};

// prefix: width = number of columns W, height = H + 1 states, prefix(j, k) as above (any stride).
// Throws InvalidArgument when prefix is empty, max_jump_px < 1 or switch_penalty < 0. Ties go to
// the smallest row.
ViterbiResult ViterbiHorizon(ImageView<const float> prefix, int max_jump_px, double switch_penalty);

}  // namespace terranav::horizon
