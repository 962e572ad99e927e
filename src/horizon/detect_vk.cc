// Vulkan dense stages of horizon detection (shaders/horizon/detect_*.comp), bit-exact with the
// CPU reference (detect_stages.h contract).
#include "abi.h"
#include "gpu/query_timer.h"
#include "horizon/internal/detect_dense.h"
#include "horizon/internal/detect_stages_vk.h"
#include "terranav/gpu/context.h"

namespace terranav::horizon::vk {

namespace {
std::shared_ptr<gpu::Kernel> MakeKernel(const std::shared_ptr<gpu::Context>& ctx,
                                        const std::string& name, uint32_t bindings,
                                        uint32_t push_bytes, uint32_t lx, uint32_t ly) {
  gpu::KernelSpec spec;
  spec.local_x = lx;
  spec.local_y = ly;
  spec.num_bindings = bindings;
  spec.push_bytes = push_bytes;
  return gpu::Kernel::Get(ctx, name, spec);
}
gpu::Groups GroupsFor(const gpu::Kernel& k, uint32_t nx, uint32_t ny) {
  uint32_t g[3];
  k.GroupsFor(nx, ny, 1, g);
  return gpu::Groups{g[0], g[1], g[2]};
}
}  // namespace

DetectStages::DetectStages(std::shared_ptr<gpu::Context> ctx, const VulkanTuning& tuning)
    : ctx_(std::move(ctx)) {
  TN_CHECK(ctx_ != nullptr, InvalidArgument, "vk::DetectStages: null Vulkan context");
  const uint32_t lx = tuning.local_x, ly = tuning.local_y;
  edges_ = MakeKernel(ctx_, "horizon/detect_edges.comp", 2, sizeof(abi::HorizonEdgePush), lx, ly);
  box_h_ = MakeKernel(ctx_, "horizon/detect_box_h.comp", 2, sizeof(abi::HorizonBoxPush), lx, ly);
  box_v_ = MakeKernel(ctx_, "horizon/detect_box_v.comp", 2, sizeof(abi::HorizonBoxPush), lx, ly);
  llr_ = MakeKernel(ctx_, "horizon/detect_llr.comp", 5, sizeof(abi::HorizonLlrPush), lx, ly);
  // One invocation per column: a 1-D workgroup of local_x * local_y invocations.
  prefix_ =
      MakeKernel(ctx_, "horizon/detect_prefix.comp", 2, sizeof(abi::HorizonPrefixPush), lx * ly, 1);
}

void DetectStages::RecordEdgeCount(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& grey,
                                   int edge_threshold, const gpu::DeviceImage<uint32_t>& scratch_a,
                                   const gpu::DeviceImage<uint32_t>& scratch_b,
                                   const gpu::DeviceImage<uint8_t>& counts) const {
  TN_CHECK(grey.width() == counts.width() && grey.height() == counts.height() &&
               scratch_a.width() == grey.width() && scratch_a.height() == grey.height() &&
               scratch_b.width() == grey.width() && scratch_b.height() == grey.height(),
           InvalidArgument, "vk::DetectStages::RecordEdgeCount: image sizes differ");
  TN_CHECK(grey.stride() % 4 == 0 && counts.stride() % 4 == 0, InvalidArgument,
           "vk::DetectStages::RecordEdgeCount: 8-bit strides must be multiples of 4, got "
               << grey.stride() << " and " << counts.stride());
  TN_CHECK(
      edge_threshold >= 1, InvalidArgument,
      "vk::DetectStages::RecordEdgeCount.edge_threshold=" << edge_threshold << ": must be >= 1");
  const uint32_t w = static_cast<uint32_t>(grey.width()), h = static_cast<uint32_t>(grey.height());
  abi::HorizonEdgePush ep{};
  ep.width = w;
  ep.height = h;
  ep.in_stride_bytes = static_cast<uint32_t>(grey.stride());
  ep.out_stride = static_cast<uint32_t>(scratch_a.stride());
  ep.threshold = static_cast<uint32_t>(edge_threshold);
  rec.Dispatch(*edges_, {grey}, {scratch_a}, GroupsFor(*edges_, w, h), ep);
  abi::HorizonBoxPush bp{};
  bp.width = w;
  bp.height = h;
  bp.in_stride = static_cast<uint32_t>(scratch_a.stride());
  bp.out_stride = static_cast<uint32_t>(scratch_b.stride());
  bp.radius = kEdgeWindow / 2;
  rec.Dispatch(*box_h_, {scratch_a}, {scratch_b}, GroupsFor(*box_h_, w, h), bp);
  abi::HorizonBoxPush vp = bp;
  vp.in_stride = static_cast<uint32_t>(scratch_b.stride());
  vp.out_stride = static_cast<uint32_t>(counts.stride());
  rec.Dispatch(*box_v_, {scratch_b}, {counts}, GroupsFor(*box_v_, (w + 3) / 4, h), vp);
}

void DetectStages::RecordPixelLlr(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& grey,
                                  const gpu::DeviceImage<uint8_t>& counts, const gpu::Buffer& table,
                                  const gpu::Buffer& row_base, int32_t trend_bx_q16,
                                  const gpu::DeviceImage<float>& llr) const {
  TN_CHECK(grey.width() == counts.width() && grey.height() == counts.height() &&
               llr.width() == grey.width() && llr.height() == grey.height(),
           InvalidArgument, "vk::DetectStages::RecordPixelLlr: image sizes differ");
  TN_CHECK(table.size() >= kLlrTableSize * sizeof(float), InvalidArgument,
           "vk::DetectStages::RecordPixelLlr: table buffer of " << table.size()
                                                                << " bytes is too small");
  TN_CHECK(row_base.size() >= static_cast<size_t>(grey.height()) * sizeof(int32_t), InvalidArgument,
           "vk::DetectStages::RecordPixelLlr: row_base buffer of " << row_base.size()
                                                                   << " bytes is too small");
  const uint32_t w = static_cast<uint32_t>(grey.width()), h = static_cast<uint32_t>(grey.height());
  abi::HorizonLlrPush p{};
  p.width = w;
  p.height = h;
  p.grey_stride_bytes = static_cast<uint32_t>(grey.stride());
  p.count_stride_bytes = static_cast<uint32_t>(counts.stride());
  p.out_stride = static_cast<uint32_t>(llr.stride());
  p.table_levels = kEdgeLevels;
  p.trend_bx_q16 = trend_bx_q16;
  rec.Dispatch(*llr_, {grey, counts, table, row_base}, {llr}, GroupsFor(*llr_, w, h), p);
}

void DetectStages::RecordColumnPrefix(gpu::Recorder& rec, const gpu::DeviceImage<float>& llr,
                                      const gpu::DeviceImage<float>& prefix) const {
  TN_CHECK(prefix.width() == llr.width() && prefix.height() == llr.height() + 1, InvalidArgument,
           "vk::DetectStages::RecordColumnPrefix: prefix "
               << prefix.width() << "x" << prefix.height() << " for llr " << llr.width() << "x"
               << llr.height());
  abi::HorizonPrefixPush p{};
  p.width = static_cast<uint32_t>(llr.width());
  p.height = static_cast<uint32_t>(llr.height());
  p.in_stride = static_cast<uint32_t>(llr.stride());
  p.out_stride = static_cast<uint32_t>(prefix.stride());
  rec.Dispatch(*prefix_, {llr}, {prefix}, GroupsFor(*prefix_, p.width, 1), p);
}

namespace {

std::ptrdiff_t Stride4(int w) { return (static_cast<std::ptrdiff_t>(w) + 3) / 4 * 4; }

class VulkanDenseStages final : public DenseStages {
 public:
  VulkanDenseStages(std::shared_ptr<gpu::Context> ctx, const VulkanTuning& tuning)
      : ctx_(std::move(ctx)), stages_(ctx_, tuning) {
    table_ = gpu::Buffer(ctx_, kLlrTableSize * sizeof(float));
  }

