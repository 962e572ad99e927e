// Vertical-line ray casting (SPEC.md 1.4), one invocation per DEM cell over one batch of pairs.
// CPU reference: site::ref::RayCastDem (src/site/raycast_cpu.cc), stage contract in
// src/site/internal/raycast_stages.h. Parity class: kRayCastParity* (tests/testing/tolerances.h).
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Pairs { RayCastPairGpu pairs[]; };
layout(std430, set = 0, binding = 1) readonly buffer LeftMaps { float left_maps[]; };
layout(std430, set = 0, binding = 2) readonly buffer RightMaps { float right_maps[]; };
layout(std430, set = 0, binding = 3) buffer Accum { RayCastAccumGpu accum[]; };
// Four planes of the strip's grid_width * strip_rows floats: height, sigma, count, pair.
layout(std430, set = 0, binding = 4) writeonly buffer Dem { float dem[]; };
layout(push_constant) uniform Push { RayCastPush p; };

#define TN_NAN uintBitsToFloat(0x7fc00000u)

bool Finite(float v) { return !isnan(v) && !isinf(v); }

// Bilinear disparity at (u, v) of a map at `offset`; false outside or next to an invalid pixel.
bool SampleLeft(RayCastPairGpu pr, float u, float v, out float d) {
  if (!(u >= 0.0 && v >= 0.0 && u <= float(pr.width - 1) && v <= float(pr.height - 1))) return false;
  const int x0 = min(int(floor(u)), pr.width - 2), y0 = min(int(floor(v)), pr.height - 2);
  const uint base = pr.left_offset + uint(y0 * pr.width + x0);
  const float d00 = left_maps[base], d10 = left_maps[base + 1u];
  const float d01 = left_maps[base + uint(pr.width)], d11 = left_maps[base + uint(pr.width) + 1u];
  if (!(Finite(d00) && Finite(d10) && Finite(d01) && Finite(d11))) return false;
  precise const float ax = u - float(x0), ay = v - float(y0);
  precise const float r = (1.0 - ay) * ((1.0 - ax) * d00 + ax * d10) + ay * ((1.0 - ax) * d01 + ax * d11);
  d = r;
  return true;
}

bool SampleRight(RayCastPairGpu pr, float u, float v, out float d) {
  if (!(u >= 0.0 && v >= 0.0 && u <= float(pr.width - 1) && v <= float(pr.height - 1))) return false;
  const int x0 = min(int(floor(u)), pr.width - 2), y0 = min(int(floor(v)), pr.height - 2);
  const uint base = pr.right_offset + uint(y0 * pr.width + x0);
  const float d00 = right_maps[base], d10 = right_maps[base + 1u];
  const float d01 = right_maps[base + uint(pr.width)], d11 = right_maps[base + uint(pr.width) + 1u];
  if (!(Finite(d00) && Finite(d10) && Finite(d01) && Finite(d11))) return false;
  precise const float ax = u - float(x0), ay = v - float(y0);
  precise const float r = (1.0 - ay) * ((1.0 - ax) * d00 + ax * d10) + ay * ((1.0 - ax) * d01 + ax * d11);
  d = r;
  return true;
}

