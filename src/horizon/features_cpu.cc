// Edge-count feature (features.h): 3x3 Sobel edges counted in a 7x7 window with running sums.
#include <algorithm>
#include <cstdlib>
#include <vector>

#include "horizon/internal/detect_stages.h"
#include "terranav/horizon/features.h"

namespace terranav::horizon {

void ComputeEdgeCountReference(ImageView<const uint8_t> grey, int edge_threshold,
                               ImageView<uint8_t> edge_count) {
  CheckSameSize(grey, edge_count, "ComputeEdgeCountReference(grey, edge_count)");
  TN_CHECK(!grey.empty(), InvalidArgument, "ComputeEdgeCountReference: empty image");
  TN_CHECK(grey.channels() == 1 && edge_count.channels() == 1, InvalidArgument,
           "ComputeEdgeCountReference: images must have one channel");
  TN_CHECK(edge_threshold >= 1, InvalidArgument,
           "ComputeEdgeCountReference.edge_threshold=" << edge_threshold << ": must be >= 1");
  const int w = grey.width(), h = grey.height();
  constexpr int r = kEdgeWindow / 2;
  // 1. Edge pixels (0/1), Sobel with clamp-to-edge.
  std::vector<uint8_t> edge(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const uint8_t* up = grey.row(std::max(y - 1, 0));
    const uint8_t* mid = grey.row(y);
    const uint8_t* dn = grey.row(std::min(y + 1, h - 1));
    uint8_t* e = edge.data() + static_cast<size_t>(y) * w;
    for (int x = 0; x < w; ++x) {
      const int xl = std::max(x - 1, 0), xr = std::min(x + 1, w - 1);
      const int gx = (up[xr] + 2 * mid[xr] + dn[xr]) - (up[xl] + 2 * mid[xl] + dn[xl]);
      const int gy = (dn[xl] + 2 * dn[x] + dn[xr]) - (up[xl] + 2 * up[x] + up[xr]);
      e[x] = (std::abs(gx) + std::abs(gy) >= edge_threshold) ? 1 : 0;
    }
  }
  // 2. Horizontal 7-sums with clamped indices, as a running sum (add the entering sample,
  //    subtract the leaving one; both clamped).
  std::vector<uint8_t> hsum(static_cast<size_t>(w) * h);
  for (int y = 0; y < h; ++y) {
    const uint8_t* e = edge.data() + static_cast<size_t>(y) * w;
    uint8_t* o = hsum.data() + static_cast<size_t>(y) * w;
    int s = 0;
    for (int d = -r; d <= r; ++d) s += e[std::clamp(d, 0, w - 1)];
    o[0] = static_cast<uint8_t>(s);
    for (int x = 1; x < w; ++x) {
      s += e[std::min(x + r, w - 1)] - e[std::max(x - r - 1, 0)];
      o[x] = static_cast<uint8_t>(s);
    }
  }
  // 3. Vertical 7-sums of the horizontal sums, running over rows for all columns at once.
  std::vector<int> col(w, 0);
  for (int d = -r; d <= r; ++d) {
    const uint8_t* hr = hsum.data() + static_cast<size_t>(std::clamp(d, 0, h - 1)) * w;
    for (int x = 0; x < w; ++x) col[x] += hr[x];
  }
  for (int y = 0; y < h; ++y) {
    if (y > 0) {
      const uint8_t* add = hsum.data() + static_cast<size_t>(std::min(y + r, h - 1)) * w;
      const uint8_t* sub = hsum.data() + static_cast<size_t>(std::max(y - r - 1, 0)) * w;
      for (int x = 0; x < w; ++x) col[x] += add[x] - sub[x];
    }
    uint8_t* o = edge_count.row(y);
    for (int x = 0; x < w; ++x) o[x] = static_cast<uint8_t>(col[x]);
  }
}

namespace ref {
void EdgeCount(ImageView<const uint8_t> grey, int edge_threshold, ImageView<uint8_t> edge_count) {
  ComputeEdgeCountReference(grey, edge_threshold, edge_count);
}
}  // namespace ref

namespace fast {

void EdgeCount(ImageView<const uint8_t> grey, int edge_threshold, ImageView<uint8_t> edge_count) {
  CheckSameSize(grey, edge_count, "fast::EdgeCount(grey, edge_count)");
  TN_CHECK(!grey.empty(), InvalidArgument, "fast::EdgeCount: empty image");
  TN_CHECK(grey.channels() == 1 && edge_count.channels() == 1, InvalidArgument,
           "fast::EdgeCount: images must have one channel");
  TN_CHECK(edge_threshold >= 1, InvalidArgument,
           "fast::EdgeCount.edge_threshold=" << edge_threshold << ": must be >= 1");
  const int w = grey.width(), h = grey.height();
  constexpr int r = kEdgeWindow / 2;
  if (w < 2 * r + 2) {  // too narrow for the interior loops: the reference is as fast here
    ComputeEdgeCountReference(grey, edge_threshold, edge_count);
    return;
  }
  // 1. Edge pixels and their horizontal 7-sums, row by row; 2. vertical 7-sums as running sums.
  std::vector<uint8_t> hsum(static_cast<size_t>(w) * h);
  std::vector<uint8_t> e(w);
  for (int y = 0; y < h; ++y) {
    const uint8_t* up = grey.row(std::max(y - 1, 0));
    const uint8_t* mid = grey.row(y);
    const uint8_t* dn = grey.row(std::min(y + 1, h - 1));
    auto edge_at = [&](int x) {
      const int xl = std::max(x - 1, 0), xr = std::min(x + 1, w - 1);
      const int gx = (up[xr] + 2 * mid[xr] + dn[xr]) - (up[xl] + 2 * mid[xl] + dn[xl]);
      const int gy = (dn[xl] + 2 * dn[x] + dn[xr]) - (up[xl] + 2 * up[x] + up[xr]);
      return static_cast<uint8_t>(std::abs(gx) + std::abs(gy) >= edge_threshold ? 1 : 0);
    };
    e[0] = edge_at(0);
    for (int x = 1; x < w - 1; ++x) {
      const int gx =
          (up[x + 1] + 2 * mid[x + 1] + dn[x + 1]) - (up[x - 1] + 2 * mid[x - 1] + dn[x - 1]);
      const int gy = (dn[x - 1] + 2 * dn[x] + dn[x + 1]) - (up[x - 1] + 2 * up[x] + up[x + 1]);
      e[x] = static_cast<uint8_t>(std::abs(gx) + std::abs(gy) >= edge_threshold ? 1 : 0);
    }
    e[w - 1] = edge_at(w - 1);
    uint8_t* o = hsum.data() + static_cast<size_t>(y) * w;
    auto clamped_sum = [&](int x) {
      int s = 0;
      for (int d = -r; d <= r; ++d) s += e[std::clamp(x + d, 0, w - 1)];
      return static_cast<uint8_t>(s);
    };
    for (int x = 0; x < r; ++x) o[x] = clamped_sum(x);
    for (int x = r; x < w - r; ++x) {
      o[x] = static_cast<uint8_t>(e[x - 3] + e[x - 2] + e[x - 1] + e[x] + e[x + 1] + e[x + 2] +
                                  e[x + 3]);
    }
    for (int x = w - r; x < w; ++x) o[x] = clamped_sum(x);
  }
  std::vector<uint16_t> col(w, 0);
  for (int d = -r; d <= r; ++d) {
    const uint8_t* hr = hsum.data() + static_cast<size_t>(std::clamp(d, 0, h - 1)) * w;
    for (int x = 0; x < w; ++x) col[x] = static_cast<uint16_t>(col[x] + hr[x]);
  }
  for (int y = 0; y < h; ++y) {
    if (y > 0) {
      const uint8_t* add = hsum.data() + static_cast<size_t>(std::min(y + r, h - 1)) * w;
      const uint8_t* sub = hsum.data() + static_cast<size_t>(std::max(y - r - 1, 0)) * w;
      for (int x = 0; x < w; ++x) col[x] = static_cast<uint16_t>(col[x] + add[x] - sub[x]);
    }
    uint8_t* o = edge_count.row(y);
    for (int x = 0; x < w; ++x) o[x] = static_cast<uint8_t>(col[x]);
  }
}

}  // namespace fast

}  // namespace terranav::horizon
