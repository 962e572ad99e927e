// Winner-take-all with OpenCV's uniqueness rule and parabola sub-pixel step, left and right maps.
// CPU reference: ref::WinnerTakeAll and ref::RightDisparity (src/stereo/disparity_cpu.cc),
// stages.h items 4-6. Parity class: bit-exact (tests/testing/tolerances.h, kDisparityExact).
// One invocation per two horizontally adjacent pixels (int16 maps are written a uint at a time).
// The sub-pixel floor division is done on a non-negative numerator: with S(d*) the minimum of its
// neighbours, num = 16 (a - b) + den >= -15 den, so floor(num / 2den) = (num + 16 den) / 2den - 8.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Sum { uint sum[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Left { uint left[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Right { uint right[]; };
layout(push_constant) uniform Push { WtaPush p; };

const int kInvalid = -32768;

uint SumAt(uint yl, uint x, uint d) {
  const uint i = (yl * p.width + x) * p.dp + d;
  const uint w = sum[i >> 1];
  return (i & 1u) != 0u ? (w >> 16) : (w & 0xffffu);
}

int Subpixel(int a, int c, int b) {
  const int den = max(a + b - 2 * c, 1);
  const int num = (a - b) * 16 + den;
  return (num + 16 * den) / (2 * den) - 8;
}

int LeftQ4(uint yl, uint x) {
  const int nd = int(p.num_disparities);
  int best = 0;
  int s_best = int(SumAt(yl, x, 0u));
  for (int d = 1; d < nd; ++d) {
    const int s = int(SumAt(yl, x, uint(d)));
    if (s < s_best) {
      s_best = s;
      best = d;
    }
  }
  const int u = int(p.uniqueness_ratio);
  for (int d = 0; d < nd; ++d) {
    if (abs(d - best) > 1 && int(SumAt(yl, x, uint(d))) * (100 - u) < s_best * 100) return kInvalid;
  }
  int v = (p.min_disparity + best) * 16;
  if (p.subpixel != 0u && best > 0 && best < nd - 1) {
    v += Subpixel(int(SumAt(yl, x, uint(best - 1))), s_best, int(SumAt(yl, x, uint(best + 1))));
  }
  return v;
}

int RightQ4(uint yl, int xr) {
  const int nd = int(p.num_disparities);
  const int base = xr + p.min_disparity;
  const int d_lo = max(0, -base);
  const int d_hi = min(nd, int(p.width) - base);  // exclusive
  if (d_lo >= d_hi) return kInvalid;
  int best = d_lo;
  int s_best = int(SumAt(yl, uint(base + d_lo), uint(d_lo)));
  for (int d = d_lo + 1; d < d_hi; ++d) {
    const int s = int(SumAt(yl, uint(base + d), uint(d)));
    if (s < s_best) {
      s_best = s;
      best = d;
    }
  }
  int v = (p.min_disparity + best) * 16;
  if (p.subpixel != 0u && best - 1 >= d_lo && best + 1 < d_hi) {
    v += Subpixel(int(SumAt(yl, uint(base + best - 1), uint(best - 1))), s_best,
                  int(SumAt(yl, uint(base + best + 1), uint(best + 1))));
  }
  return v;
}

void main() {
  const uint pair = gl_GlobalInvocationID.x;
  const uint yl = gl_GlobalInvocationID.y;
  const uint x0 = pair * 2u;
  if (x0 >= p.width || yl >= p.rows) return;
  const bool two = x0 + 1u < p.width;
  const int l0 = LeftQ4(yl, x0);
  const int l1 = two ? LeftQ4(yl, x0 + 1u) : kInvalid;
  const int r0 = RightQ4(yl, int(x0));
  const int r1 = two ? RightQ4(yl, int(x0) + 1) : kInvalid;
  const uint o = ((p.y0 + yl) * p.disp_stride >> 1) + pair;
  left[o] = (uint(l0) & 0xffffu) | (uint(l1) << 16);
  right[o] = (uint(r0) & 0xffffu) | (uint(r1) << 16);
}
