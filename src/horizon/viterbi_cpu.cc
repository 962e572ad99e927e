// Viterbi over columns with a band of +-N rows, O(W * H) (viterbi.h). The band maximum of every
// row is found with branch-free, vectorisable passes: running maxima over windows doubling in
// length (1, 2, 4, ...), two of which cover the band [k - N, k + N]. No back pointers are kept:
// the forward pass stores every column's costs, and the backtrack recomputes the one argmax it
// needs per column, with the same comparisons (ties go to the smallest row).
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "terranav/horizon/viterbi.h"

namespace terranav::horizon {

namespace {

constexpr double kNone = -std::numeric_limits<double>::infinity();

// out[i] = max(a[i], b[i]) for i in [0, n): a loop the compiler vectorises.
inline void MaxOf(const double* __restrict a, const double* __restrict b, double* __restrict out,
                  int n) {
  for (int i = 0; i < n; ++i) out[i] = a[i] > b[i] ? a[i] : b[i];
}

}  // namespace

ViterbiResult ViterbiHorizon(ImageView<const float> prefix, int max_jump_px,
                             double switch_penalty) {
  TN_CHECK(!prefix.empty() && prefix.channels() == 1, InvalidArgument,
           "ViterbiHorizon: prefix must be a non-empty one-channel image, got "
               << prefix.width() << "x" << prefix.height());
  TN_CHECK(max_jump_px >= 1, InvalidArgument,
           "ViterbiHorizon.max_jump_px=" << max_jump_px << ": must be >= 1");
  TN_CHECK(switch_penalty >= 0, InvalidArgument,
           "ViterbiHorizon.switch_penalty=" << switch_penalty << ": must be >= 0");
  const int w = prefix.width();
  const int s = prefix.height();  // states 0..H
  const int top = s - 1;          // state H: no ground
  // A jump of s rows or more is no constraint: the band then spans every state.
  const int n = std::min(max_jump_px, s);
  const int band = 2 * n + 1;
  int span = 1;  // the largest power of two <= band
  while (2 * span <= band) span *= 2;
  const int len = s + 2 * n;  // the previous column's costs at [n, n + s), -inf around them
  // Sums over up to thousands of columns of scores up to thousands: double keeps ties honest.
  // Every column's costs, for the backtrack; each entry is written before it is read (no fill).
  std::unique_ptr<double[]> cost(new double[static_cast<size_t>(w) * s]);
  std::vector<double> padded(len, kNone), run(len), tmp(len), best_band(s);
  std::vector<int> best_row(w, 0);  // per column j >= 1: the best state of column j - 1
  double* c0 = cost.get();
  for (int k = 0; k < s; ++k) c0[k] = prefix(0, k);
  for (int j = 1; j < w; ++j) {
    const double* p = cost.get() + static_cast<size_t>(j - 1) * s;
    double* c = cost.get() + static_cast<size_t>(j) * s;
    std::copy(p, p + s, padded.begin() + n);
    // run[i] = max(padded[i, i + span)): doubling windows.
    std::copy(padded.begin(), padded.end(), run.begin());
    for (int width = 1; width < span; width *= 2) {
      MaxOf(run.data(), run.data() + width, tmp.data(), len - width);
      std::copy(tmp.begin(), tmp.begin() + (len - width), run.begin());
    }
    // The band [k - n, k + n] is padded [k, k + 2n] = [k, k + span) u [k + band - span, k + band).
    MaxOf(run.data(), run.data() + (band - span), best_band.data(), s);
    int best_l = 0;
    for (int l = 1; l < s; ++l) {
      if (p[l] > p[best_l]) best_l = l;
    }
    best_row[j] = best_l;
    const double from_any = p[best_l] - switch_penalty;
    const double from_none = p[0] - switch_penalty;   // leaving a no-sky column
    const double from_all = p[top] - switch_penalty;  // leaving a no-ground column
    const double from_switch = std::max(from_none, from_all);
    for (int k = 0; k < s; ++k) {
      const double b = best_band[k];
      c[k] = (b > from_switch ? b : from_switch) + prefix(j, k);
    }
    for (int k : {0, top}) {
      const double b = std::max({best_band[k], from_any, from_switch});
      c[k] = b + prefix(j, k);
    }
  }
  ViterbiResult result;
  result.rows.assign(w, 0);
  const double* last = cost.get() + static_cast<size_t>(w - 1) * s;
  int k = 0;
  for (int l = 1; l < s; ++l) {
    if (last[l] > last[k]) k = l;
  }
  result.score = last[k];
  for (int j = w - 1; j >= 0; --j) {
    result.rows[j] = k;
    if (j == 0) break;
    // The predecessor of (j, k), with the comparisons of the forward pass in the same order:
    // the band maximum (smallest row on ties), then leaving for k = 0 or H from the best row,
    // then leaving a no-sky, then a no-ground column.
    const double* p = cost.get() + static_cast<size_t>(j - 1) * s;
    const int lo = std::max(0, k - n), hi = std::min(top, k + n);
    int arg = lo;
    for (int l = lo + 1; l <= hi; ++l) {
      if (p[l] > p[arg]) arg = l;
    }
    double best = p[arg];
    if (k == 0 || k == top) {
      const int best_l = best_row[j];
      if (p[best_l] - switch_penalty > best) {
        best = p[best_l] - switch_penalty;
        arg = best_l;
      }
    }
    if (p[0] - switch_penalty > best) {
      best = p[0] - switch_penalty;
      arg = 0;
    }
    if (p[top] - switch_penalty > best) arg = top;
    k = arg;
  }
  return result;
}

}  // namespace terranav::horizon
