// Zero-mean NCC matching cost. CPU reference: ref::NccCost (src/stereo/cost_cpu.cc) with
// NccQuantise, stages.h item 2. Parity class: tolerance kNccCostMaxDiff (tests/testing/
// tolerances.h): the window sums and cov = n sum(LR) - sum(L) sum(R), var = n sum(X^2) - sum(X)^2
// are exact integers (they fit int32 for windows up to 11x11: n sum(LR) <= 121^2 * 255^2 < 2^31);
// only rho = cov / sqrt(var_l var_r) is float here (double on the CPU), so a cost can differ by
// one quantisation step where 63.5 (1 - rho) lies within a few ulp of a rounding boundary.
// One invocation per (pixel, 4 consecutive disparities), writing one uint of the uint8 strip.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"
#include "common.glsl"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Left { uint left[]; };
layout(std430, set = 0, binding = 1) readonly buffer Right { uint right[]; };
layout(std430, set = 0, binding = 2) readonly buffer StatsL { uvec2 stats_l[]; };
layout(std430, set = 0, binding = 3) readonly buffer StatsR { uvec2 stats_r[]; };
layout(std430, set = 0, binding = 4) writeonly buffer Cost { uint cost[]; };
layout(push_constant) uniform Push { CostNccPush p; };

const uint kMaxCost = 127u;

uint Quantise(int cov, int var_l, int var_r) {
  precise float rho = 0.0;
  if (var_l > 0 && var_r > 0) {
    precise float den = sqrt(float(var_l)) * sqrt(float(var_r));
    rho = float(cov) / den;
  }
  precise float c = floor(63.5 * (1.0 - rho) + 0.5);
  return uint(clamp(c, 0.0, float(kMaxCost)));
}

void main() {
  const uint quads = p.dp >> 2;
  const uint i = gl_GlobalInvocationID.x;
  const uint yl = gl_GlobalInvocationID.y;
  if (i >= p.width * quads || yl >= p.rows) return;
  const uint x = i / quads;
  const uint q = i - x * quads;
  const uint y = p.y0 + yl;
  const int r = int(p.radius);
  const int n = (2 * r + 1) * (2 * r + 1);
  const int W = int(p.width);
  const uvec2 sl = stats_l[y * p.width + x];
  uint word = 0u;
  for (uint k = 0u; k < 4u; ++k) {
    const uint d = q * 4u + k;
    uint c = 0u;
    if (d < p.num_disparities) {
      const int xr = int(x) - (p.min_disparity + int(d));
      if (xr < 0 || xr >= W) {
        c = kMaxCost;
      } else {
        int slr = 0;
        for (int j = -r; j <= r; ++j) {
          const uint yy = uint(clamp(int(y) + j, 0, int(p.height) - 1));
          for (int ii = -r; ii <= r; ++ii) {
            const uint xa = uint(clamp(int(x) + ii, 0, W - 1));
            const uint xb = uint(clamp(xr + ii, 0, W - 1));
            const int a = int(TN_LOAD_U8(left, yy * p.left_stride_bytes + xa));
            const int b = int(TN_LOAD_U8(right, yy * p.right_stride_bytes + xb));
            slr += a * b;
          }
        }
        const uvec2 sr = stats_r[y * p.width + uint(xr)];
        const int cov = n * slr - int(sl.x) * int(sr.x);
        const int var_l = n * int(sl.y) - int(sl.x) * int(sl.x);
        const int var_r = n * int(sr.y) - int(sr.x) * int(sr.x);
        c = Quantise(cov, var_l, var_r);
      }
    }
    word |= c << (8u * k);
  }
  cost[(yl * p.width + x) * quads + q] = word;
}