  void ComputeEdgeCount(ImageView<const uint8_t> grey, int edge_threshold,
                        ImageView<uint8_t> edge_count, TimingReport& timing) override {
    Allocate(grey.width(), grey.height());
    gpu::Recorder rec(ctx_);
    rec.Upload(grey_, grey);
    {
      auto t = rec.Time("features");
      stages_.RecordEdgeCount(rec, grey_, edge_threshold, a_, b_, counts_);
    }
    rec.Download(counts_, edge_count);
    rec.SubmitAndWait();
    for (const auto& s : rec.timing().stages()) timing.Add(s.stage, s.ms);
  }

  void ComputePrefix(ImageView<const uint8_t>, ImageView<const uint8_t>,
                     const std::vector<float>& table, const SkyTrend& trend,
                     ImageView<float> prefix, TimingReport& timing) override {
    TN_CHECK(prefix.width() == grey_.width() && prefix.height() == grey_.height() + 1,
             InvalidArgument, "VulkanDenseStages::ComputePrefix: call ComputeEdgeCount first");
    gpu::Recorder rec(ctx_);
    rec.UploadBytes(table_, table.data(), kLlrTableSize * sizeof(float));
    std::vector<int32_t> base = trend.row_base;
    if (base.empty()) base.assign(grey_.height(), 128);
    TN_CHECK(static_cast<int>(base.size()) == grey_.height(), InvalidArgument,
             "VulkanDenseStages::ComputePrefix: trend has " << base.size() << " rows, image "
                                                            << grey_.height());
    rec.UploadBytes(row_base_, base.data(), base.size() * sizeof(int32_t));
    {
      auto t = rec.Time("llr");
      stages_.RecordPixelLlr(rec, grey_, counts_, table_, row_base_, trend.bx_q16, llr_);
    }
    {
      auto t = rec.Time("prefix");
      stages_.RecordColumnPrefix(rec, llr_, prefix_);
    }
    rec.Download(prefix_, prefix);
    rec.SubmitAndWait();
    for (const auto& s : rec.timing().stages()) timing.Add(s.stage, s.ms);
  }

