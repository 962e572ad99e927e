// Every parity and accuracy tolerance of the test suite, in one place. Shader headers quote the
// entry they are held to. Integer stages are exact; float stages have a written bound.
#pragma once

namespace terranav::testing {

// --- parity (CPU reference vs Vulkan on the same input) ---
inline constexpr int kCensusExact = 0;  // census codes: bit-exact
inline constexpr int kHorizonFeaturesExact = 0;  // horizon edge counts (detect_edges/box_*.comp)
inline constexpr double kHorizonLlrExact = 0.0;  // horizon pixel llr: a table lookup (detect_llr)
inline constexpr double kHorizonPrefixExact = 0.0;  // column prefix sums, same order (detect_prefix)
inline constexpr double kViterbiScoreAbs = 1e-9;  // horizon Viterbi vs brute force, double sums
inline constexpr int kCostExact = 0;        // census matching cost (Hamming distance): bit-exact
inline constexpr int kSgmExact = 0;         // SGM sums S (integer costs and penalties): bit-exact
inline constexpr int kDisparityExact = 0;   // WTA, sub-pixel, right map, median, LR check: bit-exact
// NCC cost: rho is float on Vulkan, double on the CPU (both from exact integer window sums);
// |rho error| ~1e-6 moves 63.5 (1 - rho) by ~1e-4, so a cost may differ by one quantisation
// step, and only where it sits that close to a rounding boundary (expected share ~1e-4).
inline constexpr int kNccCostMaxDiff = 1;                    // [cost units]
inline constexpr double kNccCostMaxMismatchFraction = 1e-3;  // share of costs off by one step
// Horizon ray casting (render_raycast.comp vs the CPU reference): float on the GPU, double on
// the CPU, same samples. Elevation angle within 1e-5 rad; the horizon distance may jump to
// another sample where two are that close in angle, so it is compared only where both agree on
// the maximising sample (within one step), and their share is bounded.
inline constexpr double kHorizonParityRad = 1e-5;
inline constexpr double kHorizonParityDistanceMismatchFraction = 0.02;
// Fast CPU horizon (maximum-mipmap skipping) vs the reference: bit-exact (same samples).
inline constexpr double kHorizonFastExact = 0.0;

// --- accuracy (against analytic truth or an independent oracle) ---
inline constexpr double kDistortionRoundTripPx = 1e-9;  // Project(Unproject(p)) vs p
inline constexpr double kRigidRoundTripM = 1e-12;       // (a*b) * inverse(b) vs a
// Horizon profiles of analytic terrains (cone, ridge, crater rim, plain on a sphere) against
// their exact horizons (issue 5): 0.01 degrees.
inline constexpr double kHorizonAnalyticDeg = 0.01;
// Camera horizon curve from an analytic profile: within half a pixel of the exact row.
inline constexpr double kHorizonCurvePx = 0.5;
// Raster horizon camera curves (render_raster.h, EGL sky mask boundary) vs the CPU reference ray
// cast on the same level, per column (issue 5): one pixel.
inline constexpr double kHorizonRasterPx = 1.0;
// GRASS r.horizon against the replica of its own method on the same cells (render_rhorizon_test):
// the same double arithmetic on the same float32 heights, so what is left is r.horizon storing
// degrees as float32 (2^-24 * 90 deg = 5e-6 deg) and printing them through r.what: 1e-4 deg is 20
// times that, and still 500 times below the 0.05 deg at which the two samplers would show.
inline constexpr double kRHorizonReplicaDeg = 1e-4;
// Share of directions within kRHorizonReplicaDeg: the rest is for rays where one sample lies
// within the last bits of the two direction computations (GRASS's PROJ pipeline and ours, which
// differ by ~1e-7 rad on NAD27 UTM) of a cell boundary, so the two pick neighbouring cells; that
// can move the horizon only if the picked cell is the horizon's, a small fraction of 1 %.
inline constexpr double kRHorizonReplicaShare = 0.99;
// Our bilinear reference against r.horizon on the smooth synthetic ridges (10 m posts, Gaussian
// sigma 100 m, crest 100 m high, 500 m away): at the crest, where the horizon is, nearest-cell
// and bilinear heights differ by at most 1/2 |h''| (cell / sqrt 2)^2 = 0.25 m, 0.03 deg at
// 500 m; the median over horizons at least 10 posts away is held to 0.05 deg.
inline constexpr double kRHorizonSmoothBilinearDeg = 0.05;

// --- simulator / renderer (tests/render, tests/sim) ---
inline constexpr double kRenderDepthAnalyticRel = 2e-5;  // rendered depth vs analytic plane (float32 positions)
inline constexpr double kRenderDepthRayCastRel = 1e-4;   // rendered depth vs CPU ray cast of the same DEM
inline constexpr double kRenderRadianceAbs = 1e-4;       // Lambert radiance vs analytic (float32 shading)
inline constexpr double kSkyBoundaryPx = 1.0;            // first ground row vs horizon ray cast, per column
inline constexpr double kDisparityReprojectionPx = 1e-3; // GT disparity vs reprojection through the rig
inline constexpr double kWarpMeanAbsDn = 2.0;            // right warped onto left by GT disparity, noise-free

}  // namespace terranav::testing
