// Left-right consistency check. CPU reference: ref::LeftRightCheck (src/stereo/disparity_cpu.cc),
// stages.h item 8. Parity class: bit-exact (tests/testing/tolerances.h, kDisparityExact).
// xr = x - floor((q4 + 8) / 16) (arithmetic shift); invalid where xr leaves the image, the right
// map is invalid at xr or differs by more than max_diff_q4. Out of place (the reference updates
// in place; each pixel depends only on its own left value, so the results agree).
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Left { uint left[]; };
layout(std430, set = 0, binding = 1) readonly buffer Right { uint right[]; };
layout(std430, set = 0, binding = 2) writeonly buffer Out { uint dst[]; };
layout(push_constant) uniform Push { LrCheckPush p; };

const int kInvalid = -32768;

int Load16(uint word_index_base_stride, uint x, uint y, bool is_left) {
  const uint i = y * word_index_base_stride + x;
  const uint w = is_left ? left[i >> 1] : right[i >> 1];
  return bitfieldExtract(int(w), int(16u * (i & 1u)), 16);
}

int Check(uint x, uint y) {
  const int q4 = Load16(p.left_stride, x, y, true);
  if (q4 == kInvalid) return kInvalid;
  const int xr = int(x) - ((q4 + 8) >> 4);
  if (xr < 0 || xr >= int(p.width)) return kInvalid;
  const int qr = Load16(p.right_stride, uint(xr), y, false);
  if (qr == kInvalid || abs(q4 - qr) > int(p.max_diff_q4)) return kInvalid;
  return q4;
}

void main() {
  const uint pair = gl_GlobalInvocationID.x;
  const uint y = gl_GlobalInvocationID.y;
  const uint x0 = pair * 2u;
  if (x0 >= p.width || y >= p.height) return;
  const int v0 = Check(x0, y);
  const int v1 = x0 + 1u < p.width ? Check(x0 + 1u, y) : kInvalid;
  dst[(y * p.out_stride >> 1) + pair] = (uint(v0) & 0xffffu) | (uint(v1) << 16);
}
