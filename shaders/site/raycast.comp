// Vertical-line ray casting (SPEC.md 1.4), one invocation per DEM cell over one batch of pairs.
// CPU reference: site::ref::RayCastCells (src/site/raycast_cpu.cc); stage contract, steps 1-9, in
// src/site/internal/raycast_stages.h: the same float32 operations in the same order and grouping,
// every one `precise` (no contraction into fma, no reassociation). Parity class (tests/testing/
// tolerances.h): kRayCastVulkanLavapipeExact (bit-identical) on lavapipe; elsewhere
// kRayCastVulkanHeightM, kRayCastVulkanSigmaRel and kRayCastVulkanFlipFraction.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Pairs { RayCastPairGpu pairs[]; };
// float(grid.X(col)) for every column, then float(grid.Y(row)) for every row (step 0: rounded
// from double on the host).
layout(std430, set = 0, binding = 1) readonly buffer Coords { float coords[]; };
layout(std430, set = 0, binding = 2) readonly buffer LeftMaps { float left_maps[]; };
layout(std430, set = 0, binding = 3) readonly buffer RightMaps { float right_maps[]; };
layout(std430, set = 0, binding = 4) buffer Accum { RayCastAccumGpu accum[]; };
// Four planes of the strip's grid_width * strip_rows floats: height, sigma, count, pair.
layout(std430, set = 0, binding = 5) writeonly buffer Dem { float dem[]; };
layout(push_constant) uniform Push { RayCastPush p; };

#define TN_NAN uintBitsToFloat(0x7fc00000u)

// Not NaN nor infinite, from the bits (independent of the device's float controls).
bool Finite(float v) { return (floatBitsToUint(v) & 0x7f800000u) != 0x7f800000u; }

// Step 1: the camera point of (x, y, z) is b + z * (r2, r5, r8).
struct Projection {
  float u, v, s, dl;
};

Projection Project(RayCastPairGpu pc, vec3 b, float z) {
  precise float cx = b.x + z * pc.r2;
  precise float cy = b.y + z * pc.r5;
  precise float cz = b.z + z * pc.r8;
  precise float s = 1.0 / cz;
  precise float u = (pc.f_px * cx) * s + pc.cx_px;
  precise float v = (pc.f_px * cy) * s + pc.cy_px;
  precise float dl = pc.fb_px_m * s + pc.dcx_px;
  Projection pr;
  pr.u = u;
  pr.v = v;
  pr.s = s;
  pr.dl = dl;
  return pr;
}

// Step 6: bilinear lookup in the map at `offset` (left or right buffer); valid, value, tap range.
struct Lookup {
  bool valid;
  float value, lo, hi;
};

Lookup Bilinear(bool right, uint offset, int w, int h, float u, float v) {
  Lookup lk;
  lk.valid = false;
  lk.value = 0.0;
  lk.lo = 0.0;
  lk.hi = 0.0;
  const int x0 = min(max(int(floor(u)), 0), w - 2);
  const int y0 = min(max(int(floor(v)), 0), h - 2);
  precise float fx = min(max(u - float(x0), 0.0), 1.0);
  precise float fy = min(max(v - float(y0), 0.0), 1.0);
  const uint i00 = offset + uint(y0 * w + x0);
  const uint i01 = i00 + uint(w);
  float m00, m10, m01, m11;
  if (right) {
    m00 = right_maps[i00];
    m10 = right_maps[i00 + 1u];
    m01 = right_maps[i01];
    m11 = right_maps[i01 + 1u];
  } else {
    m00 = left_maps[i00];
    m10 = left_maps[i00 + 1u];
    m01 = left_maps[i01];
    m11 = left_maps[i01 + 1u];
  }
  if (!(Finite(m00) && Finite(m10) && Finite(m01) && Finite(m11))) return lk;
  precise float a = m00 + fx * (m10 - m00);
  precise float b = m01 + fx * (m11 - m01);
  precise float value = a + fy * (b - a);
  lk.valid = true;
  lk.value = value;
  lk.lo = min(min(m00, m10), min(m01, m11));
  lk.hi = max(max(m00, m10), max(m01, m11));
  return lk;
}

// Step 2.
bool IsCandidate(RayCastPairGpu pc, vec3 b) {
  if (pc.width < 2 || pc.height < 2) return false;
  precise float cz = b.z + p.ref_z_m * pc.r8;
  if (!(cz >= p.min_depth_m)) return false;
  const Projection pr = Project(pc, b, p.ref_z_m);
  precise float umax = float(pc.width - 1) - p.border_px;
  precise float vmax = float(pc.height - 1) - p.border_px;
  precise float ur = pr.u - pr.dl;
  return pr.u >= p.border_px && pr.u <= umax && pr.v >= p.border_px && pr.v <= vmax &&
         ur >= p.border_px && ur <= umax;
}

