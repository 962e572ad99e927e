// Body of sgm.comp and sgm_subgroup.comp (see their header comments); included after #version.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require
// The loops over an invocation's DPT disparities are [[unroll]]: the arrays then stay in
// registers. Without the hint lavapipe unrolled at most 32 iterations, and with DPT > 32 (spans
// above 256 at its subgroup of 8) the sums went wrong after about 16384 / DPT steps of a line.
#extension GL_EXT_control_flow_attributes : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;
layout(constant_id = 3) const uint DPT = 4u;

layout(std430, set = 0, binding = 0) readonly buffer Cost { uint cost[]; };
layout(std430, set = 0, binding = 1) readonly buffer Image { uint pixels[]; };
layout(std430, set = 0, binding = 2) readonly buffer CarryIn { uint carry_in[]; };
layout(std430, set = 0, binding = 3) buffer Sum { uint sum[]; };
layout(std430, set = 0, binding = 4) writeonly buffer CarryOut { uint carry_out[]; };
layout(push_constant) uniform Push { SgmPush p; };

const uint kBig = 0x0fffffffu;

shared uint s_min[2][gl_WorkGroupSize.y][gl_WorkGroupSize.x];
shared uint s_first[2][gl_WorkGroupSize.y][gl_WorkGroupSize.x];
shared uint s_last[2][gl_WorkGroupSize.y][gl_WorkGroupSize.x];

// Start (sx, syl) in strip rows and length of path line `line` (len 0 past the last line).
void LineGeometry(int line, out int sx, out int syl, out int len) {
  const int W = int(p.width);
  const int R = int(p.rows);
  const int dx = p.dx;
  const int dy = p.dy;
  sx = 0;
  syl = 0;
  len = 0;
  if (dy == 0) {
    if (line < R) {
      syl = line;
      sx = dx > 0 ? 0 : W - 1;
      len = W;
    }
    return;
  }
  const int first_row = dy > 0 ? 0 : R - 1;
  const int num_lines = dx == 0 ? W : W + R - 1;
  if (line >= num_lines) return;
  if (line < W) {
    sx = line;
    syl = first_row;
  } else {
    sx = dx > 0 ? 0 : W - 1;
    syl = first_row + dy * (line - W + 1);
  }
  len = dy > 0 ? R - syl : syl + 1;
  if (dx > 0) len = min(len, W - sx);
  if (dx < 0) len = min(len, sx + 1);
}

