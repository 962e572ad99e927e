// StereoMatcher: options, input checks, backend choice, and the reference matcher that chains the
// ref:: stages of stages_cpu.h in the order of the contract (stages.h).
#include "terranav/stereo/stereo_matcher.h"

#include <cmath>
#include <limits>

#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages_cpu.h"
#include "terranav/gpu/context.h"

namespace terranav::stereo {

std::string_view MatchingCostName(MatchingCost cost) {
  switch (cost) {
    case MatchingCost::kCensus9x7:
      return "census9x7";
    case MatchingCost::kCensus7x7:
      return "census7x7";
    case MatchingCost::kCensus5x5:
      return "census5x5";
    case MatchingCost::kNcc:
      return "ncc";
  }
  return "?";
}

MatchingCost ParseMatchingCost(std::string_view text) {
  for (MatchingCost c : {MatchingCost::kCensus9x7, MatchingCost::kCensus7x7,
                         MatchingCost::kCensus5x5, MatchingCost::kNcc}) {
    if (text == MatchingCostName(c)) return c;
  }
  TN_THROW(InvalidArgument,
           "cost=" << text << ": must be one of census9x7, census7x7, census5x5, ncc");
}

void StereoMatcherOptions::Validate() const {
  TN_OPTIONS_SCOPE("StereoMatcherOptions");
  TN_CHECK_OPTION(
      num_disparities >= 16 && num_disparities <= kMaxNumDisparities && num_disparities % 16 == 0,
      num_disparities, "must be a multiple of 16 in [16, " << kMaxNumDisparities << "]");
  TN_CHECK_OPTION_IN(min_disparity, -4096, 4096);
  TN_CHECK_OPTION(
      std::abs(min_disparity) * 16 + num_disparities * 16 < 32768, min_disparity,
      "with num_disparities=" << num_disparities << " the x16 disparities must fit int16");
  TN_CHECK_OPTION(
      cost != MatchingCost::kNcc || (ncc_window >= 3 && ncc_window <= 11 && ncc_window % 2 == 1),
      ncc_window, "must be odd in [3, 11]");
  TN_CHECK_OPTION(paths == 1 || paths == 4 || paths == 8, paths, "must be 1, 4 or 8");
  TN_CHECK_OPTION_IN(p1, 0, 1000);
  TN_CHECK_OPTION(p2 > p1 && p2 <= 1000, p2, "must be in (p1=" << p1 << ", 1000]");
  TN_CHECK_OPTION_IN(uniqueness_ratio, 0, 99);
  TN_CHECK_OPTION_IN(lr_max_diff_px, 0, 16);
  TN_CHECK_OPTION_GE(speckle_window_size, 0);
  TN_CHECK_OPTION_IN(speckle_range, 0, 64);
}

int StereoMatcherOptions::census_bits() const {
  switch (cost) {
    case MatchingCost::kCensus9x7:
      return GetCensusShape(CensusWindow::k9x7).bits();
    case MatchingCost::kCensus7x7:
      return GetCensusShape(CensusWindow::k7x7).bits();
    case MatchingCost::kCensus5x5:
      return GetCensusShape(CensusWindow::k5x5).bits();
    case MatchingCost::kNcc:
      return 0;
  }
  return 0;
}

void CheckStereoInputs(const StereoMatcherOptions& options, ImageView<const uint8_t> left,
                       ImageView<const uint8_t> right, ImageView<const int16_t> disparity_q4,
                       ImageView<const int16_t> right_disparity_q4) {
  TN_CHECK(!left.empty(), InvalidArgument, "StereoMatcher::Compute: the left image is empty");
  CheckSameSize(left, right, "StereoMatcher::Compute(left, right)");
  TN_CHECK(left.channels() == 1 && right.channels() == 1, InvalidArgument,
           "StereoMatcher::Compute: left and right must be grey (1 channel), got "
               << left.channels() << " and " << right.channels());
  CheckSameSize(left, disparity_q4, "StereoMatcher::Compute(left, disparity_q4)");
  TN_CHECK(disparity_q4.channels() == 1, InvalidArgument,
           "StereoMatcher::Compute: disparity_q4 must have 1 channel");
  if (!right_disparity_q4.empty()) {
    CheckSameSize(left, right_disparity_q4, "StereoMatcher::Compute(left, right_disparity_q4)");
  }
  const int max_disparity = options.min_disparity + options.num_disparities - 1;
  TN_CHECK(max_disparity < left.width() && std::abs(options.min_disparity) < left.width(),
           InvalidArgument,
           "StereoMatcherOptions: disparity range ["
               << options.min_disparity << ", " << max_disparity
               << "] is wider than the image (width " << left.width() << ")");
}

StereoMatcher::StereoMatcher(const StereoMatcherOptions& options, Backend backend)
    : options_(options), backend_(backend) {
  options_.Validate();
}

void StereoMatcher::Compute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                            ImageView<int16_t> disparity_q4,
                            ImageView<int16_t> right_disparity_q4) {
  CheckStereoInputs(options_, left, right, disparity_q4, right_disparity_q4);
  timing_.Clear();
  DoCompute(left, right, disparity_q4, right_disparity_q4);
}

