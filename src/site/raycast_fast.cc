// fast:: vertical-line ray casting: the contract of internal/raycast_stages.h with the same float
// operations as ref:: (so the same bits), organised for speed: grid rows on the library's thread
// pool, each row's candidate pairs chosen once from their cell boxes, and the samples of a line
// evaluated in blocks whose affine stepping and bilinear arithmetic are plain loops the compiler
// vectorises (only the four tap loads are gathers), searched for the crossing block by block.
#include <algorithm>
#include <cmath>

#include "site/internal/raycast_stages.h"
#include "terranav/core/thread_pool.h"

namespace terranav::site::fast {

namespace {

constexpr int kBlock = 16;

struct Block {
  float t[kBlock], u[kBlock], v[kBlock], dl[kBlock];
  float fx[kBlock], fy[kBlock];
  int x0[kBlock], y0[kBlock];
  float m00[kBlock], m10[kBlock], m01[kBlock], m11[kBlock];
  float value[kBlock], lo[kBlock], hi[kBlock], r[kBlock];
  bool valid[kBlock];
};

// The samples [k0, k0 + n) of step 5 and their lookups (step 6) and residuals (step 7).
void EvaluateBlock(ImageView<const float> map, int k0, int n, float dt, float uh, float du,
                   float vh, float dv, float dlh, float ddl, Block& b) {
  const int xmax = map.width() - 2, ymax = map.height() - 2;
  for (int i = 0; i < n; ++i) {
    const float tk = static_cast<float>(k0 + i) * dt;
    b.t[i] = tk;
    b.u[i] = uh + tk * du;
    b.v[i] = vh + tk * dv;
    b.dl[i] = dlh + tk * ddl;
  }
  // int(u) truncates towards zero: it equals floor(u) for u >= 0 and both clamp to 0 below, so
  // x0 (and hence fx) are those of step 6.
  for (int i = 0; i < n; ++i) {
    b.x0[i] = std::min(std::max(static_cast<int>(b.u[i]), 0), xmax);
    b.y0[i] = std::min(std::max(static_cast<int>(b.v[i]), 0), ymax);
  }
  for (int i = 0; i < n; ++i) {
    b.fx[i] = std::min(std::max(b.u[i] - static_cast<float>(b.x0[i]), 0.0f), 1.0f);
    b.fy[i] = std::min(std::max(b.v[i] - static_cast<float>(b.y0[i]), 0.0f), 1.0f);
  }
  for (int i = 0; i < n; ++i) {
    const float* row0 = map.row(b.y0[i]) + b.x0[i];
    const float* row1 = map.row(b.y0[i] + 1) + b.x0[i];
    b.m00[i] = row0[0];
    b.m10[i] = row0[1];
    b.m01[i] = row1[0];
    b.m11[i] = row1[1];
  }
  for (int i = 0; i < n; ++i) {
    const float a = b.m00[i] + b.fx[i] * (b.m10[i] - b.m00[i]);
    const float c = b.m01[i] + b.fx[i] * (b.m11[i] - b.m01[i]);
    b.value[i] = a + b.fy[i] * (c - a);
    b.lo[i] = std::min(std::min(b.m00[i], b.m10[i]), std::min(b.m01[i], b.m11[i]));
    b.hi[i] = std::max(std::max(b.m00[i], b.m10[i]), std::max(b.m01[i], b.m11[i]));
    b.r[i] = b.dl[i] - b.value[i];
  }
  for (int i = 0; i < n; ++i) {
    b.valid[i] = std::isfinite(b.m00[i]) && std::isfinite(b.m10[i]) && std::isfinite(b.m01[i]) &&
                 std::isfinite(b.m11[i]);
  }
}

// Step 6 for the single right-map lookup at the crossing.
bool RightLookup(ImageView<const float> map, float u, float v, float& value) {
  const int x0 = std::min(std::max(static_cast<int>(u), 0), map.width() - 2);
  const int y0 = std::min(std::max(static_cast<int>(v), 0), map.height() - 2);
  const float fx = std::min(std::max(u - static_cast<float>(x0), 0.0f), 1.0f);
  const float fy = std::min(std::max(v - static_cast<float>(y0), 0.0f), 1.0f);
  const float m00 = map(x0, y0), m10 = map(x0 + 1, y0);
  const float m01 = map(x0, y0 + 1), m11 = map(x0 + 1, y0 + 1);
  if (!std::isfinite(m00) || !std::isfinite(m10) || !std::isfinite(m01) || !std::isfinite(m11)) {
    return false;
  }
  const float a = m00 + fx * (m10 - m00);
  const float b = m01 + fx * (m11 - m01);
  value = a + fy * (b - a);
  return true;
}

// Slack for the bilinear value's float rounding beyond its taps' range (a few ulps).
float Slack(float v) { return 1e-4f * (std::abs(v) + 1.0f); }

}  // namespace

TileBounds MakeTileBounds(ImageView<const float> map) {
  TileBounds b;
  const int t = TileBounds::kTilePx;
  b.tiles_x = (map.width() + t - 1) / t;
  b.tiles_y = (map.height() + t - 1) / t;
  b.lo.assign(static_cast<size_t>(b.tiles_x) * b.tiles_y, INFINITY);
  b.hi.assign(b.lo.size(), -INFINITY);
  for (int y = 0; y < map.height(); ++y) {
    const float* row = map.row(y);
    for (int x = 0; x < map.width(); ++x) {
      if (!std::isfinite(row[x])) continue;
      const size_t i = static_cast<size_t>(y / t) * b.tiles_x + x / t;
      b.lo[i] = std::min(b.lo[i], row[x]);
      b.hi[i] = std::max(b.hi[i], row[x]);
    }
  }
  return b;
}

LineHit CastLine(const PairConstants& pc, ImageView<const float> left_px,
                 ImageView<const float> right_px, const CastParams& params, float x_m, float y_m,
                 const TileBounds* bounds) {
  LineHit hit;
  const float bx = (pc.r[0] * x_m + pc.r[1] * y_m) + pc.t[0];
  const float by = (pc.r[3] * x_m + pc.r[4] * y_m) + pc.t[1];
  const float bz = (pc.r[6] * x_m + pc.r[7] * y_m) + pc.t[2];
  float zh = params.z_max_m, zl = params.z_min_m;
  const float a = pc.r[8];
  if (a < 0) {
    zh = std::min(zh, (kMinDepthM - bz) / a);
  } else if (a > 0) {
    zl = std::max(zl, (kMinDepthM - bz) / a);
  } else if (bz < kMinDepthM) {
    hit.outcome = LineOutcome::kOutOfView;
    return hit;
  }
  if (!(zh > zl)) {
    hit.outcome = LineOutcome::kOutOfView;
    return hit;
  }
  // Endpoint projections (step 1): the per-line precomputation, after which every sample is
  // affine in t.
  float sh = 1.0f / (bz + zh * pc.r[8]), sl = 1.0f / (bz + zl * pc.r[8]);
  float uh = (pc.f_px * (bx + zh * pc.r[2])) * sh + pc.cx_px;
  float vh = (pc.f_px * (by + zh * pc.r[5])) * sh + pc.cy_px;
  float ul = (pc.f_px * (bx + zl * pc.r[2])) * sl + pc.cx_px;
  float vl = (pc.f_px * (by + zl * pc.r[5])) * sl + pc.cy_px;
  {
    const float cu = ul - uh, cv = vl - vh;
    float t0, t1;
    if (!ClipToImage(uh, vh, cu, cv, pc.width, pc.height, t0, t1)) {
      hit.outcome = LineOutcome::kOutOfView;
      return hit;
    }
    const float cs = sl - sh;
    const float za = ((zh * sh) * (1.0f - t0) + (zl * sl) * t0) / (sh + t0 * cs);
    const float zb = ((zh * sh) * (1.0f - t1) + (zl * sl) * t1) / (sh + t1 * cs);
    zh = za;
    zl = zb;
    sh = 1.0f / (bz + zh * pc.r[8]);
    sl = 1.0f / (bz + zl * pc.r[8]);
    uh = (pc.f_px * (bx + zh * pc.r[2])) * sh + pc.cx_px;
    vh = (pc.f_px * (by + zh * pc.r[5])) * sh + pc.cy_px;
    ul = (pc.f_px * (bx + zl * pc.r[2])) * sl + pc.cx_px;
    vl = (pc.f_px * (by + zl * pc.r[5])) * sl + pc.cy_px;
  }
  const float dlh = pc.fb_px_m * sh + pc.dcx_px, dll = pc.fb_px_m * sl + pc.dcx_px;
  const float du = ul - uh, dv = vl - vh, ds = sl - sh, ddl = dll - dlh;
  const float wm1 = static_cast<float>(pc.width - 1);
  const float len = std::sqrt(du * du + dv * dv);
  const int n = std::max(2, static_cast<int>(std::ceil(len / params.step_px)) + 1);
  const float dt = 1.0f / static_cast<float>(n - 1);

  Block b;
  int prev_k = -1;  // the last valid sample
  float prev_r = 0, prev_t = 0, prev_lo = 0, prev_hi = 0;
  const int xmax = pc.width - 2, ymax = pc.height - 2;
  int k0 = 0;
  while (k0 < n) {
    const int m = std::min(kBlock, n - k0);
    // Spans of samples the tile bounds let the search pass over: four blocks, else one.
    int skipped = 0;
    for (int span_blocks = 4; bounds && span_blocks >= 1 && skipped == 0; span_blocks /= 4) {
      const int span = std::min(span_blocks * kBlock, n - k0);
      // The span's ends (u, v and dl are monotone in k, so they bound it), the tiles its taps
      // can reach, and their disparity range.
      const float ta = static_cast<float>(k0) * dt, tb = static_cast<float>(k0 + span - 1) * dt;
      const float ua = uh + ta * du, ub = uh + tb * du, va = vh + ta * dv, vb = vh + tb * dv;
      const float dla = dlh + ta * ddl, dlb = dlh + tb * ddl;
      const int xa = std::min(std::max(static_cast<int>(std::min(ua, ub)), 0), xmax);
      const int xb = std::min(std::max(static_cast<int>(std::max(ua, ub)), 0), xmax) + 1;
      const int ya = std::min(std::max(static_cast<int>(std::min(va, vb)), 0), ymax);
      const int yb = std::min(std::max(static_cast<int>(std::max(va, vb)), 0), ymax) + 1;
      const int t = TileBounds::kTilePx;
      float lo = INFINITY, hi = -INFINITY;
      for (int ty = ya / t; ty <= yb / t; ++ty) {
        for (int tx = xa / t; tx <= xb / t; ++tx) {
          const size_t i = static_cast<size_t>(ty) * bounds->tiles_x + tx;
          lo = std::min(lo, bounds->lo[i]);
          hi = std::max(hi, bounds->hi[i]);
        }
      }
      const bool prev_positive = prev_k >= 0 && prev_r > 0;
      if (hi == -INFINITY) {
        skipped = span;  // no valid sample in the span
      } else if (std::min(dla, dlb) > hi + Slack(hi)) {
        // Every valid sample is positive: only the last valid one matters (as the sample before a
        // crossing after the span).
        for (int k = k0 + span - 1; k >= k0; --k) {
          EvaluateBlock(left_px, k, 1, dt, uh, du, vh, dv, dlh, ddl, b);
          if (!b.valid[0]) continue;
          prev_k = k;
          prev_r = b.r[0];
          prev_t = b.t[0];
          prev_lo = b.lo[0];
          prev_hi = b.hi[0];
          break;
        }
        skipped = span;
      } else if (!prev_positive && std::max(dla, dlb) < lo - Slack(lo)) {
        // Every valid sample is non-positive and none follows a positive one: the search state
        // stays "no positive sample before".
        skipped = span;
      }
    }
    if (skipped > 0) {
      k0 += skipped;
      continue;
    }
    EvaluateBlock(left_px, k0, m, dt, uh, du, vh, dv, dlh, ddl, b);
    for (int i = 0; i < m; ++i) {
      if (!b.valid[i]) continue;
      const int k = k0 + i;
      if (prev_k >= 0 && prev_r > 0 && !(b.r[i] > 0)) {
        if (prev_k != k - 1) {
          hit.outcome = LineOutcome::kInvalidDisparity;
          return hit;
        }
        if (std::max(prev_hi, b.hi[i]) - std::min(prev_lo, b.lo[i]) > params.max_jump_px) {
          hit.outcome = LineOutcome::kOccludedLeft;
          return hit;
        }
        const float rk = b.r[i], tk = b.t[i];
        const float alpha = prev_r / (prev_r - rk);
        const float ts = prev_t + alpha * (tk - prev_t);
        const float us = uh + ts * du, vs = vh + ts * dv, dls = dlh + ts * ddl;
        const float ss = sh + ts * ds;
        const float zs = ((zh * sh) * (1.0f - ts) + (zl * sl) * ts) / ss;
        const float urs = us - dls;
        if (!(urs >= 0 && urs <= wm1)) {
          hit.outcome = LineOutcome::kOutsideRight;
          return hit;
        }
        if (pc.has_right) {
          float right = 0;
          if (!RightLookup(right_px, urs, vs, right)) {
            hit.outcome = LineOutcome::kInvalidDisparity;
            return hit;
          }
          if (std::abs(right - dls) > params.max_lr_diff_px) {
            hit.outcome = LineOutcome::kOccludedRight;
            return hit;
          }
        }
        return SeenHit(pc, params, zs, ss);  // step 8
      }
      prev_k = k;
      prev_r = b.r[i];
      prev_t = b.t[i];
      prev_lo = b.lo[i];
      prev_hi = b.hi[i];
    }
    k0 += m;
  }
  hit.outcome = LineOutcome::kNoCrossing;
  return hit;
}

void RayCastCells(const std::vector<RayCastPair>& pairs, const std::vector<PairConstants>& consts,
                  const CastParams& params, terrain::SiteDem& dem, int num_threads) {
  const terrain::DemGrid grid = dem.grid;
  ThreadPool pool(num_threads);
  std::vector<TileBounds> bounds(pairs.size());
  pool.ParallelFor(0, static_cast<int64_t>(pairs.size()),
                   [&](int64_t i, int) { bounds[i] = MakeTileBounds(pairs[i].disparity_left_px); });
  pool.ParallelFor(0, grid.height, [&](int64_t row64, int) {
    const int row = static_cast<int>(row64);
    const float y = static_cast<float>(grid.Y(row));
    // The pairs whose boxes reach this row: first-choice and line-in-view.
    std::vector<int> row_first, row_line;
    for (size_t i = 0; i < consts.size(); ++i) {
      const PairConstants& pc = consts[i];
      if (row >= pc.row0 && row < pc.row1) row_first.push_back(static_cast<int>(i));
      if (pc.width >= 2 && pc.height >= 2 && row >= pc.frow0 && row < pc.frow1) {
        row_line.push_back(static_cast<int>(i));
      }
    }
    std::vector<char> first(consts.size(), 0);
    for (int col = 0; col < grid.width; ++col) {
      const float x = static_cast<float>(grid.X(col));
      CellAccumulator acc;
      for (int i : row_first) {
        const PairConstants& pc = consts[i];
        first[i] = col >= pc.col0 && col < pc.col1 && ref::IsCandidate(pc, params, x, y);
        if (!first[i]) continue;
        acc.Add(i, CastLine(pc, pairs[i].disparity_left_px, pairs[i].disparity_right_px, params, x,
                            y, &bounds[i]));
      }
      if (acc.count == 0 && params.second_choice != 0) {
        for (int i : row_line) {
          const PairConstants& pc = consts[i];
          if (first[i] || col < pc.fcol0 || col >= pc.fcol1) continue;
          acc.Add(i, CastLine(pc, pairs[i].disparity_left_px, pairs[i].disparity_right_px, params,
                              x, y, &bounds[i]));
        }
      }
      for (int i : row_first) first[i] = 0;
      acc.Store(dem, col, row);
    }
  });
}

}  // namespace terranav::site::fast