void main() {
  const uint t = gl_LocalInvocationID.x;
  const uint ly = gl_LocalInvocationID.y;
  const uint T = gl_WorkGroupSize.x;
  const uint line = gl_WorkGroupID.x * gl_WorkGroupSize.y + ly;
  const int W = int(p.width);
  const int R = int(p.rows);
  const int dx = p.dx;
  const int dy = p.dy;
  const uint d0 = t * DPT;

  // Line geometry within the strip: start (sx, syl) and length len; the loop runs the longest
  // length of the workgroup's lines (uniform, so barriers stay in uniform control flow).
  const int first_row = dy > 0 ? 0 : R - 1;
  const int last_row = dy > 0 ? R - 1 : 0;
  int sx = 0, syl = 0, len = 0;
  LineGeometry(int(line), sx, syl, len);
  int steps = 0;
  for (uint k = 0u; k < gl_WorkGroupSize.y; ++k) {
    int ox, oy, olen;
    LineGeometry(int(gl_WorkGroupID.x * gl_WorkGroupSize.y + k), ox, oy, olen);
    steps = max(steps, olen);
  }
  // One subgroup per workgroup (uniform): a subgroup barrier orders the shared-memory exchange,
  // or subgroup operations replace it. The size test as well: lavapipe reported one subgroup for
  // a line of 9 or 10 invocations at subgroup size 8, and the exchange then raced (the layouts of
  // spans above 256 may use more invocations than a subgroup holds; SgmSpanAbove256 in
  // tests/stereo/stereo_parity_test.cc).
  const bool one_subgroup =
      gl_NumSubgroups == 1u && gl_WorkGroupSize.x * gl_WorkGroupSize.y <= gl_SubgroupSize;
#ifdef TN_SGM_SUBGROUP_OPS
  // Lanes of the invocations holding the neighbouring disparities (the mapping of invocations to
  // subgroup lanes is the driver's, so it goes through shared memory once).
  s_min[0][ly][t] = gl_SubgroupInvocationID;
  barrier();
  const uint lane_left = s_min[0][ly][t > 0u ? t - 1u : t];
  const uint lane_right = s_min[0][ly][t + 1u < T ? t + 1u : t];
  barrier();
#endif

  uint Lp[DPT];
  uint L[DPT];
  uint C[DPT];
  bool have_prev = false;
  [[unroll]] for (uint k = 0u; k < DPT; ++k) Lp[k] = kBig;
  if (len > 0 && dy != 0 && syl == first_row && p.has_carry_in != 0u) {
    const int xq = sx - dx;
    if (xq >= 0 && xq < W) {
      have_prev = true;
      const uint base = (uint(xq) * p.dp + d0) >> 1;
      [[unroll]] for (uint j = 0u; j < DPT / 2u; ++j) {
        const uint w = carry_in[base + j];
        Lp[2u * j] = w & 0xffffu;
        Lp[2u * j + 1u] = w >> 16;
      }
      [[unroll]] for (uint k = 0u; k < DPT; ++k) {
        if (d0 + k >= p.num_disparities) Lp[k] = kBig;
      }
    }
  }

  uint par = 0u;
  for (int s = 0; s < steps; ++s) {
    const bool live = s < len;
    uint lmin = kBig;
    [[unroll]] for (uint k = 0u; k < DPT; ++k) lmin = min(lmin, Lp[k]);
#ifdef TN_SGM_SUBGROUP_OPS
    uint g_min = lmin, g_left = kBig, g_right = kBig;
    if (T > 1u && one_subgroup) {  // uniform: the whole workgroup is this subgroup
      g_min = subgroupMin(lmin);
      g_left = subgroupShuffle(Lp[DPT - 1u], lane_left);
      g_right = subgroupShuffle(Lp[0], lane_right);
    } else if (T > 1u) {
#else
    if (T > 1u) {  // T is a specialisation constant: with one invocation per line, no exchange
#endif
      s_min[par][ly][t] = lmin;
      s_first[par][ly][t] = Lp[0];
      s_last[par][ly][t] = Lp[DPT - 1u];
      if (one_subgroup) {
        subgroupBarrier();
      } else {
        barrier();
      }
    }
    if (live) {
      const int x = sx + s * dx;
      const int yl = syl + s * dy;
      const uint cbase = ((uint(yl) * p.width + uint(x)) * p.dp + d0) >> 2;
      [[unroll]] for (uint j = 0u; j < DPT / 4u; ++j) {
        const uint w = cost[cbase + j];
        C[4u * j] = w & 0xffu;
        C[4u * j + 1u] = (w >> 8) & 0xffu;
        C[4u * j + 2u] = (w >> 16) & 0xffu;
        C[4u * j + 3u] = w >> 24;
      }
      if (have_prev) {
        uint m = lmin;
        uint left = kBig, right = kBig;
#ifdef TN_SGM_SUBGROUP_OPS
        if (T > 1u && one_subgroup) {
          m = g_min;
          if (t > 0u) left = g_left;
          if (t + 1u < T) right = g_right;
        } else if (T > 1u) {
#else
        if (T > 1u) {
#endif
          for (uint j = 0u; j < T; ++j) m = min(m, s_min[par][ly][j]);
          if (t > 0u) left = s_last[par][ly][t - 1u];
          if (t + 1u < T) right = s_first[par][ly][t + 1u];
        }
        uint p2e = p.p2;
        if (p.edge_adaptive != 0u) {
          const uint y = p.y0 + uint(yl);
          const uint ip = TN_LOAD_U8(pixels, y * p.image_stride_bytes + uint(x));
          const uint yq = uint(int(y) - dy);
          const uint iq = TN_LOAD_U8(pixels, yq * p.image_stride_bytes + uint(x - dx));
          const uint diff = ip > iq ? ip - iq : iq - ip;
          p2e = max(p.p1 + 1u, (p.p2 * 16u) / (16u + diff));
        }
        const uint jump = m + p2e;
        [[unroll]] for (uint k = 0u; k < DPT; ++k) {
          const uint lo = k == 0u ? left : Lp[k - 1u];
          const uint hi = k == DPT - 1u ? right : Lp[k + 1u];
          const uint best = min(min(Lp[k], jump), min(lo, hi) + p.p1);
          L[k] = C[k] + best - m;
        }
      } else {
        [[unroll]] for (uint k = 0u; k < DPT; ++k) L[k] = C[k];
      }
      [[unroll]] for (uint k = 0u; k < DPT; ++k) {
        if (d0 + k >= p.num_disparities) L[k] = kBig;
      }
      const uint sbase = ((uint(yl) * p.width + uint(x)) * p.dp + d0) >> 1;
      if (p.sum_mode == 1u) {
        [[unroll]] for (uint j = 0u; j < DPT / 2u; ++j) {
          const uint lo = d0 + 2u * j < p.num_disparities ? L[2u * j] : 0u;
          const uint hi = d0 + 2u * j + 1u < p.num_disparities ? L[2u * j + 1u] : 0u;
          sum[sbase + j] = lo | (hi << 16);
        }
      } else if (p.sum_mode == 2u) {
        [[unroll]] for (uint j = 0u; j < DPT / 2u; ++j) {
          const uint lo = d0 + 2u * j < p.num_disparities ? L[2u * j] : 0u;
          const uint hi = d0 + 2u * j + 1u < p.num_disparities ? L[2u * j + 1u] : 0u;
          const uint old = sum[sbase + j];
          sum[sbase + j] = ((old & 0xffffu) + lo) | (((old >> 16) + hi) << 16);
        }
      }
      if (p.write_carry_out != 0u && dy != 0 && yl == last_row) {
        const uint base = (uint(x) * p.dp + d0) >> 1;
        [[unroll]] for (uint j = 0u; j < DPT / 2u; ++j) {
          carry_out[base + j] = (L[2u * j] & 0xffffu) | ((L[2u * j + 1u] & 0xffffu) << 16);
        }
      }
      [[unroll]] for (uint k = 0u; k < DPT; ++k) Lp[k] = L[k];
      have_prev = true;
    }
    par ^= 1u;
  }
}
