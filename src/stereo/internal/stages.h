// The stages of the stereo pipeline under one name per implementation: ref:: (stages_cpu.h,
// reference loops, the specification; Backend::kCpuReference), fast:: (stages_fast.h, the fast
// CPU path's row kernels at a selectable SIMD level; Backend::kCpu) and vk:: (stages_vk.h, Vulkan
// kernels recorded into a gpu::Recorder). The public classes only chain stages; parity tests call
// the stages directly (tests/stereo/stereo_fast_parity_test.cc, stereo_parity_test.cc).
//
// Contract (integer end to end for census; both implementations follow it to the bit):
//  1. Census codes of left and right (census.h documents bits and borders).
//  2. Matching cost C(x, y, d), d in [0, D), disparity = min_disparity + d, uint8:
//     census: popcount(codeL(x, y) ^ codeR(x - disparity, y)); where x - disparity is outside
//     [0, W) the cost is the window's bit count (the maximum).
//     NCC: zero-mean NCC rho over a (2r+1)^2 window (n pixels), both windows clamp-to-edge;
//     sums are exact integers: cov = n*sum(LR) - sum(L)*sum(R), var = n*sum(L^2) - sum(L)^2;
//     rho = cov / sqrt(varL * varR) in floating point (CPU: double; rho = 0 when varL * varR
//     is 0); C = uint8(clamp(round(63.5 * (1 - rho)), 0, 127)) (round half away from zero);
//     where x - disparity is outside [0, W) C = 127. (NCC parity: within the written
//     tolerance of tolerances.h, not bit-exact, because of float rounding before quantisation.)
//  3. SGM (Hirschmueller 2008) along paths r: L_r(p, d) = C(p, d) + min(L_r(q, d),
//     L_r(q, d-1) + P1, L_r(q, d+1) + P1, m_r(q) + P2e) - m_r(q), q = p - r, m_r(q) =
//     min_k L_r(q, k); L_r(first pixel of the path, d) = C(p, d). P2e = P2, or when
//     p2_edge_adaptive: max(P1 + 1, P2 * 16 / (16 + |I(p) - I(q)|)) (integer division, I = left
//     grey). Paths: 1 = left to right (the papers' scan-line DP); 4 = + right to left, top to
//     bottom, bottom to top; 8 = + the four diagonals. S(p, d) = sum_r L_r(p, d), uint16.
//  4. WTA: d* = argmin_d S (ties: smallest d). Uniqueness (OpenCV's rule): invalid if some d with
//     |d - d*| > 1 has S(d) * (100 - uniqueness_ratio) < S(d*) * 100.
//  5. Sub-pixel (OpenCV's): for 0 < d* < D-1, den = max(S(d*-1) + S(d*+1) - 2 S(d*), 1);
//     q4 = (min_disparity + d*) * 16 + floor(((S(d*-1) - S(d*+1)) * 16 + den) / (2 den)) with a
//     floor division (implementations must not rely on truncation of negative quotients);
//     else q4 = (min_disparity + d*) * 16. Output int16 x16 fixed point, invalid =
//     kInvalidDisparityQ4 (INT16_MIN).
//  6. Right map: for right pixel xr the same from S(xr + min_disparity + d, y, d) over the d
//     with xr + min_disparity + d in [0, W) (no uniqueness test; sub-pixel only where d*-1 and
//     d*+1 are both in that set; invalid where the set is empty).
//  7. Median 3x3 of each map (clamp to edge; invalid sorts lowest; an invalid centre stays
//     invalid).
//  8. Left-right check: left q4 at x with dl = (q4 + 8) >> 4 (floor), xr = x - dl; invalid if
//     xr outside [0, W), the right map is invalid at xr, or |q4_left - q4_right(xr)| >
//     16 * lr_max_diff_px.
//  9. Speckle removal (CPU only, after download): connected regions (4-neighbour, |q4 step| <=
//     speckle_range * 16) smaller than speckle_window_size pixels become invalid.
#pragma once

#include "stereo/internal/stages_cpu.h"
#include "stereo/internal/stages_fast.h"
#include "stereo/internal/stages_vk.h"