 private:
  void Allocate(int w, int h) {
    if (grey_.width() == w && grey_.height() == h) return;
    grey_ = gpu::DeviceImage<uint8_t>(ctx_, w, h, 1, Stride4(w));
    counts_ = gpu::DeviceImage<uint8_t>(ctx_, w, h, 1, Stride4(w));
    a_ = gpu::DeviceImage<uint32_t>(ctx_, w, h);
    b_ = gpu::DeviceImage<uint32_t>(ctx_, w, h);
    llr_ = gpu::DeviceImage<float>(ctx_, w, h);
    prefix_ = gpu::DeviceImage<float>(ctx_, w, h + 1);
    row_base_ = gpu::Buffer(ctx_, static_cast<size_t>(h) * sizeof(int32_t));
  }
  std::shared_ptr<gpu::Context> ctx_;
  DetectStages stages_;
  gpu::Buffer table_, row_base_;
  gpu::DeviceImage<uint8_t> grey_, counts_;
  gpu::DeviceImage<uint32_t> a_, b_;
  gpu::DeviceImage<float> llr_, prefix_;
};

}  // namespace
}  // namespace terranav::horizon::vk

namespace terranav::horizon {
std::unique_ptr<DenseStages> CreateVulkanDenseStages(std::shared_ptr<gpu::Context> context,
                                                     const VulkanTuning& tuning) {
  return std::make_unique<vk::VulkanDenseStages>(std::move(context), tuning);
}
}  // namespace terranav::horizon
