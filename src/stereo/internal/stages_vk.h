// vk:: stages of the stereo pipeline: Vulkan kernels recorded into a gpu::Recorder, each built in
// its constructor (never inside Compute()). See stages.h for the contract.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "gpu/device_image.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "stereo/internal/stages_cpu.h"
#include "terranav/core/backend.h"
#include "terranav/stereo/census.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {

namespace vk {
// Census codes of an 8-bit image on the device. The kernel is built in the constructor.
class CensusTransform {
 public:
  CensusTransform(std::shared_ptr<gpu::Context> ctx, CensusWindow window,
                  const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& image,
              const gpu::DeviceImage<uint64_t>& codes) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
  CensusShape shape_;
};

// How the disparities of one pixel are laid out on the device (cost strips, S strips, SGM). The
// SGM kernel spreads a path line's disparities over `threads` invocations, `per_thread` each (a
// multiple of 4, so every invocation owns whole words of the uint8 cost and uint16 S); volumes are
// stored with d fastest and `padded()` >= num_disparities elements per pixel:
// element (x, row, d) at (row * width + x) * padded() + d. Padding disparities are never read.
struct DisparityLayout {
  int num_disparities = 0;
  int threads = 1;
  int per_thread = 4;
  int padded() const { return threads * per_thread; }
};
// The most disparities one SGM invocation holds (per_thread <= this): with one subgroup per line
// (no workgroup barrier per step, which costs lavapipe several times the whole SGM) lavapipe's
// subgroup of 8 reaches kMaxNumDisparities = 512.
inline constexpr int kMaxDisparitiesPerThread = 64;
// threads = min(max(requested (0: the device's subgroup size), ceil(D / kMaxDisparitiesPerThread)),
// ceil(D / 4)); throws InvalidArgument for num_disparities outside [1, kMaxNumDisparities].
DisparityLayout MakeDisparityLayout(const gpu::Context& ctx, int num_disparities, int threads = 0);
// Bytes of a cost strip (uint8) and of an S strip (uint16) of `rows` rows.
size_t CostStripBytes(const DisparityLayout& layout, int width, int rows);
size_t SumStripBytes(const DisparityLayout& layout, int width, int rows);

// Stage 2, census: cost rows [y_begin, y_begin + rows) into a strip buffer (CostStripBytes).
class CensusCost {
 public:
  CensusCost(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout, int min_disparity,
             CensusWindow window, const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<uint64_t>& codes_left,
              const gpu::DeviceImage<uint64_t>& codes_right, const gpu::Buffer& cost, int y_begin,
              int rows) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
  DisparityLayout layout_;
  int min_disparity_;
  int max_cost_;
};

// Stage 2, NCC over a window x window square (odd, 3..11). RecordStats computes the exact window
// sums of an image once per frame (a buffer of width * height uvec2, StatsBytes); Record computes
// cost rows [y_begin, y_begin + rows) from both images and their sums.
class NccCost {
 public:
  NccCost(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout, int min_disparity,
          int window, const VulkanTuning& tuning = {});
  static size_t StatsBytes(int width, int height);
  void RecordStats(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& image,
                   const gpu::Buffer& stats) const;
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& left,
              const gpu::DeviceImage<uint8_t>& right, const gpu::Buffer& stats_left,
              const gpu::Buffer& stats_right, const gpu::Buffer& cost, int y_begin, int rows) const;

 private:
  std::shared_ptr<gpu::Kernel> stats_kernel_, cost_kernel_;
  DisparityLayout layout_;
  int min_disparity_;
  int radius_;
};

// Stage 3, SGM over a width x height image processed in strips of strip_rows rows, bit-exact with
// ref::AggregateSgm on the whole image: the path state of the downward paths is carried from strip
// to strip; that of the upward paths comes from a first sweep over the strips from the bottom
// (RecordUpward), which keeps one row of state per strip boundary. The constructor builds the
// kernel; Prepare() allocates the carried state for an image size. Order of use per frame:
//   for s = num_strips()-1 .. 1 (only if has_upward_sweep()): cost of strip s, RecordUpward(s);
//   for s = 0 .. num_strips()-1: cost of strip s, RecordStrip(s) -> S of strip s, then WTA.
// The cost buffer holds CostStripBytes(rows of the strip); sum holds SumStripBytes. Throws
// InvalidArgument where S could overflow uint16 (paths * (max_cost + p2) > 65535) or a strip
// exceeds maxStorageBufferRange (naming the numbers).
class SgmAggregate {
 public:
  // subgroup_ops: use sgm_subgroup.comp where the device has subgroup arithmetic and shuffles
  // (false: sgm.comp, shared memory only; the results are the same).
  SgmAggregate(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout,
               const SgmParams& params, int max_cost, const VulkanTuning& tuning = {},
               bool subgroup_ops = true);
  bool subgroup_ops() const { return subgroup_ops_; }
  void Prepare(int width, int height, int strip_rows);
  // The most rows per strip whose S strip fits both maxStorageBufferRange and budget_bytes.
  int MaxStripRows(int width, size_t budget_bytes) const;
  int width() const { return width_; }
  int height() const { return height_; }
  int num_strips() const { return num_strips_; }
  int strip_rows() const { return strip_rows_; }
  int StripBegin(int strip) const { return strip * strip_rows_; }
  int StripRows(int strip) const;
  bool has_upward_sweep() const { return !up_paths_.empty() && num_strips_ > 1; }
  size_t state_bytes() const { return state_bytes_; }  // carried path state on the device
  void RecordUpward(gpu::Recorder& rec, int strip, const gpu::Buffer& cost,
                    const gpu::DeviceImage<uint8_t>& grey) const;
  void RecordStrip(gpu::Recorder& rec, int strip, const gpu::Buffer& cost,
                   const gpu::DeviceImage<uint8_t>& grey, const gpu::Buffer& sum) const;

