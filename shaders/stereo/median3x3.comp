// 3x3 median of a q4 disparity map. CPU reference: ref::Median3x3 (src/stereo/disparity_cpu.cc),
// stages.h item 7. Parity class: bit-exact (tests/testing/tolerances.h, kDisparityExact).
// Clamp to edge; invalid (INT16_MIN) sorts lowest; an invalid centre stays invalid. The median
// (the 5th smallest of 9) is unique, so the exchange network (Devillard's opt_med9) gives the
// same value as the reference's nth_element. One invocation per two horizontal pixels.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer In { uint src[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { uint dst[]; };
layout(push_constant) uniform Push { MedianPush p; };

const int kInvalid = -32768;

int Load(int x, int y) {
  const uint i = uint(clamp(y, 0, int(p.height) - 1)) * p.in_stride +
                 uint(clamp(x, 0, int(p.width) - 1));
  return bitfieldExtract(int(src[i >> 1]), int(16u * (i & 1u)), 16);
}

#define SORT2(a, b) { const int lo_ = min(v[a], v[b]); v[b] = max(v[a], v[b]); v[a] = lo_; }

int Median(int x, int y) {
  const int centre = Load(x, y);
  if (centre == kInvalid) return kInvalid;
  int v[9];
  int k = 0;
  for (int j = -1; j <= 1; ++j) {
    for (int i = -1; i <= 1; ++i) v[k++] = Load(x + i, y + j);
  }
  SORT2(1, 2) SORT2(4, 5) SORT2(7, 8)
  SORT2(0, 1) SORT2(3, 4) SORT2(6, 7)
  SORT2(1, 2) SORT2(4, 5) SORT2(7, 8)
  SORT2(0, 3) SORT2(5, 8) SORT2(4, 7)
  SORT2(3, 6) SORT2(1, 4) SORT2(2, 5)
  SORT2(4, 7) SORT2(4, 2) SORT2(6, 4)
  SORT2(4, 2)
  return v[4];
}

void main() {
  const uint pair = gl_GlobalInvocationID.x;
  const uint y = gl_GlobalInvocationID.y;
  const uint x0 = pair * 2u;
  if (x0 >= p.width || y >= p.height) return;
  const int m0 = Median(int(x0), int(y));
  const int m1 = x0 + 1u < p.width ? Median(int(x0) + 1, int(y)) : kInvalid;
  dst[(y * p.out_stride >> 1) + pair] = (uint(m0) & 0xffffu) | (uint(m1) << 16);
}
