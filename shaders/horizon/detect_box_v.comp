// Vertical box sum of the horizontal sums -> 8-bit edge counts for horizon detection. CPU
// reference: ComputeEdgeCountReference step 3 (src/horizon/features_cpu.cc). Parity class:
// bit-exact (tests/testing/tolerances.h, kHorizonFeaturesExact). Clamp-to-edge row indices;
// each invocation writes 4 horizontally adjacent pixels as one packed uint (no byte races).
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer In { uint values[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { uint packed_counts[]; };
layout(push_constant) uniform Push { HorizonBoxPush p; };

void main() {
  const uint q = gl_GlobalInvocationID.x;  // pixels 4q .. 4q+3
  const int y = int(gl_GlobalInvocationID.y);
  if (4u * q >= p.width || y >= int(p.height)) return;
  const int r = int(p.radius);
  uint word = 0u;
  for (uint i = 0u; i < 4u; ++i) {
    const uint x = 4u * q + i;
    if (x >= p.width) break;
    uint s = 0u;
    for (int d = -r; d <= r; ++d) {
      s += values[uint(clamp(y + d, 0, int(p.height) - 1)) * p.in_stride + x];
    }
    word |= (s & 0xffu) << (8u * i);
  }
  packed_counts[(uint(y) * p.out_stride) / 4u + q] = word;
}
