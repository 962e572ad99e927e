// Per-pixel sky-minus-ground log-likelihood ratio by table lookup for horizon detection. CPU
// reference: ref::PixelLlr (src/horizon/detect_cpu.cc). Parity class: bit-exact
// (tests/testing/tolerances.h, kHorizonLlrExact): the value is copied from the same table.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Grey { uint grey[]; };
layout(std430, set = 0, binding = 1) readonly buffer Counts { uint counts[]; };
layout(std430, set = 0, binding = 2) readonly buffer Table { float table[]; };
layout(std430, set = 0, binding = 3) readonly buffer RowBase { int row_base[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Llr { float llr[]; };
layout(push_constant) uniform Push { HorizonLlrPush p; };

void main() {
  const uint x = gl_GlobalInvocationID.x;
  const uint y = gl_GlobalInvocationID.y;
  if (x >= p.width || y >= p.height) return;
  const int g = int(TN_LOAD_U8(grey, y * p.grey_stride_bytes + x));
  const uint e = TN_LOAD_U8(counts, y * p.count_stride_bytes + x);
  // DetrendedIntensity (src/horizon/internal/detect_stages.h): 32-bit integers, arithmetic shift,
  // clamp.
  const int trend = row_base[y] + ((p.trend_bx_q16 * int(x)) >> 16);
  const uint v = uint(clamp(g - trend + 128, 0, 255));
  llr[y * p.out_stride + x] = table[v * p.table_levels + e];
}