// The cell's vertical line in one pair: height and sigma where it meets the surface, or false.
bool CastPair(RayCastPairGpu pr, float x, float y, out float h, out float sigma) {
  // Camera point of (x, y, 0) and the line's direction in the camera.
  precise const vec3 b = vec3(pr.r00 * x + pr.r01 * y + pr.t0, pr.r10 * x + pr.r11 * y + pr.t1,
                              pr.r20 * x + pr.r21 * y + pr.t2);
  const vec3 m = vec3(pr.r02, pr.r12, pr.r22);
  // Candidate test at the reference height.
  {
    precise const vec3 q = b + p.reference_height_m * m;
    if (!(q.z > 0.0)) return false;
    precise const float u = pr.f_px * q.x / q.z + pr.cx_left_px;
    precise const float v = pr.f_px * q.y / q.z + pr.cy_px;
    precise const float ur = u - (pr.fb_px_m / q.z + pr.d_offset_px);
    const float lo = p.border_px;
    const float hx = float(pr.width - 1) - p.border_px, hy = float(pr.height - 1) - p.border_px;
    if (!(u >= lo && u <= hx && ur >= lo && ur <= hx && v >= lo && v <= hy)) return false;
  }
  precise const vec3 qt = b + p.height_max_m * m, qb = b + p.height_min_m * m;
  if (!(qt.z > 0.0 && qb.z > 0.0)) return false;
  precise const float dut = pr.f_px * qt.x / qt.z - pr.f_px * qb.x / qb.z;
  precise const float dvt = pr.f_px * qt.y / qt.z - pr.f_px * qb.y / qb.z;
  precise const float len = sqrt(dut * dut + dvt * dvt);
  const int n = max(2, int(ceil(len / p.step_px)) + 1);
  precise const float dz = (p.height_min_m - p.height_max_m) / float(n - 1);
  bool prev_ok = false;
  float prev_r = 0.0, prev_d = 0.0, prev_z = 0.0;
  for (int k = 0; k < n; ++k) {
    precise const float z = p.height_max_m + float(k) * dz;
    precise const vec3 q = b + z * m;
    precise const float u = pr.f_px * q.x / q.z + pr.cx_left_px;
    precise const float v = pr.f_px * q.y / q.z + pr.cy_px;
    precise const float dl = pr.fb_px_m / q.z + pr.d_offset_px;
    float d;
    const bool ok = SampleLeft(pr, u, v, d);
    precise const float r = dl - d;
    if (ok && prev_ok && prev_r > 0.0 && r <= 0.0) {
      if (abs(d - prev_d) > p.max_jump_px) return false;
      precise const float t = prev_r / (prev_r - r);
      precise const float zc = prev_z + t * (z - prev_z);
      precise const vec3 qc = b + zc * m;
      precise const float uc = pr.f_px * qc.x / qc.z + pr.cx_left_px;
      precise const float vc = pr.f_px * qc.y / qc.z + pr.cy_px;
      precise const float dc = pr.fb_px_m / qc.z + pr.d_offset_px;
      if (pr.has_right != 0u) {
        float dr;
        if (!SampleRight(pr, uc - dc, vc, dr)) return false;
        if (abs(dr - dc) > p.max_lr_diff_px) return false;
      }
      precise const float slope = pr.fb_px_m * abs(m.z) / (qc.z * qc.z);
      h = zc;
      sigma = p.disparity_sigma_px / slope;
      return true;
    }
    prev_ok = ok;
    prev_r = r;
    prev_d = d;
    prev_z = z;
  }
  return false;
}

void main() {
  const uint col = gl_GlobalInvocationID.x;
  const uint local_row = gl_GlobalInvocationID.y;
  if (col >= p.grid_width || local_row >= p.strip_rows) return;
  const uint row = p.row0 + local_row;
  const uint cell = local_row * p.grid_width + col;
  precise const float x = p.x0_m + float(col) * p.posting_m;
  precise const float y = p.y0_m - float(row) * p.posting_m;
  RayCastAccumGpu a;
  if (p.first_batch != 0u) {
    a.sum_w = 0.0;
    a.sum_wh = 0.0;
    a.best_sigma_m = 0.0;
    a.best_pair = -1;
    a.count = 0u;
  } else {
    a = accum[cell];
  }
  for (uint i = 0u; i < p.num_pairs; ++i) {
    const RayCastPairGpu pr = pairs[i];
    float h, sigma;
    if (!CastPair(pr, x, y, h, sigma)) continue;
    precise const float w = 1.0 / (sigma * sigma);
    a.sum_w = a.sum_w + w;
    a.sum_wh = a.sum_wh + w * h;
    a.count += 1u;
    if (a.best_pair < 0 || sigma < a.best_sigma_m) {
      a.best_sigma_m = sigma;
      a.best_pair = pr.index;
    }
  }
  if (p.last_batch == 0u) {
    accum[cell] = a;
    return;
  }
  const uint plane = p.grid_width * p.strip_rows;
  if (a.count == 0u) {
    dem[cell] = TN_NAN;
    dem[plane + cell] = TN_NAN;
    dem[2u * plane + cell] = 0.0;
    dem[3u * plane + cell] = -1.0;
  } else {
    precise const float hm = a.sum_wh / a.sum_w;
    precise const float sm = 1.0 / sqrt(a.sum_w);
    dem[cell] = hm;
    dem[plane + cell] = sm;
    dem[2u * plane + cell] = float(a.count);
    dem[3u * plane + cell] = float(a.best_pair);
  }
}
