// Runtime self-check kernel: out[i] = in[i] + value. CPU reference: the loop in
// tests/gpu/gpu_test.cc. Parity class: bit-exact. Exercises bindings, push constants, spec
// constants (workgroup size) and the Recorder's automatic barriers in chained dispatches.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;
layout(std430, set = 0, binding = 0) readonly buffer In { uint src[]; };
layout(std430, set = 0, binding = 1) writeonly buffer Out { uint dst[]; };
layout(push_constant) uniform Push { AddU32Push p; };

void main() {
  const uint i = gl_GlobalInvocationID.y * (gl_NumWorkGroups.x * gl_WorkGroupSize.x) + gl_GlobalInvocationID.x;
  if (i >= p.count) return;
  dst[i] = src[i] + p.value;
}