 private:
  void RecordPath(gpu::Recorder& rec, PathDirection dir, int strip, const gpu::Buffer& cost,
                  const gpu::DeviceImage<uint8_t>& grey, const gpu::Buffer* carry_in,
                  const gpu::Buffer* carry_out, const gpu::Buffer& sum, uint32_t sum_mode) const;
  std::shared_ptr<gpu::Context> ctx_;
  std::shared_ptr<gpu::Kernel> kernel_;
  DisparityLayout layout_;
  int width_ = 0, height_ = 0, strip_rows_ = 0, num_strips_ = 0;
  SgmParams params_;
  uint32_t lines_per_group_;
  bool subgroup_ops_ = false;
  std::vector<PathDirection> flat_paths_, down_paths_, up_paths_;
  std::vector<gpu::Buffer> down_carry_[2];          // [ping][down path]
  std::vector<std::vector<gpu::Buffer>> up_state_;  // [strip][up path]: state entering from below
  gpu::Buffer dummy_in_, dummy_out_, dummy_sum_;
  size_t state_bytes_ = 0;
};

// Stages 4-6: left map (WTA, uniqueness, sub-pixel) and right map of the S strip of rows
// [y_begin, y_begin + rows) into full-size q4 maps (int16 with even strides).
class WinnerTakeAll {
 public:
  WinnerTakeAll(std::shared_ptr<gpu::Context> ctx, const DisparityLayout& layout, int min_disparity,
                int uniqueness_ratio, bool subpixel, const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::Buffer& sum, int y_begin, int rows,
              const gpu::DeviceImage<int16_t>& left_q4,
              const gpu::DeviceImage<int16_t>& right_q4) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
  DisparityLayout layout_;
  int min_disparity_, uniqueness_ratio_;
  bool subpixel_;
};

// Stage 7: 3x3 median (in and out distinct, same size, even strides).
class Median3x3 {
 public:
  explicit Median3x3(std::shared_ptr<gpu::Context> ctx, const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<int16_t>& in,
              const gpu::DeviceImage<int16_t>& out) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
};

// Stage 8: left-right check into out (distinct from left and right; even strides).
class LeftRightCheck {
 public:
  LeftRightCheck(std::shared_ptr<gpu::Context> ctx, int max_diff_px,
                 const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<int16_t>& left_q4,
              const gpu::DeviceImage<int16_t>& right_q4,
              const gpu::DeviceImage<int16_t>& out) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
  int max_diff_px_;
};

// An int16 device map with an even stride (the q4 kernels write two pixels per uint).
gpu::DeviceImage<int16_t> MakeQ4Image(std::shared_ptr<gpu::Context> ctx, int width, int height);

// S strips of the Vulkan matcher use at most this many bytes (and maxStorageBufferRange); the
// cost strip takes half as much. Bounds the device memory of a frame whatever its size.
inline constexpr size_t kDefaultSumStripBytes = size_t(64) << 20;

// The Vulkan matcher (stereo_matcher_vk.cc) with at most max_strip_rows rows per strip (0: as many
// as kDefaultSumStripBytes allows); CreateStereoMatcherVk uses 0, parity tests force small strips.
std::unique_ptr<StereoMatcher> CreateMatcher(const StereoMatcherOptions& options,
                                             std::shared_ptr<gpu::Context> context,
                                             const VulkanTuning& tuning, int max_strip_rows);
// Device memory [bytes] held by a Vulkan matcher after its last Compute() (0 for other matchers),
// and its rows per strip.
size_t MatcherDeviceBytes(const StereoMatcher& matcher);
int MatcherStripRows(const StereoMatcher& matcher);
}  // namespace vk

}  // namespace terranav::stereo
