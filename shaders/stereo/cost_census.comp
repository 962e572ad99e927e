// Census matching cost (Hamming distance of census codes). CPU reference: ref::CensusCost
// (src/stereo/cost_cpu.cc), stages.h item 2. Parity class: bit-exact (tests/testing/tolerances.h,
// kCostExact).
// One invocation per (pixel, 4 consecutive disparities): it writes one uint of the uint8 strip
// C[(yl * width + x) * dp + d], so no two invocations share a word. Disparities d >= D (padding)
// are written as 0 and never read.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer CodesL { uvec2 codes_l[]; };
layout(std430, set = 0, binding = 1) readonly buffer CodesR { uvec2 codes_r[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Cost { uint cost[]; };
layout(push_constant) uniform Push { CostCensusPush p; };

void main() {
  const uint quads = p.dp >> 2;
  const uint i = gl_GlobalInvocationID.x;  // x * quads + q
  const uint yl = gl_GlobalInvocationID.y;
  if (i >= p.width * quads || yl >= p.rows) return;
  const uint x = i / quads;
  const uint q = i - x * quads;
  const uint y = p.y0 + yl;
  const uvec2 cl = codes_l[y * p.codes_stride + x];
  uint word = 0u;
  for (uint k = 0u; k < 4u; ++k) {
    const uint d = q * 4u + k;
    uint c = 0u;
    if (d < p.num_disparities) {
      const int xr = int(x) - (p.min_disparity + int(d));
      if (xr < 0 || xr >= int(p.width)) {
        c = p.max_cost;
      } else {
        const uvec2 cr = codes_r[y * p.codes_stride + uint(xr)];
        c = uint(bitCount(cl.x ^ cr.x) + bitCount(cl.y ^ cr.y));
      }
    }
    word |= c << (8u * k);
  }
  cost[(yl * p.width + x) * quads + q] = word;
}
