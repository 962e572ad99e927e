// Viterbi over columns with a band of +-N rows, O(W * H) by a monotone-deque sliding maximum
// (viterbi.h).
#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "terranav/horizon/viterbi.h"

namespace terranav::horizon {

namespace {

// Back pointers are 16-bit where the states fit (half the memory traffic of the W x (H + 1)
// table), and never zero-filled: every entry is written before it is read.
template <typename Back>
ViterbiResult Run(ImageView<const float> prefix, int max_jump_px, double switch_penalty);

}  // namespace

ViterbiResult ViterbiHorizon(ImageView<const float> prefix, int max_jump_px, double switch_penalty) {
  TN_CHECK(!prefix.empty() && prefix.channels() == 1, InvalidArgument,
           "ViterbiHorizon: prefix must be a non-empty one-channel image, got "
               << prefix.width() << "x" << prefix.height());
  TN_CHECK(max_jump_px >= 1, InvalidArgument,
           "ViterbiHorizon.max_jump_px=" << max_jump_px << ": must be >= 1");
  TN_CHECK(switch_penalty >= 0, InvalidArgument,
           "ViterbiHorizon.switch_penalty=" << switch_penalty << ": must be >= 0");
  if (prefix.height() <= std::numeric_limits<int16_t>::max()) {
    return Run<int16_t>(prefix, max_jump_px, switch_penalty);
  }
  return Run<int32_t>(prefix, max_jump_px, switch_penalty);
}

namespace {

template <typename Back>
ViterbiResult Run(ImageView<const float> prefix, int max_jump_px, double switch_penalty) {
  const int w = prefix.width();
  const int s = prefix.height();  // states 0..H
  const int top = s - 1;          // state H: no ground
  const int n = max_jump_px;
  // Sums over up to thousands of columns of scores up to thousands: double keeps ties honest.
  std::vector<double> prev(s), cur(s);
  std::unique_ptr<Back[]> back(new Back[static_cast<size_t>(w) * s]);
  std::vector<int> dq(s);
  for (int k = 0; k < s; ++k) prev[k] = prefix(0, k);
  for (int j = 1; j < w; ++j) {
    int best_l = 0;
    for (int l = 1; l < s; ++l) {
      if (prev[l] > prev[best_l]) best_l = l;
    }
    const double from_any = prev[best_l] - switch_penalty;
    const double from_none = prev[0] - switch_penalty;   // leaving a no-sky column
    const double from_all = prev[top] - switch_penalty;  // leaving a no-ground column
    Back* bp = back.get() + static_cast<size_t>(j) * s;
    int head = 0, tail = 0;  // dq[head, tail): indices with decreasing prev, smallest first on ties
    auto push = [&](int l) {
      while (tail > head && prev[dq[tail - 1]] < prev[l]) --tail;
      dq[tail++] = l;
    };
    for (int l = 0; l < n && l < s; ++l) push(l);
    for (int k = 0; k < s; ++k) {
      if (k + n < s) push(k + n);
      while (dq[head] < k - n) ++head;
      int arg = dq[head];
      double best = prev[arg];
      if ((k == 0 || k == top) && from_any > best) {
        best = from_any;
        arg = best_l;
      }
      if (from_none > best) {
        best = from_none;
        arg = 0;
      }
      if (from_all > best) {
        best = from_all;
        arg = top;
      }
      cur[k] = best + prefix(j, k);
      bp[k] = static_cast<Back>(arg);
    }
    prev.swap(cur);
  }
  ViterbiResult result;
  result.rows.assign(w, 0);
  int k = 0;
  for (int l = 1; l < s; ++l) {
    if (prev[l] > prev[k]) k = l;
  }
  result.score = prev[k];
  for (int j = w - 1; j >= 0; --j) {
    result.rows[j] = k;
    if (j > 0) k = back[static_cast<size_t>(j) * s + k];
  }
  return result;
}

}  // namespace

}  // namespace terranav::horizon