// Steps 3-8 for one cell in one pair: true and (height, sigma) when the line meets a surface
// that both cameras see.
bool CastLine(RayCastPairGpu pc, vec3 b, out float height_m, out float sigma_m) {
  height_m = 0.0;
  sigma_m = 0.0;
  // Step 3: near clip.
  precise float zh = p.z_max_m;
  precise float zl = p.z_min_m;
  const float a = pc.r8;
  if (a < 0.0) {
    precise float lim = (p.min_depth_m - b.z) / a;
    zh = min(zh, lim);
  } else if (a > 0.0) {
    precise float lim = (p.min_depth_m - b.z) / a;
    zl = max(zl, lim);
  } else if (b.z < p.min_depth_m) {
    return false;
  }
  if (!(zh > zl)) return false;
  const Projection ph = Project(pc, b, zh);
  const Projection pl = Project(pc, b, zl);
  {
    // Step 4: image clip (Liang-Barsky) of the unclipped segment, its ends put back on the line.
    precise float du = pl.u - ph.u;
    precise float dv = pl.v - ph.v;
    precise float t0 = 0.0;
    precise float t1 = 1.0;
    precise float ps[4];
    ps[0] = ph.u;
    ps[1] = float(pc.width - 1) - ph.u;
    ps[2] = ph.v;
    ps[3] = float(pc.height - 1) - ph.v;
    precise float qs[4];
    qs[0] = du;
    qs[1] = -du;
    qs[2] = dv;
    qs[3] = -dv;
    for (int i = 0; i < 4; ++i) {
      if (qs[i] == 0.0) {
        if (ps[i] < 0.0) return false;
      } else if (qs[i] > 0.0) {
        precise float e = -ps[i] / qs[i];
        t0 = max(t0, e);
      } else {
        precise float e = -ps[i] / qs[i];
        t1 = min(t1, e);
      }
    }
    if (!(t1 > t0)) return false;
    precise float ds = pl.s - ph.s;
    precise float za = ((zh * ph.s) * (1.0 - t0) + (zl * pl.s) * t0) / (ph.s + t0 * ds);
    precise float zb = ((zh * ph.s) * (1.0 - t1) + (zl * pl.s) * t1) / (ph.s + t1 * ds);
    zh = za;
    zl = zb;
  }
  // From here on the segment runs between the projections of the clipped ends za (zh), zb (zl).
  const Projection pa = Project(pc, b, zh);
  const Projection pb = Project(pc, b, zl);
  precise float du = pb.u - pa.u;
  precise float dv = pb.v - pa.v;
  precise float ds = pb.s - pa.s;
  precise float ddl = pb.dl - pa.dl;
  const float wm1 = float(pc.width - 1);
  // Step 5: samples.
  precise float len = sqrt(du * du + dv * dv);
  precise float nsteps = ceil(len / p.step_px);
  const int n = max(2, int(nsteps) + 1);
  precise float dt = 1.0 / float(n - 1);
  // Step 7: the first valid non-positive sample after a valid positive one.
  int prev_k = -1;  // the last valid sample
  float prev_r = 0.0, prev_t = 0.0, prev_lo = 0.0, prev_hi = 0.0;
  for (int k = 0; k < n; ++k) {
    precise float tk = float(k) * dt;
    precise float uk = pa.u + tk * du;
    precise float vk = pa.v + tk * dv;
    precise float dlk = pa.dl + tk * ddl;
    const Lookup look = Bilinear(false, pc.left_offset, pc.width, pc.height, uk, vk);
    if (!look.valid) continue;
    precise float rk = dlk - look.value;
    if (prev_k >= 0 && prev_r > 0.0 && !(rk > 0.0)) {
      if (prev_k != k - 1) return false;  // 7a: the surface met inside invalid disparity
      precise float span = max(prev_hi, look.hi) - min(prev_lo, look.lo);
      if (span > p.max_jump_px) return false;  // 7b
      // 7c: refinement.
      precise float alpha = prev_r / (prev_r - rk);
      precise float ts = prev_t + alpha * (tk - prev_t);
      precise float us = pa.u + ts * du;
      precise float vs = pa.v + ts * dv;
      precise float dls = pa.dl + ts * ddl;
      precise float ss = pa.s + ts * ds;
      precise float zs = ((zh * pa.s) * (1.0 - ts) + (zl * pb.s) * ts) / ss;
      precise float urs = us - dls;
      if (!(urs >= 0.0 && urs <= wm1)) return false;  // 7d
      if (pc.has_right != 0) {                        // 7e
        const Lookup right = Bilinear(true, pc.right_offset, pc.width, pc.height, urs, vs);
        if (!right.valid) return false;
        precise float lr = abs(right.value - dls);
        if (lr > p.max_lr_diff_px) return false;
      }
      // Step 8.
      precise float depth = 1.0 / ss;
      precise float sg = ((p.sigma_px * depth) * abs(zs - pc.cam_z_m)) / pc.fb_px_m;
      height_m = zs;
      sigma_m = max(sg, p.min_sigma_m);
      return true;
    }
    prev_k = k;
    prev_r = rk;
    prev_t = tk;
    prev_lo = look.lo;
    prev_hi = look.hi;
  }
  return false;  // no crossing
}

