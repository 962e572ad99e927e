// StereoMatcher on Vulkan: chains the vk:: stages of stages_vk.h in the order of the contract
// (stages.h) in one command buffer. The cost volume and S are processed in row strips of bounded
// size (kDefaultSumStripBytes), with the SGM path state carried across strips, so the result is
// bit-exact with the CPU reference for census. Kernels are built in the constructor; device
// buffers are sized on the first Compute() of an image size and reused. Speckle removal runs on
// the CPU after the download (it is a sequential flood fill).
#include <algorithm>

#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages.h"
#include "terranav/core/log.h"
#include "terranav/gpu/context.h"

namespace terranav::stereo {
namespace {

class StereoMatcherVk final : public StereoMatcher {
 public:
  StereoMatcherVk(const StereoMatcherOptions& options, std::shared_ptr<gpu::Context> ctx,
                  const VulkanTuning& tuning, int max_strip_rows)
      : StereoMatcher(options, Backend::kVulkan),
        ctx_(std::move(ctx)),
        max_strip_rows_(max_strip_rows) {
    TN_CHECK(ctx_ != nullptr, InvalidArgument, "StereoMatcherVk: null Vulkan context");
    TN_CHECK(
        max_strip_rows >= 0, InvalidArgument,
        "StereoMatcherVk: max_strip_rows=" << max_strip_rows << ": must be >= 0 (0: automatic)");
    const StereoMatcherOptions& o = options_;
    layout_ = vk::MakeDisparityLayout(*ctx_, o.num_disparities);
    const bool ncc = o.cost == MatchingCost::kNcc;
    if (ncc) {
      ncc_ = std::make_unique<vk::NccCost>(ctx_, layout_, o.min_disparity, o.ncc_window, tuning);
    } else {
      census_ = std::make_unique<vk::CensusTransform>(ctx_, CensusWindowOf(o.cost), tuning);
      census_cost_ = std::make_unique<vk::CensusCost>(ctx_, layout_, o.min_disparity,
                                                      CensusWindowOf(o.cost), tuning);
    }
    const int max_cost = ncc ? kNccMaxCost : o.census_bits();
    sgm_ = std::make_unique<vk::SgmAggregate>(
        ctx_, layout_, SgmParams{o.paths, o.p1, o.p2, o.p2_edge_adaptive}, max_cost, tuning);
    wta_ = std::make_unique<vk::WinnerTakeAll>(ctx_, layout_, o.min_disparity, o.uniqueness_ratio,
                                               o.subpixel, tuning);
    median_ = std::make_unique<vk::Median3x3>(ctx_, tuning);
    lr_ = std::make_unique<vk::LeftRightCheck>(ctx_, o.lr_max_diff_px, tuning);
  }

  std::string device_name() const override { return ctx_->info().name; }
  size_t device_bytes() const { return device_bytes_; }
  int strip_rows() const { return sgm_->strip_rows(); }

 protected:
  void DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                 ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4) override {
    const StereoMatcherOptions& o = options_;
    const int w = left.width(), h = left.height();
    Prepare(w, h);
    const bool ncc = o.cost == MatchingCost::kNcc;
    const bool need_right = o.lr_check || !right_disparity_q4.empty();

    gpu::Recorder rec(ctx_);
    rec.Upload(d_left_, left);
    rec.Upload(d_right_, right);
    if (ncc) {
      auto t = rec.Time("cost");
      ncc_->RecordStats(rec, d_left_, stats_left_);
      ncc_->RecordStats(rec, d_right_, stats_right_);
    } else {
      auto t = rec.Time("census");
      census_->Record(rec, d_left_, codes_left_);
      census_->Record(rec, d_right_, codes_right_);
    }
    auto record_cost = [&](int strip) {
      auto t = rec.Time("cost");
      const int y0 = sgm_->StripBegin(strip), rows = sgm_->StripRows(strip);
      if (ncc) {
        ncc_->Record(rec, d_left_, d_right_, stats_left_, stats_right_, cost_, y0, rows);
      } else {
        census_cost_->Record(rec, codes_left_, codes_right_, cost_, y0, rows);
      }
    };
    if (sgm_->has_upward_sweep()) {
      for (int s = sgm_->num_strips() - 1; s >= 1; --s) {
        record_cost(s);
        auto t = rec.Time("sgm");
        sgm_->RecordUpward(rec, s, cost_, d_left_);
      }
    }
    for (int s = 0; s < sgm_->num_strips(); ++s) {
      record_cost(s);
      {
        auto t = rec.Time("sgm");
        sgm_->RecordStrip(rec, s, cost_, d_left_, sum_);
      }
      auto t = rec.Time("wta");
      wta_->Record(rec, sum_, sgm_->StripBegin(s), sgm_->StripRows(s), raw_left_, raw_right_);
    }
    const gpu::DeviceImage<int16_t>* out_left = &raw_left_;
    const gpu::DeviceImage<int16_t>* out_right = &raw_right_;
    if (o.median) {
      auto t = rec.Time("median");
      median_->Record(rec, raw_left_, med_left_);
      if (need_right) median_->Record(rec, raw_right_, med_right_);
      out_left = &med_left_;
      out_right = &med_right_;
    }
    if (o.lr_check) {
      auto t = rec.Time("lr_check");
      lr_->Record(rec, *out_left, *out_right, checked_);
      out_left = &checked_;
    }
    rec.Download(*out_left, disparity_q4);
    if (!right_disparity_q4.empty()) rec.Download(*out_right, right_disparity_q4);
    rec.SubmitAndWait();
    for (const StageTiming& st : rec.timing().stages()) timing_.Add(st.stage, st.ms);
    if (o.speckle_window_size > 0) {
      ScopedStageTimer t(timing_, "speckle");
      ref::RemoveSpeckles(disparity_q4, o.speckle_window_size, o.speckle_range);
    }
  }

