// Census transform. CPU reference: CensusTransformReference (src/stereo/census_cpu.cc).
// Parity class: bit-exact (tests/testing/tolerances.h, kCensusExact).
// One invocation per pixel; bit order and clamp-to-edge exactly as the reference documents.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Image { uint pixels[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Codes { uvec2 codes[]; };
layout(push_constant) uniform Push { CensusPush p; };

void main() {
  const uint x = gl_GlobalInvocationID.x;
  const uint y = gl_GlobalInvocationID.y;
  if (x >= p.width || y >= p.height) return;
  const int rw = int(p.window_w) / 2;
  const int rh = int(p.window_h) / 2;
  const uint centre = TN_LOAD_U8(pixels, y * p.in_stride_bytes + x);
  uint lo = 0u, hi = 0u;
  for (int dy = -rh; dy <= rh; ++dy) {
    const uint yy = uint(clamp(int(y) + dy, 0, int(p.height) - 1));
    for (int dx = -rw; dx <= rw; ++dx) {
      if (dx == 0 && dy == 0) continue;
      const uint xx = uint(clamp(int(x) + dx, 0, int(p.width) - 1));
      const uint bit = TN_LOAD_U8(pixels, yy * p.in_stride_bytes + xx) < centre ? 1u : 0u;
      hi = (hi << 1) | (lo >> 31);
      lo = (lo << 1) | bit;
    }
  }
  codes[y * p.out_stride + x] = uvec2(lo, hi);
}
