// Column prefix sums of the log-likelihood ratio for horizon detection. CPU reference:
// ref::ColumnPrefix (src/horizon/detect_cpu.cc). Parity class: bit-exact
// (tests/testing/tolerances.h, kHorizonPrefixExact): one invocation per column adds the rows in
// the reference's order, and `precise` forbids reassociation and contraction.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Llr { float llr[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Prefix { float prefix[]; };
layout(push_constant) uniform Push { HorizonPrefixPush p; };

void main() {
  const uint x = gl_GlobalInvocationID.x;
  if (x >= p.width) return;
  precise float s = 0.0;
  prefix[x] = s;
  for (uint y = 0u; y < p.height; ++y) {
    s = s + llr[y * p.in_stride + x];
    prefix[(y + 1u) * p.out_stride + x] = s;
  }
}
