// Horizontal box sum of the edge flags for horizon detection. CPU reference:
// ComputeEdgeCountReference step 2 (src/horizon/features_cpu.cc). Parity class: bit-exact
// (tests/testing/tolerances.h, kHorizonFeaturesExact). Clamp-to-edge column indices.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer In { uint values[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { uint sums[]; };
layout(push_constant) uniform Push { HorizonBoxPush p; };

void main() {
  const int x = int(gl_GlobalInvocationID.x);
  const int y = int(gl_GlobalInvocationID.y);
  if (x >= int(p.width) || y >= int(p.height)) return;
  const int r = int(p.radius);
  uint s = 0u;
  for (int d = -r; d <= r; ++d) {
    s += values[uint(y) * p.in_stride + uint(clamp(x + d, 0, int(p.width) - 1))];
  }
  sums[uint(y) * p.out_stride + uint(x)] = s;
}
