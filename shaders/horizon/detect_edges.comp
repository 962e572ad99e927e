// Sobel edge flags for horizon detection. CPU reference: ComputeEdgeCountReference step 1
// (src/horizon/features_cpu.cc). Parity class: bit-exact (tests/testing/tolerances.h,
// kHorizonFeaturesExact). Integer arithmetic, clamp-to-edge, edge when |gx| + |gy| >= threshold.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Grey { uint pixels[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Edges { uint edges[]; };
layout(push_constant) uniform Push { HorizonEdgePush p; };

int At(int x, int y) {
  const uint xx = uint(clamp(x, 0, int(p.width) - 1));
  const uint yy = uint(clamp(y, 0, int(p.height) - 1));
  return int(TN_LOAD_U8(pixels, yy * p.in_stride_bytes + xx));
}

void main() {
  const int x = int(gl_GlobalInvocationID.x);
  const int y = int(gl_GlobalInvocationID.y);
  if (x >= int(p.width) || y >= int(p.height)) return;
  const int gx = (At(x + 1, y - 1) + 2 * At(x + 1, y) + At(x + 1, y + 1)) -
                 (At(x - 1, y - 1) + 2 * At(x - 1, y) + At(x - 1, y + 1));
  const int gy = (At(x - 1, y + 1) + 2 * At(x, y + 1) + At(x + 1, y + 1)) -
                 (At(x - 1, y - 1) + 2 * At(x, y - 1) + At(x + 1, y - 1));
  edges[uint(y) * p.out_stride + uint(x)] = (abs(gx) + abs(gy) >= int(p.threshold)) ? 1u : 0u;
}
