// Stage 1 grid A* (plan/internal/grid_astar.h).
#include "plan/internal/grid_astar.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "terranav/core/error.h"

namespace terranav::plan::internal {

namespace {
constexpr uint32_t kNotInHeap = 0xFFFFFFFFu;
constexpr uint32_t kClosed = 0xFFFFFFFEu;
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

void GridAStar::SiftUp(uint32_t pos) {
  const uint32_t node = heap_[pos];
  const double f = f_[node];
  while (pos > 0) {
    const uint32_t parent = (pos - 1) / 2;
    const uint32_t pn = heap_[parent];
    if (f_[pn] <= f) break;
    heap_[pos] = pn;
    heap_pos_[pn] = pos;
    pos = parent;
  }
  heap_[pos] = node;
  heap_pos_[node] = pos;
}

void GridAStar::SiftDown(uint32_t pos) {
  const uint32_t node = heap_[pos];
  const double f = f_[node];
  for (;;) {
    uint32_t child = 2 * pos + 1;
    if (child >= heap_size_) break;
    if (child + 1 < heap_size_ && f_[heap_[child + 1]] < f_[heap_[child]]) ++child;
    const uint32_t cn = heap_[child];
    if (f_[cn] >= f) break;
    heap_[pos] = cn;
    heap_pos_[cn] = pos;
    pos = child;
  }
  heap_[pos] = node;
  heap_pos_[node] = pos;
}

void GridAStar::HeapPush(uint32_t node) {
  heap_[heap_size_] = node;
  heap_pos_[node] = heap_size_;
  SiftUp(heap_size_++);
}

void GridAStar::HeapDecrease(uint32_t node) { SiftUp(heap_pos_[node]); }

uint32_t GridAStar::HeapPop() {
  const uint32_t top = heap_[0];
  --heap_size_;
  if (heap_size_ > 0) {
    heap_[0] = heap_[heap_size_];
    heap_pos_[heap_[0]] = 0;
    SiftDown(0);
  }
  heap_pos_[top] = kClosed;
  return top;
}

GridPathResult GridAStar::Search(ImageView<const float> cost, ImageView<const uint8_t> blocked,
                                 Eigen::Vector2i start, Eigen::Vector2i goal,
                                 Connectivity connectivity) {
  const int w = cost.width(), h = cost.height();
  TN_CHECK(blocked.width() == w && blocked.height() == h, InvalidArgument,
           "GridAStar: blocked mask " << blocked.width() << "x" << blocked.height()
                                      << " differs from the cost grid " << w << "x" << h);
  auto inside = [&](const Eigen::Vector2i& p) {
    return p.x() >= 0 && p.y() >= 0 && p.x() < w && p.y() < h;
  };
  TN_CHECK(inside(start) && inside(goal), InvalidArgument,
           "GridAStar: start or goal outside the " << w << "x" << h << " grid");
  const size_t n = static_cast<size_t>(w) * h;
  if (g_.size() < n) {
    g_.resize(n);
    f_.resize(n);
    parent_.resize(n);
    heap_.resize(n);
    heap_pos_.resize(n);
  }
  std::fill_n(g_.begin(), n, kInf);
  std::fill_n(heap_pos_.begin(), n, kNotInHeap);
  heap_size_ = 0;
  GridPathResult res;
  if (blocked(start.x(), start.y()) || blocked(goal.x(), goal.y())) return res;
  // The heuristic's scale: the smallest passable cell cost (every edge costs at least its
  // length times that), so the octile (Manhattan) distance times it never overestimates.
  double cmin = kInf;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!blocked(x, y)) cmin = std::min(cmin, static_cast<double>(cost(x, y)));
    }
  }
  const bool eight = connectivity == Connectivity::k8;
  const int gx = goal.x(), gy = goal.y();
  auto heuristic = [&](int x, int y) {
    const double dx = std::abs(x - gx), dy = std::abs(y - gy);
    if (!eight) return cmin * (dx + dy);
    return cmin * (std::max(dx, dy) + (std::sqrt(2.0) - 1) * std::min(dx, dy));
  };
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  const double kLen[8] = {
      1, 1, 1, 1, std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0), std::sqrt(2.0)};
  const int num_moves = eight ? 8 : 4;
  const uint32_t s = static_cast<uint32_t>(start.y()) * w + start.x();
  const uint32_t t = static_cast<uint32_t>(gy) * w + gx;
  g_[s] = 0;
  f_[s] = heuristic(start.x(), start.y());
  parent_[s] = s;
  HeapPush(s);
  while (heap_size_ > 0) {
    const uint32_t u = HeapPop();
    ++res.expanded;
    if (u == t) break;
    const int ux = static_cast<int>(u % w), uy = static_cast<int>(u / w);
    const double cu = cost(ux, uy);
    const double gu = g_[u];
    for (int k = 0; k < num_moves; ++k) {
      const int vx = ux + kDx[k], vy = uy + kDy[k];
      if (vx < 0 || vy < 0 || vx >= w || vy >= h || blocked(vx, vy)) continue;
      const uint32_t v = static_cast<uint32_t>(vy) * w + vx;
      if (heap_pos_[v] == kClosed) continue;
      const double gv = gu + kLen[k] * 0.5 * (cu + cost(vx, vy));
      if (gv >= g_[v]) continue;
      g_[v] = gv;
      f_[v] = gv + heuristic(vx, vy);
      parent_[v] = u;
      if (heap_pos_[v] == kNotInHeap) {
        HeapPush(v);
      } else {
        HeapDecrease(v);
      }
    }
  }
  if (!std::isfinite(g_[t])) return res;
  res.success = true;
  res.cost = g_[t];
  for (uint32_t v = t;; v = parent_[v]) {
    res.cells.emplace_back(static_cast<int>(v % w), static_cast<int>(v / w));
    if (v == s) break;
  }
  std::reverse(res.cells.begin(), res.cells.end());
  return res;
}

}  // namespace terranav::plan::internal
