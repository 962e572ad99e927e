// The dense stages of horizon detection under one name per implementation: ref:: (plain
// reference loops, the specification), fast:: (the fast CPU path) and vk:: (Vulkan kernels
// recorded into a gpu::Recorder, detect_stages_vk.h). The detector chains them; parity tests call
// them directly.
//
// Contract:
//  1. Edge count (features.h): uint8 in [0, 49]. Integer: bit-exact.
//  2. Pixel log-likelihood ratio llr(x, y) = table[v(x, y) * 50 + edge_count(x, y)], float, with
//     v = DetrendedIntensity(grey(x, y), x, y, trend) (integer);
//     the table (kLlrTableSize floats) holds log p(o | sky) - log p(o | ground) + log prior
//     ratio, clamped. A lookup: bit-exact.
//  3. Column prefix sums, prefix(x, 0) = 0, prefix(x, k + 1) = prefix(x, k) + llr(x, k) for
//     k < H, a (W) x (H + 1) float image; sequential float additions in row order (the shader
//     marks them precise): bit-exact.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/image.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/features.h"

namespace terranav::horizon {

inline constexpr int kEdgeLevels = 50;  // edge counts 0..49

// The detrended intensity feature of SkyTrend (detect.h), integer on every backend.
inline int DetrendedIntensity(int grey, int x, int y, const SkyTrend& t) {
  const int base = t.row_base.empty() ? 128 : t.row_base[y];
  const int trend = base + ((t.bx_q16 * x) >> 16);
  const int v = grey - trend + 128;
  return v < 0 ? 0 : (v > 255 ? 255 : v);
}
inline constexpr int kLlrTableSize = 256 * kEdgeLevels;  // index grey * 50 + edge_count

// Model -> lookup tables (detect_model.cc).
// table: kLlrTableSize entries of the clamped sky-minus-ground log-likelihood ratio.
std::vector<float> BuildLlrTable(const SkyGroundModel& model, double max_abs_llr);
// The same, computed only at `bins` (all when null); other entries are left as they are.
void FillLlrTable(const SkyGroundModel& model, double max_abs_llr, const std::vector<int>* bins,
                  std::vector<float>* table);
// 256 entries: the same ratio from intensity alone (edge density marginalised out).
std::vector<float> BuildIntensityLlrTable(const SkyGroundModel& model, double max_abs_llr);

// Feature histograms (kLlrTableSize bins) of the pixels taken as sky and as ground.
struct SideHistograms {
  std::vector<double> sky, ground;
  SideHistograms() : sky(kLlrTableSize, 0.0), ground(kLlrTableSize, 0.0) {}
};
// MAP-EM (Dempster et al. 1977; conjugate priors as pseudo-counts): refits the two sky and the
// two ground Gaussians to the histograms, starting from `current` and shrinking towards `prior`;
// the sky components stay within reach of their priors' intensities (the sky is homogeneous).
SkyGroundModel ReestimateModel(const SkyGroundModel& prior, const SkyGroundModel& current,
                               const SideHistograms& hist, int iterations);

// Maximum-likelihood single Gaussian of a histogram (variances floored); weight 1. Returns false
// when the histogram is empty.
bool FitSingleGaussian(const std::vector<double>& hist, FeatureGaussian* g);
// Sum over the bins of hist * log N(x_bin; g).
double HistogramLogLikelihood(const std::vector<double>& hist, const FeatureGaussian& g);
// Log-likelihood of hist under a two-component mixture fitted by EM from SplitGaussian(single).
double TwoComponentLogLikelihood(const std::vector<double>& hist, const FeatureGaussian& single);
// Bhattacharyya distance between two Gaussians (Bhattacharyya 1943).
double BhattacharyyaDistance(const FeatureGaussian& a, const FeatureGaussian& b);
// Mean edge density of a histogram's pixels (0 when empty).
double MeanEdgeDensity(const std::vector<double>& hist);
// Two components from one: the same covariance with the intensity variance halved, means
// moved by half a standard deviation of intensity down (first) and up (second).
void SplitGaussian(const FeatureGaussian& g, FeatureGaussian* darker, FeatureGaussian* brighter);

// Otsu's (1979) threshold of a 256-bin histogram: the last bin of the darker class that
// maximises the between-class variance (ties to the lower bin); 0 for an empty or one-valued
// histogram. Shared by the detector and the Otsu baseline (baselines_cpu.cc).
int OtsuThreshold(const std::array<double, 256>& hist);

// ref:: the plain reference loops (the specification; Backend::kCpuReference runs them).
namespace ref {
// Stage 1: ComputeEdgeCountReference (features.h).
void EdgeCount(ImageView<const uint8_t> grey, int edge_threshold, ImageView<uint8_t> edge_count);
void PixelLlr(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
              const std::vector<float>& table, const SkyTrend& trend, ImageView<float> llr);
// prefix: width W, height H + 1.
void ColumnPrefix(ImageView<const float> llr, ImageView<float> prefix);
}  // namespace ref

// fast:: the fast CPU path (Backend::kCpu), bit-exact with ref:: (detect_parity_test.cc).
namespace fast {
// Stage 1 (features_cpu.cc): branch-free interior loops the compiler vectorises (Sobel, direct
// 7-sums), the clamped borders as in the reference.
void EdgeCount(ImageView<const uint8_t> grey, int edge_threshold, ImageView<uint8_t> edge_count);
// Stages 2 and 3 fused (detect_cpu.cc): the same additions in the same order as
// ref::PixelLlr + ref::ColumnPrefix, without the llr image; the trend along a row in 16.16 steps.
// prefix: width W, height H + 1.
void LlrPrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
               const std::vector<float>& table, const SkyTrend& trend, ImageView<float> prefix);
}  // namespace fast

}  // namespace terranav::horizon
