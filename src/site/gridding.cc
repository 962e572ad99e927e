// The point-gridding baseline (terranav/site/raycast.h): every valid left-map pixel triangulated
// into the site frame and gridded as Ames Stereo Pipeline's point2dem does, a Gaussian-weighted
// mean of the points within one posting, weight exp(-s (d / posting)^2) with s = ln 4 (issue 12,
// item 4: point2dem's defaults fixed in the code, not tuned). Deterministic: each cell sums its
// points in pair order, then in the pair's pixel order (rows, then columns), whatever the thread
// count.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "site/internal/raycast_stages.h"
#include "terranav/core/error.h"
#include "terranav/core/thread_pool.h"

namespace terranav::site {

// max_range_m = 0 keeps every point: point2dem drops none by range by default.
void GriddingOptions::Validate() const {
  TN_OPTIONS_SCOPE("GriddingOptions");
  TN_CHECK_OPTION_GE(max_range_m, 0);
}

namespace {

// point2dem's Gaussian: weight exp(-s (d / spacing)^2), s = ln 4 (the weight is 1/4 at one
// spacing), over the points within one spacing (its default search radius).
const double kGaussianS = std::numbers::ln2 * 2;

struct Point {
  double x, y, z;
};

struct CellSums {
  double sw = 0, swz = 0, swz2 = 0;
  int pairs = 0;
  int current_pair = -1, best_pair = -1;
  double current_w = 0, best_w = 0;
  // The pair with the largest weight so far (ties: the lower index).
  void ClosePair() {
    if (current_pair >= 0 && current_w > best_w) {
      best_w = current_w;
      best_pair = current_pair;
    }
  }
};

// The valid pixels of one pair's left map as site points, in pixel order.
std::vector<Point> Triangulate(const RayCastPair& pair, const GriddingOptions& options,
                               ThreadPool& pool) {
  const stereo::RectifiedRig& rig = pair.rig;
  const Eigen::Matrix3d rot = pair.site_from_rect_left.RotationMatrix();
  const Eigen::Vector3d t = pair.site_from_rect_left.translation();
  const double fb = rig.f_px * rig.baseline_m, dcx = rig.cx_left_px - rig.cx_right_px;
  std::vector<std::vector<Point>> rows(rig.height);
  pool.ParallelFor(0, rig.height, [&](int64_t v64, int) {
    const int v = static_cast<int>(v64);
    std::vector<Point>& out = rows[v];
    for (int u = 0; u < rig.width; ++u) {
      const double d = pair.disparity_left_px(u, v);
      if (!std::isfinite(d) || !(d - dcx > 0)) continue;  // invalid, or at infinity (sky)
      const double z_cam = fb / (d - dcx);
      const Eigen::Vector3d p_cam((u - rig.cx_left_px) / rig.f_px * z_cam,
                                  (v - rig.cy_px) / rig.f_px * z_cam, z_cam);
      if (options.max_range_m > 0 && p_cam.norm() > options.max_range_m) continue;
      const Eigen::Vector3d p = rot * p_cam + t;
      out.push_back({p.x(), p.y(), p.z()});
    }
  });
  std::vector<Point> points;
  for (const std::vector<Point>& r : rows) points.insert(points.end(), r.begin(), r.end());
  return points;
}

}  // namespace

terrain::SiteDem GridPointsDem(const std::vector<RayCastPair>& pairs, const terrain::DemGrid& grid,
                               const GriddingOptions& options, TimingReport* timing) {
  options.Validate();
  TN_CHECK(std::isfinite(grid.x0_m) && std::isfinite(grid.y0_m), InvalidArgument,
           "grid: origin (" << grid.x0_m << ", " << grid.y0_m << ") must be finite");
  TN_CHECK(std::isfinite(grid.posting_m) && grid.posting_m > 0, InvalidArgument,
           "grid.posting_m=" << grid.posting_m << ": must be finite and > 0");
  TN_CHECK(grid.width > 0 && grid.height > 0, InvalidArgument,
           "grid: size " << grid.width << "x" << grid.height << " must be positive");
  for (size_t i = 0; i < pairs.size(); ++i) {
    pairs[i].Validate("pairs[" + std::to_string(i) + "] (ring " + std::to_string(pairs[i].ring) +
                      ", segment " + std::to_string(pairs[i].segment) + ")");
  }
  TimingReport local;
  TimingReport& report = timing ? *timing : local;
  ThreadPool pool;
  std::vector<CellSums> sums(static_cast<size_t>(grid.cells()));
  const double posting = grid.posting_m;
  for (size_t pi = 0; pi < pairs.size(); ++pi) {
    std::vector<Point> points;
    {
      ScopedStageTimer timer(report, "gridding triangulate");
      points = Triangulate(pairs[pi], options, pool);
    }
    ScopedStageTimer timer(report, "gridding splat");
    // The points each grid row gathers (those within one posting of some centre of the row), in
    // point order: a counting sort by row.
    std::vector<int> first(grid.height + 1, 0);
    auto row_span = [&](const Point& p, int& r0, int& r1) {
      const double rr = grid.Row(p.y);
      r0 = std::max(0, static_cast<int>(std::ceil(rr - 1)));
      r1 = std::min(grid.height - 1, static_cast<int>(std::floor(rr + 1)));
    };
    for (const Point& p : points) {
      int r0, r1;
      row_span(p, r0, r1);
      for (int r = r0; r <= r1; ++r) ++first[r + 1];
    }
    for (int r = 0; r < grid.height; ++r) first[r + 1] += first[r];
    std::vector<int> order(first[grid.height]);
    std::vector<int> fill(first.begin(), first.end() - 1);
    for (size_t k = 0; k < points.size(); ++k) {
      int r0, r1;
      row_span(points[k], r0, r1);
      for (int r = r0; r <= r1; ++r) order[fill[r]++] = static_cast<int>(k);
    }
    const int pair_index = static_cast<int>(pi);
    pool.ParallelFor(0, grid.height, [&](int64_t row64, int) {
      const int row = static_cast<int>(row64);
      const double yc = grid.Y(row);
      CellSums* cells = &sums[static_cast<size_t>(row) * grid.width];
      for (int k = first[row]; k < first[row + 1]; ++k) {
        const Point& p = points[order[k]];
        const double cc = grid.Col(p.x);
        const int c0 = std::max(0, static_cast<int>(std::ceil(cc - 1)));
        const int c1 = std::min(grid.width - 1, static_cast<int>(std::floor(cc + 1)));
        const double dy = (p.y - yc) / posting;
        for (int col = c0; col <= c1; ++col) {
          const double dx = (p.x - grid.X(col)) / posting;
          const double d2 = dx * dx + dy * dy;
          if (d2 > 1) continue;
          const double w = std::exp(-kGaussianS * d2);
          CellSums& s = cells[col];
          if (s.current_pair != pair_index) {
            s.ClosePair();
            s.current_pair = pair_index;
            s.current_w = 0;
            ++s.pairs;
          }
          s.current_w += w;
          s.sw += w;
          s.swz += w * p.z;
          s.swz2 += w * p.z * p.z;
        }
      }
    });
  }
  terrain::SiteDem dem = UnseenDem(grid);
  for (int row = 0; row < grid.height; ++row) {
    for (int col = 0; col < grid.width; ++col) {
      CellSums& s = sums[static_cast<size_t>(row) * grid.width + col];
      if (s.pairs == 0) continue;
      s.ClosePair();
      const double mean = s.swz / s.sw;
      dem.height_m(col, row) = static_cast<float>(mean);
      dem.sigma_m(col, row) =
          static_cast<float>(std::sqrt(std::max(0.0, s.swz2 / s.sw - mean * mean)));
      dem.count(col, row) = static_cast<float>(s.pairs);
      dem.pair(col, row) = static_cast<float>(s.best_pair);
    }
  }
  return dem;
}

}  // namespace terranav::site
