// Dense stereo matching: census (Zabih & Woodfill 1994) or zero-mean NCC costs aggregated by
// semi-global matching (Hirschmueller 2008), winner-take-all with OpenCV's uniqueness and
// sub-pixel rules, left-right check, median and speckle filters. OpenCV's StereoSGBM shape:
// Create() then Compute(), x16 fixed-point int16 disparities. The stage contract is in
// src/stereo/internal/stages.h; the CPU reference, the fast CPU path and Vulkan agree on it.
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "terranav/core/backend.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::stereo {

// Invalid disparity in the x16 fixed-point maps (occluded, not unique, filtered out).
inline constexpr int16_t kInvalidDisparityQ4 = std::numeric_limits<int16_t>::min();

// The widest disparity range, num_disparities <= kMaxNumDisparities: about twice the 280 px the
// lander's innermost ring spans at 1024 px (the x16 maps alone would allow 2047 px). Memory grows
// with W x H x D; at 1024 x 1024 x 512 with 8 paths: the reference holds the uint8 cost volume, S
// and one path's L (uint16 each), 2.5 GiB; the fast CPU path 16-row blocks plus one row of state
// per block for each upward path, about 370 MiB (about 170 MiB with 4 paths); Vulkan S strips of
// at most 64 MiB (vk::kDefaultSumStripBytes), about 175 MiB on the device.
inline constexpr int kMaxNumDisparities = 512;

enum class MatchingCost { kCensus9x7, kCensus7x7, kCensus5x5, kNcc };
std::string_view MatchingCostName(MatchingCost cost);   // "census9x7", ..., "ncc"
MatchingCost ParseMatchingCost(std::string_view text);  // throws InvalidArgument

// WHAT to compute. Disparity convention: x_right = x_left - d, d in [min, min + num).
struct StereoMatcherOptions {
  int min_disparity = 0;                         // [px], |min| < image width
  int num_disparities = 128;                     // [px] multiple of 16 in [16, 512]
  MatchingCost cost = MatchingCost::kCensus9x7;  // matching cost
  int ncc_window = 7;                            // [px] odd in [3, 11], for kNcc
  int paths = 8;                                 // SGM paths: 1 (scan line), 4 or 8
  int p1 = 8;                     // SGM penalty for +-1 px steps, cost units, [0, 1000]
  int p2 = 96;                    // SGM penalty for larger steps, (p1, 1000]
  bool p2_edge_adaptive = true;   // P2 * 16 / (16 + |dI|), at least p1 + 1
  int uniqueness_ratio = 5;       // [%] in [0, 99]; 0 disables
  bool subpixel = true;           // parabola fit (OpenCV's)
  bool lr_check = true;           // left-right consistency check
  int lr_max_diff_px = 1;         // [px] in [0, 16], for lr_check
  bool median = true;             // 3x3 median of both maps
  int speckle_window_size = 100;  // [px] regions smaller than this are removed; 0 off
  int speckle_range = 2;          // [px] in [0, 64]; step inside one region

  // Throws InvalidArgument naming the field, the value and the rule.
  void Validate() const;
  int census_bits() const;  // bit count of the census window (0 for kNcc)
};

class StereoMatcher {
 public:
  // kCpu: the fast CPU path; kCpuReference: the plain reference loops; kVulkan: Vulkan compute
  // (DeviceUnavailableError without a device); kAuto: Vulkan when a device exists, else kCpu.
  static std::unique_ptr<StereoMatcher> Create(const StereoMatcherOptions& options,
                                               Backend backend = Backend::kAuto,
                                               std::shared_ptr<gpu::Context> context = nullptr,
                                               const VulkanTuning& tuning = {});
  virtual ~StereoMatcher() = default;

  // left, right: rectified 8-bit grey images of the same size. disparity_q4: the left map, same
  // size, x16 fixed point, kInvalidDisparityQ4 where invalid. right_disparity_q4: optional (empty
  // view: not computed) map of the right image, x_left = x_right + d. Throws InvalidArgument on
  // size mismatch or a disparity range wider than the image.
  void Compute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
               ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4 = {});

  const TimingReport& last_timing() const { return timing_; }  // per stage, ms
  const StereoMatcherOptions& options() const { return options_; }
  Backend backend() const { return backend_; }
  virtual std::string device_name() const { return "cpu"; }

 protected:
  StereoMatcher(const StereoMatcherOptions& options, Backend backend);
  // Inputs already checked; right_disparity_q4 may be empty.
  virtual void DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                         ImageView<int16_t> disparity_q4,
                         ImageView<int16_t> right_disparity_q4) = 0;

  StereoMatcherOptions options_;
  Backend backend_;
  TimingReport timing_;
};

// Checks Compute()'s inputs against the options (sizes, channels, disparity range vs width).
void CheckStereoInputs(const StereoMatcherOptions& options, ImageView<const uint8_t> left,
                       ImageView<const uint8_t> right, ImageView<const int16_t> disparity_q4,
                       ImageView<const int16_t> right_disparity_q4);

// x16 fixed point -> float pixels; invalid -> +inf (the Middlebury PFM convention).
float DisparityQ4ToFloat(int16_t q4);
Image<float> DisparityQ4ToFloat(ImageView<const int16_t> disparity_q4);

// Share of valid pixels in [0, 1].
double DisparityDensity(ImageView<const int16_t> disparity_q4);

}  // namespace terranav::stereo