std::unique_ptr<StereoMatcher> StereoMatcher::Create(const StereoMatcherOptions& options,
                                                     Backend backend,
                                                     std::shared_ptr<gpu::Context> context,
                                                     const VulkanTuning& tuning) {
  options.Validate();
  if (backend == Backend::kCpu) return CreateStereoMatcherCpuFast(options);
  if (backend == Backend::kCpuReference) return CreateStereoMatcherCpuReference(options);
  if (gpu::ResolveBackend(backend, &context) == Backend::kVulkan) {
    return CreateStereoMatcherVk(options, std::move(context), tuning);
  }
  return CreateStereoMatcherCpuFast(options);
}

float DisparityQ4ToFloat(int16_t q4) {
  return q4 == kInvalidDisparityQ4 ? std::numeric_limits<float>::infinity()
                                   : static_cast<float>(q4) / 16.0f;
}

Image<float> DisparityQ4ToFloat(ImageView<const int16_t> disparity_q4) {
  Image<float> out(disparity_q4.width(), disparity_q4.height());
  for (int y = 0; y < out.height(); ++y) {
    for (int x = 0; x < out.width(); ++x) out(x, y) = DisparityQ4ToFloat(disparity_q4(x, y));
  }
  return out;
}

double DisparityDensity(ImageView<const int16_t> disparity_q4) {
  if (disparity_q4.empty()) return 0.0;
  long long valid = 0;
  for (int y = 0; y < disparity_q4.height(); ++y) {
    for (int x = 0; x < disparity_q4.width(); ++x)
      valid += disparity_q4(x, y) != kInvalidDisparityQ4;
  }
  return static_cast<double>(valid) /
         (static_cast<double>(disparity_q4.width()) * disparity_q4.height());
}

// The census window of a census cost (k9x7 for kNcc, which has none).
CensusWindow CensusWindowOf(MatchingCost cost) {
  switch (cost) {
    case MatchingCost::kCensus7x7:
      return CensusWindow::k7x7;
    case MatchingCost::kCensus5x5:
      return CensusWindow::k5x5;
    default:
      return CensusWindow::k9x7;
  }
}

namespace {

// The reference: each stage of stages_cpu.h over the whole image, full volumes in memory.
class StereoMatcherCpuReference final : public StereoMatcher {
 public:
  explicit StereoMatcherCpuReference(const StereoMatcherOptions& options)
      : StereoMatcher(options, Backend::kCpuReference) {}

 protected:
  void DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                 ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4) override {
    const StereoMatcherOptions& o = options_;
    const int w = left.width(), h = left.height();
    CostVolume cost(w, h, o.num_disparities);
    if (o.cost == MatchingCost::kNcc) {
      ScopedStageTimer t(timing_, "cost");
      ref::NccCost(left, right, o.ncc_window, o.min_disparity, cost);
    } else {
      Image<uint64_t> codes_left(w, h), codes_right(w, h);
      {
        ScopedStageTimer t(timing_, "census");
        ref::CensusTransform(left, CensusWindowOf(o.cost), codes_left);
        ref::CensusTransform(right, CensusWindowOf(o.cost), codes_right);
      }
      ScopedStageTimer t(timing_, "cost");
      ref::CensusCost(codes_left, codes_right, o.min_disparity, o.census_bits(), cost);
    }
    CostSum sum;
    {
      ScopedStageTimer t(timing_, "sgm");
      ref::AggregateSgm(cost, left, SgmParams{o.paths, o.p1, o.p2, o.p2_edge_adaptive}, sum);
    }
    const bool need_right = o.lr_check || !right_disparity_q4.empty();
    Image<int16_t> raw_left(w, h), raw_right(w, h);
    {
      ScopedStageTimer t(timing_, "wta");
      ref::WinnerTakeAll(sum, o.min_disparity, o.uniqueness_ratio, o.subpixel, raw_left);
      if (need_right) ref::RightDisparity(sum, o.min_disparity, o.subpixel, raw_right);
    }
    Image<int16_t> out_left(w, h), out_right(w, h);
    if (o.median) {
      ScopedStageTimer t(timing_, "median");
      ref::Median3x3(raw_left, out_left);
      if (need_right) ref::Median3x3(raw_right, out_right);
    } else {
      out_left = raw_left;
      out_right = raw_right;
    }
    if (o.lr_check) {
      ScopedStageTimer t(timing_, "lr_check");
      ref::LeftRightCheck(out_left, out_right, o.lr_max_diff_px);
    }
    if (o.speckle_window_size > 0) {
      ScopedStageTimer t(timing_, "speckle");
      ref::RemoveSpeckles(out_left, o.speckle_window_size, o.speckle_range);
    }
    for (int y = 0; y < h; ++y) {
      std::copy(out_left.row(y), out_left.row(y) + w, disparity_q4.row(y));
      if (!right_disparity_q4.empty()) {
        std::copy(out_right.row(y), out_right.row(y) + w, right_disparity_q4.row(y));
      }
    }
  }
};

}  // namespace

std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuReference(
    const StereoMatcherOptions& options) {
  return std::unique_ptr<StereoMatcher>(new StereoMatcherCpuReference(options));
}

}  // namespace terranav::stereo