bool InBox(RayCastPairGpu pc, int col, int row) {
  return col >= pc.col0 && col < pc.col1 && row >= pc.row0 && row < pc.row1;
}

bool InLineBox(RayCastPairGpu pc, int col, int row) {
  return col >= pc.fcol0 && col < pc.fcol1 && row >= pc.frow0 && row < pc.frow1;
}

// Step 1: the base b = (r0 x + r1 y) + t0, likewise rows 1 and 2.
vec3 Base(RayCastPairGpu pc, float x, float y) {
  precise float bx = (pc.r0 * x + pc.r1 * y) + pc.t0;
  precise float by = (pc.r3 * x + pc.r4 * y) + pc.t1;
  precise float bz = (pc.r6 * x + pc.r7 * y) + pc.t2;
  return vec3(bx, by, bz);
}

// Step 9, CellAccumulator::Add.
void Add(inout RayCastAccumGpu acc, int index, float h, float sigma) {
  precise float w = 1.0 / (sigma * sigma);
  precise float sw = acc.sw + w;
  precise float swh = acc.swh + w * h;
  acc.sw = sw;
  acc.swh = swh;
  acc.count = acc.count + 1;
  if (acc.best_pair < 0 || sigma < acc.best_sigma) {
    acc.best_pair = index;
    acc.best_sigma = sigma;
  }
}

void main() {
  const uint col = gl_GlobalInvocationID.x;
  const uint local_row = gl_GlobalInvocationID.y;
  if (col >= p.grid_width || local_row >= p.strip_rows) return;
  const uint row = p.row0 + local_row;
  const uint cell = local_row * p.grid_width + col;
  const float x = coords[col];
  const float y = coords[p.grid_width + row];
  RayCastAccumGpu acc;
  if (p.first_batch != 0u) {
    acc.sw = 0.0;
    acc.swh = 0.0;
    acc.best_sigma = 0.0;
    acc.best_pair = -1;
    acc.count = 0;
    acc.first_count = 0;
  } else {
    acc = accum[cell];
  }
  // Step 2, first-choice candidates (passes 1 and 3).
  if (p.pass != 2u) {
    for (uint i = 0u; i < p.num_pairs; ++i) {
      const RayCastPairGpu pc = pairs[i];
      if (!InBox(pc, int(col), int(row))) continue;
      const vec3 b = Base(pc, x, y);
      if (!IsCandidate(pc, b)) continue;
      float h, sigma;
      if (CastLine(pc, b, h, sigma)) Add(acc, pc.index, h, sigma);
    }
  }
  if (p.pass == 1u) {
    acc.first_count = acc.count;
    accum[cell] = acc;
    return;
  }
  // The other pairs where no first-choice pair gave a height (passes 2 and 3).
  if (p.second_choice != 0u &&
      ((p.pass == 3u && acc.count == 0) || (p.pass == 2u && acc.first_count == 0))) {
    for (uint i = 0u; i < p.num_pairs; ++i) {
      const RayCastPairGpu pc = pairs[i];
      if (pc.width < 2 || pc.height < 2 || !InLineBox(pc, int(col), int(row))) continue;
      const vec3 b = Base(pc, x, y);
      if (InBox(pc, int(col), int(row)) && IsCandidate(pc, b)) continue;  // first choice
      float h, sigma;
      if (CastLine(pc, b, h, sigma)) Add(acc, pc.index, h, sigma);
    }
  }
  if (p.last_batch == 0u) {
    accum[cell] = acc;
    return;
  }
  // CellAccumulator::Store.
  const uint plane = p.grid_width * p.strip_rows;
  if (acc.count == 0) {
    dem[cell] = TN_NAN;
    dem[plane + cell] = TN_NAN;
    dem[2u * plane + cell] = 0.0;
    dem[3u * plane + cell] = -1.0;
  } else {
    precise float hm = acc.swh / acc.sw;
    precise float sm = sqrt(1.0 / acc.sw);
    dem[cell] = hm;
    dem[plane + cell] = sm;
    dem[2u * plane + cell] = float(acc.count);
    dem[3u * plane + cell] = float(acc.best_pair);
  }
}
