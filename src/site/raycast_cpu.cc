// ref:: vertical-line ray casting (SPEC.md 1.4): the plain loops that define the result. Every
// step follows the contract in internal/raycast_stages.h in its order of float operations.
#include <algorithm>
#include <cmath>

#include "site/internal/raycast_stages.h"

namespace terranav::site {

namespace {

struct Projection {
  float u, v, s, dl;
};

// Step 1: the camera point of (x, y, z) split as base + z * column 2 of the rotation.
struct LineBase {
  float bx, by, bz;
};

LineBase Base(const PairConstants& pc, float x_m, float y_m) {
  return {(pc.r[0] * x_m + pc.r[1] * y_m) + pc.t[0], (pc.r[3] * x_m + pc.r[4] * y_m) + pc.t[1],
          (pc.r[6] * x_m + pc.r[7] * y_m) + pc.t[2]};
}

Projection Project(const PairConstants& pc, const LineBase& b, float z_m) {
  const float cx = b.bx + z_m * pc.r[2];
  const float cy = b.by + z_m * pc.r[5];
  const float cz = b.bz + z_m * pc.r[8];
  const float s = 1.0f / cz;
  return {(pc.f_px * cx) * s + pc.cx_px, (pc.f_px * cy) * s + pc.cy_px, s,
          pc.fb_px_m * s + pc.dcx_px};
}

struct Lookup {
  bool valid;
  float value, lo, hi;
};

// Step 6.
Lookup Bilinear(ImageView<const float> map, float u, float v) {
  const int w = map.width(), h = map.height();
  const int x0 = std::min(std::max(static_cast<int>(std::floor(u)), 0), w - 2);
  const int y0 = std::min(std::max(static_cast<int>(std::floor(v)), 0), h - 2);
  const float fx = std::min(std::max(u - static_cast<float>(x0), 0.0f), 1.0f);
  const float fy = std::min(std::max(v - static_cast<float>(y0), 0.0f), 1.0f);
  const float m00 = map(x0, y0), m10 = map(x0 + 1, y0);
  const float m01 = map(x0, y0 + 1), m11 = map(x0 + 1, y0 + 1);
  if (!std::isfinite(m00) || !std::isfinite(m10) || !std::isfinite(m01) || !std::isfinite(m11)) {
    return {false, 0, 0, 0};
  }
  const float a = m00 + fx * (m10 - m00);
  const float b = m01 + fx * (m11 - m01);
  return {true, a + fy * (b - a), std::min(std::min(m00, m10), std::min(m01, m11)),
          std::max(std::max(m00, m10), std::max(m01, m11))};
}

}  // namespace

void CellAccumulator::Add(int pair_index, const LineHit& hit) {
  if (hit.outcome != LineOutcome::kSeen) return;
  const float w = 1.0f / (hit.sigma_m * hit.sigma_m);
  sw = sw + w;
  swh = swh + w * hit.height_m;
  count = count + 1;
  if (best_pair < 0 || hit.sigma_m < best_sigma) {
    best_pair = pair_index;
    best_sigma = hit.sigma_m;
  }
}

void CellAccumulator::Store(terrain::SiteDem& dem, int col, int row) const {
  if (count == 0) {
    dem.height_m(col, row) = NAN;
    dem.sigma_m(col, row) = NAN;
    dem.count(col, row) = 0;
    dem.pair(col, row) = -1;
    return;
  }
  dem.height_m(col, row) = swh / sw;
  dem.sigma_m(col, row) = std::sqrt(1.0f / sw);
  dem.count(col, row) = static_cast<float>(count);
  dem.pair(col, row) = static_cast<float>(best_pair);
}

namespace ref {

bool IsCandidate(const PairConstants& pc, const CastParams& params, float x_m, float y_m) {
  if (pc.width < 2 || pc.height < 2) return false;
  const LineBase b = Base(pc, x_m, y_m);
  const float cz = b.bz + params.ref_z_m * pc.r[8];
  if (!(cz >= kMinDepthM)) return false;
  const Projection p = Project(pc, b, params.ref_z_m);
  const float umax = static_cast<float>(pc.width - 1) - params.border_px;
  const float vmax = static_cast<float>(pc.height - 1) - params.border_px;
  const float ur = p.u - p.dl;
  return p.u >= params.border_px && p.u <= umax && p.v >= params.border_px && p.v <= vmax &&
         ur >= params.border_px && ur <= umax;
}

LineHit CastLine(const PairConstants& pc, ImageView<const float> left_px,
                 ImageView<const float> right_px, const CastParams& params, float x_m, float y_m) {
  LineHit hit;
  const LineBase b = Base(pc, x_m, y_m);
  // Step 3: near clip.
  float zh = params.z_max_m, zl = params.z_min_m;
  const float a = pc.r[8];
  if (a < 0) {
    zh = std::min(zh, (kMinDepthM - b.bz) / a);
  } else if (a > 0) {
    zl = std::max(zl, (kMinDepthM - b.bz) / a);
  } else if (b.bz < kMinDepthM) {
    hit.outcome = LineOutcome::kOutOfView;
    return hit;
  }
  if (!(zh > zl)) {
    hit.outcome = LineOutcome::kOutOfView;
    return hit;
  }
  const Projection ph = Project(pc, b, zh), pl = Project(pc, b, zl);
  {
    // Step 4: image clip of the unclipped segment.
    const float du = pl.u - ph.u, dv = pl.v - ph.v;
    float t0, t1;
    if (!ClipToImage(ph.u, ph.v, du, dv, pc.width, pc.height, t0, t1)) {
      hit.outcome = LineOutcome::kOutOfView;
      return hit;
    }
    const float ds = pl.s - ph.s;
    const float za = ((zh * ph.s) * (1.0f - t0) + (zl * pl.s) * t0) / (ph.s + t0 * ds);
    const float zb = ((zh * ph.s) * (1.0f - t1) + (zl * pl.s) * t1) / (ph.s + t1 * ds);
    zh = za;
    zl = zb;
  }
  // From here on the segment runs between the projections of the clipped ends za (zh), zb (zl).
  const Projection pa = Project(pc, b, zh), pb = Project(pc, b, zl);
  const float du = pb.u - pa.u, dv = pb.v - pa.v, ds = pb.s - pa.s, ddl = pb.dl - pa.dl;
  const float wm1 = static_cast<float>(pc.width - 1);
  // Step 5: samples.
  const float len = std::sqrt(du * du + dv * dv);
  const int n = std::max(2, static_cast<int>(std::ceil(len / params.step_px)) + 1);
  const float dt = 1.0f / static_cast<float>(n - 1);
  // Step 7: the first valid non-positive sample after a valid positive one.
  int prev_k = -1;  // the last valid sample
  float prev_r = 0, prev_t = 0, prev_lo = 0, prev_hi = 0;
  for (int k = 0; k < n; ++k) {
    const float tk = static_cast<float>(k) * dt;
    const float uk = pa.u + tk * du, vk = pa.v + tk * dv, dlk = pa.dl + tk * ddl;
    const Lookup look = Bilinear(left_px, uk, vk);
    if (!look.valid) continue;
    const float rk = dlk - look.value;
    if (prev_k >= 0 && prev_r > 0 && !(rk > 0)) {
      if (prev_k != k - 1) {
        hit.outcome = LineOutcome::kInvalidDisparity;
        return hit;
      }
      if (std::max(prev_hi, look.hi) - std::min(prev_lo, look.lo) > params.max_jump_px) {
        hit.outcome = LineOutcome::kOccludedLeft;
        return hit;
      }
      const float alpha = prev_r / (prev_r - rk);
      const float ts = prev_t + alpha * (tk - prev_t);
      const float us = pa.u + ts * du, vs = pa.v + ts * dv, dls = pa.dl + ts * ddl;
      const float ss = pa.s + ts * ds;
      const float zs = ((zh * pa.s) * (1.0f - ts) + (zl * pb.s) * ts) / ss;
      const float urs = us - dls;
      if (!(urs >= 0 && urs <= wm1)) {
        hit.outcome = LineOutcome::kOutsideRight;
        return hit;
      }
      if (pc.has_right) {
        const Lookup right = Bilinear(right_px, urs, vs);
        if (!right.valid) {
          hit.outcome = LineOutcome::kInvalidDisparity;
          return hit;
        }
        if (std::abs(right.value - dls) > params.max_lr_diff_px) {
          hit.outcome = LineOutcome::kOccludedRight;
          return hit;
        }
      }
      return SeenHit(pc, params, zs, ss);  // step 8
    }
    prev_k = k;
    prev_r = rk;
    prev_t = tk;
    prev_lo = look.lo;
    prev_hi = look.hi;
  }
  hit.outcome = LineOutcome::kNoCrossing;
  return hit;
}

void RayCastCells(const std::vector<RayCastPair>& pairs, const std::vector<PairConstants>& consts,
                  const CastParams& params, terrain::SiteDem& dem) {
  const terrain::DemGrid& grid = dem.grid;
  std::vector<char> first(pairs.size());
  for (int row = 0; row < grid.height; ++row) {
    const float y = static_cast<float>(grid.Y(row));
    for (int col = 0; col < grid.width; ++col) {
      const float x = static_cast<float>(grid.X(col));
      CellAccumulator acc;
      for (size_t i = 0; i < pairs.size(); ++i) {
        const PairConstants& pc = consts[i];
        first[i] = pc.InBox(col, row) && IsCandidate(pc, params, x, y);
        if (!first[i]) continue;
        acc.Add(static_cast<int>(i), CastLine(pc, pairs[i].disparity_left_px,
                                              pairs[i].disparity_right_px, params, x, y));
      }
      if (acc.count == 0 && params.second_choice != 0) {
        for (size_t i = 0; i < pairs.size(); ++i) {
          const PairConstants& pc = consts[i];
          if (first[i] || pc.width < 2 || pc.height < 2 || !pc.InLineBox(col, row)) continue;
          acc.Add(static_cast<int>(i), CastLine(pc, pairs[i].disparity_left_px,
                                                pairs[i].disparity_right_px, params, x, y));
        }
      }
      acc.Store(dem, col, row);
    }
  }
}

}  // namespace ref

}  // namespace terranav::site
