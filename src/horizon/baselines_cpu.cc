// Baseline horizon detectors for the accuracy comparison (detect_baselines.h).
#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>

#include "horizon/internal/detect_stages.h"
#include "terranav/horizon/detect_baselines.h"

namespace terranav::horizon {

std::vector<int> GradientBaselineHorizon(ImageView<const uint8_t> grey) {
  TN_CHECK(!grey.empty() && grey.channels() == 1, InvalidArgument,
           "GradientBaselineHorizon: need a non-empty grey image");
  const int w = grey.width(), h = grey.height();
  std::vector<int> rows(w, 0);
  if (h < 2) return rows;
  std::vector<int> best(w, -1);
  for (int y = 1; y < h; ++y) {
    const uint8_t* a = grey.row(y - 1);
    const uint8_t* b = grey.row(y);
    for (int x = 0; x < w; ++x) {
      const int g = std::abs(static_cast<int>(b[x]) - static_cast<int>(a[x]));
      if (g > best[x]) {
        best[x] = g;
        rows[x] = y;
      }
    }
  }
  return rows;
}

int OtsuThreshold(const std::array<double, 256>& hist) {
  double n = 0, sum = 0;
  for (int i = 0; i < 256; ++i) {
    n += hist[i];
    sum += i * hist[i];
  }
  double w0 = 0, sum0 = 0, best = -1;
  int threshold = 0;
  for (int t = 0; t < 256; ++t) {  // class 0: values <= t
    w0 += hist[t];
    sum0 += t * hist[t];
    if (w0 == 0 || w0 == n) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / (n - w0);
    const double between = w0 * (n - w0) * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      threshold = t;
    }
  }
  return threshold;
}

namespace {
int OtsuThresholdOfImage(ImageView<const uint8_t> grey) {
  std::array<double, 256> hist{};
  for (int y = 0; y < grey.height(); ++y) {
    for (int x = 0; x < grey.width(); ++x) hist[grey(x, y)] += 1;
  }
  return OtsuThreshold(hist);
}
}  // namespace

std::vector<int> OtsuBaselineHorizon(ImageView<const uint8_t> grey) {
  TN_CHECK(!grey.empty() && grey.channels() == 1, InvalidArgument,
           "OtsuBaselineHorizon: need a non-empty grey image");
  const int w = grey.width(), h = grey.height();
  const int t = OtsuThresholdOfImage(grey);
  // Sky polarity: the class that holds most of the top row.
  int bright_top = 0;
  for (int x = 0; x < w; ++x) bright_top += grey(x, 0) > t ? 1 : 0;
  const bool sky_bright = 2 * bright_top >= w;
  std::vector<uint8_t> sky(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      sky[static_cast<size_t>(y) * w + x] = ((grey(x, y) > t) == sky_bright);
  }
  // Largest 4-connected sky region (iterative flood fill).
  std::vector<int> label(sky.size(), -1);
  std::vector<int> stack;
  int best_label = -1;
  size_t best_size = 0;
  int next = 0;
  for (size_t start = 0; start < sky.size(); ++start) {
    if (!sky[start] || label[start] >= 0) continue;
    size_t size = 0;
    stack.push_back(static_cast<int>(start));
    label[start] = next;
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      ++size;
      const int px = p % w, py = p / w;
      const int nb[4][2] = {{px - 1, py}, {px + 1, py}, {px, py - 1}, {px, py + 1}};
      for (const auto& q : nb) {
        if (q[0] < 0 || q[0] >= w || q[1] < 0 || q[1] >= h) continue;
        const int qi = q[1] * w + q[0];
        if (sky[qi] && label[qi] < 0) {
          label[qi] = next;
          stack.push_back(qi);
        }
      }
    }
    if (size > best_size) {
      best_size = size;
      best_label = next;
    }
    ++next;
  }
  std::vector<int> rows(w, 0);
  for (int x = 0; x < w; ++x) {
    int y = 0;
    while (y < h && label[static_cast<size_t>(y) * w + x] == best_label && best_label >= 0) ++y;
    rows[x] = y;
  }
  return rows;
}

}  // namespace terranav::horizon
