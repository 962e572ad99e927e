// Window sums of an 8-bit image for NCC: (sum I, sum I^2) over a (2r+1)^2 window, clamp to edge,
// exact integers. CPU reference: the sums inside ref::NccCost (src/stereo/cost_cpu.cc), stages.h
// item 2. Parity class: bit-exact (integers; checked through the NCC cost, kNccCostMaxDiff).
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Image { uint pixels[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Stats { uvec2 stats[]; };
layout(push_constant) uniform Push { NccStatsPush p; };

void main() {
  const uint x = gl_GlobalInvocationID.x;
  const uint y = gl_GlobalInvocationID.y;
  if (x >= p.width || y >= p.height) return;
  const int r = int(p.radius);
  uint s = 0u, ss = 0u;
  for (int j = -r; j <= r; ++j) {
    const uint yy = uint(clamp(int(y) + j, 0, int(p.height) - 1));
    for (int i = -r; i <= r; ++i) {
      const uint xx = uint(clamp(int(x) + i, 0, int(p.width) - 1));
      const uint v = TN_LOAD_U8(pixels, yy * p.stride_bytes + xx);
      s += v;
      ss += v * v;
    }
  }
  stats[y * p.width + x] = uvec2(s, ss);
}
