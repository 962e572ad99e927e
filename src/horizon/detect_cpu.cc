// CPU dense stages of horizon detection (detect_stages.h contract): pixel log-likelihood ratios
// by table lookup and their column prefix sums, as the plain reference (ref::) and fused (fast::);
// and the DenseStages of Backend::kCpuReference (ref:: stages) and Backend::kCpu (fast:: stages).
#include <algorithm>

#include "horizon/internal/detect_dense.h"
#include "horizon/internal/detect_stages.h"

namespace terranav::horizon {

namespace ref {

void PixelLlr(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
              const std::vector<float>& table, const SkyTrend& trend, ImageView<float> llr) {
  CheckSameSize(grey, edge_count, "ref::PixelLlr(grey, edge_count)");
  CheckSameSize(grey, llr, "ref::PixelLlr(grey, llr)");
  TN_CHECK(static_cast<int>(table.size()) == kLlrTableSize, InvalidArgument,
           "ref::PixelLlr: table has " << table.size() << " entries, expected " << kLlrTableSize);
  for (int y = 0; y < grey.height(); ++y) {
    const uint8_t* g = grey.row(y);
    const uint8_t* e = edge_count.row(y);
    float* o = llr.row(y);
    for (int x = 0; x < grey.width(); ++x) {
      o[x] = table[DetrendedIntensity(g[x], x, y, trend) * kEdgeLevels + e[x]];
    }
  }
}

void ColumnPrefix(ImageView<const float> llr, ImageView<float> prefix) {
  TN_CHECK(prefix.width() == llr.width() && prefix.height() == llr.height() + 1, InvalidArgument,
           "ref::ColumnPrefix: prefix is " << prefix.width() << "x" << prefix.height()
                                           << ", expected " << llr.width() << "x"
                                           << llr.height() + 1);
  const int w = llr.width();
  float* first = prefix.row(0);
  for (int x = 0; x < w; ++x) first[x] = 0.0f;
  for (int y = 0; y < llr.height(); ++y) {
    const float* p = prefix.row(y);
    const float* l = llr.row(y);
    float* o = prefix.row(y + 1);
    for (int x = 0; x < w; ++x) o[x] = p[x] + l[x];
  }
}

}  // namespace ref

namespace fast {

void LlrPrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
               const std::vector<float>& table, const SkyTrend& trend, ImageView<float> prefix) {
  CheckSameSize(grey, edge_count, "fast::LlrPrefix(grey, edge_count)");
  TN_CHECK(prefix.width() == grey.width() && prefix.height() == grey.height() + 1, InvalidArgument,
           "fast::LlrPrefix: prefix is " << prefix.width() << "x" << prefix.height()
                                         << ", expected " << grey.width() << "x"
                                         << grey.height() + 1);
  TN_CHECK(static_cast<int>(table.size()) == kLlrTableSize, InvalidArgument,
           "fast::LlrPrefix: table has " << table.size() << " entries, expected " << kLlrTableSize);
  const int w = grey.width();
  float* first = prefix.row(0);
  for (int x = 0; x < w; ++x) first[x] = 0.0f;
  const float* tab = table.data();
  for (int y = 0; y < grey.height(); ++y) {
    const uint8_t* g = grey.row(y);
    const uint8_t* e = edge_count.row(y);
    const float* p = prefix.row(y);
    float* o = prefix.row(y + 1);
    // The trend along the row in 16.16 steps: the same integers as DetrendedIntensity.
    const int base = trend.row_base.empty() ? 128 : trend.row_base[y];
    int32_t tx = 0;
    for (int x = 0; x < w; ++x, tx += trend.bx_q16) {
      const int v = std::clamp(g[x] - (base + (tx >> 16)) + 128, 0, 255);
      o[x] = p[x] + tab[v * kEdgeLevels + e[x]];
    }
  }
}

}  // namespace fast

namespace {

// Backend::kCpuReference: the ref:: stages one after the other, with the llr image in between.
class ReferenceDenseStages final : public DenseStages {
 public:
  void ComputeEdgeCount(ImageView<const uint8_t> grey, int edge_threshold,
                        ImageView<uint8_t> edge_count, TimingReport& timing) override {
    ScopedStageTimer t(timing, "features");
    ref::EdgeCount(grey, edge_threshold, edge_count);
  }
  void ComputePrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
                     const std::vector<float>& table, const SkyTrend& trend,
                     ImageView<float> prefix, TimingReport& timing) override {
    ScopedStageTimer t(timing, "llr+prefix");
    if (llr_.width() != grey.width() || llr_.height() != grey.height()) {
      llr_ = Image<float>(grey.width(), grey.height());
    }
    ref::PixelLlr(grey, edge_count, table, trend, llr_.view());
    ref::ColumnPrefix(llr_.view(), prefix);
  }

 private:
  Image<float> llr_;
};

// Backend::kCpu: the fast edge count, then stages 2 and 3 fused (the llr image is never
// materialised).
class FastDenseStages final : public DenseStages {
 public:
  void ComputeEdgeCount(ImageView<const uint8_t> grey, int edge_threshold,
                        ImageView<uint8_t> edge_count, TimingReport& timing) override {
    ScopedStageTimer t(timing, "features");
    fast::EdgeCount(grey, edge_threshold, edge_count);
  }
  void ComputePrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
                     const std::vector<float>& table, const SkyTrend& trend,
                     ImageView<float> prefix, TimingReport& timing) override {
    ScopedStageTimer t(timing, "llr+prefix");
    fast::LlrPrefix(grey, edge_count, table, trend, prefix);
  }
};

}  // namespace

std::unique_ptr<DenseStages> CreateCpuDenseStages(bool reference) {
  if (reference) return std::make_unique<ReferenceDenseStages>();
  return std::make_unique<FastDenseStages>();
}

}  // namespace terranav::horizon