 private:
  // Device buffers for one image size, reused while the size stays.
  void Prepare(int w, int h) {
    if (w == width_ && h == height_) return;
    const bool ncc = options_.cost == MatchingCost::kNcc;
    int rows = sgm_->MaxStripRows(w, vk::kDefaultSumStripBytes);
    if (max_strip_rows_ > 0) rows = std::min(rows, max_strip_rows_);
    rows = std::min(rows, h);
    sgm_->Prepare(w, h, rows);
    d_left_ = gpu::DeviceImage<uint8_t>(ctx_, w, h);
    d_right_ = gpu::DeviceImage<uint8_t>(ctx_, w, h);
    size_t bytes = d_left_.size_bytes() * 2;
    if (ncc) {
      stats_left_ = gpu::Buffer(ctx_, vk::NccCost::StatsBytes(w, h));
      stats_right_ = gpu::Buffer(ctx_, vk::NccCost::StatsBytes(w, h));
      bytes += 2 * stats_left_.size();
    } else {
      codes_left_ = gpu::DeviceImage<uint64_t>(ctx_, w, h);
      codes_right_ = gpu::DeviceImage<uint64_t>(ctx_, w, h);
      bytes += 2 * codes_left_.size_bytes();
    }
    cost_ = gpu::Buffer(ctx_, vk::CostStripBytes(layout_, w, rows));
    sum_ = gpu::Buffer(ctx_, vk::SumStripBytes(layout_, w, rows));
    raw_left_ = vk::MakeQ4Image(ctx_, w, h);
    raw_right_ = vk::MakeQ4Image(ctx_, w, h);
    med_left_ = vk::MakeQ4Image(ctx_, w, h);
    med_right_ = vk::MakeQ4Image(ctx_, w, h);
    checked_ = vk::MakeQ4Image(ctx_, w, h);
    bytes += cost_.size() + sum_.size() + 5 * raw_left_.size_bytes() + sgm_->state_bytes();
    device_bytes_ = bytes;
    width_ = w;
    height_ = h;
    TN_LOG(kDebug, "StereoMatcherVk: " << w << "x" << h << "x" << options_.num_disparities << " in "
                                       << sgm_->num_strips() << " strips of " << rows << " rows, "
                                       << bytes / (1 << 20) << " MiB on " << ctx_->info().name);
  }

  std::shared_ptr<gpu::Context> ctx_;
  int max_strip_rows_;
  vk::DisparityLayout layout_;
  std::unique_ptr<vk::CensusTransform> census_;
  std::unique_ptr<vk::CensusCost> census_cost_;
  std::unique_ptr<vk::NccCost> ncc_;
  std::unique_ptr<vk::SgmAggregate> sgm_;
  std::unique_ptr<vk::WinnerTakeAll> wta_;
  std::unique_ptr<vk::Median3x3> median_;
  std::unique_ptr<vk::LeftRightCheck> lr_;

  int width_ = 0, height_ = 0;
  size_t device_bytes_ = 0;
  gpu::DeviceImage<uint8_t> d_left_, d_right_;
  gpu::DeviceImage<uint64_t> codes_left_, codes_right_;
  gpu::Buffer stats_left_, stats_right_, cost_, sum_;
  gpu::DeviceImage<int16_t> raw_left_, raw_right_, med_left_, med_right_, checked_;
};

}  // namespace

namespace vk {

std::unique_ptr<StereoMatcher> CreateMatcher(const StereoMatcherOptions& options,
                                             std::shared_ptr<gpu::Context> context,
                                             const VulkanTuning& tuning, int max_strip_rows) {
  return std::make_unique<StereoMatcherVk>(options, std::move(context), tuning, max_strip_rows);
}

size_t MatcherDeviceBytes(const StereoMatcher& matcher) {
  const auto* vk = dynamic_cast<const StereoMatcherVk*>(&matcher);
  return vk != nullptr ? vk->device_bytes() : 0;
}

int MatcherStripRows(const StereoMatcher& matcher) {
  const auto* vk = dynamic_cast<const StereoMatcherVk*>(&matcher);
  return vk != nullptr ? vk->strip_rows() : 0;
}

}  // namespace vk

std::unique_ptr<StereoMatcher> CreateStereoMatcherVk(const StereoMatcherOptions& options,
                                                     std::shared_ptr<gpu::Context> context,
                                                     const VulkanTuning& tuning) {
  return vk::CreateMatcher(options, std::move(context), tuning, 0);
}

}  // namespace terranav::stereo
