// CPU dense stages of horizon detection (detect_stages.h contract): pixel log-likelihood ratios
// by table lookup and their column prefix sums.
#include <algorithm>

#include "horizon/internal/detect_dense.h"
#include "horizon/internal/detect_stages.h"

namespace terranav::horizon {

namespace cpu {

void PixelLlr(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
              const std::vector<float>& table, const SkyTrend& trend, ImageView<float> llr) {
  CheckSameSize(grey, edge_count, "cpu::PixelLlr(grey, edge_count)");
  CheckSameSize(grey, llr, "cpu::PixelLlr(grey, llr)");
  TN_CHECK(static_cast<int>(table.size()) == kLlrTableSize, InvalidArgument,
           "cpu::PixelLlr: table has " << table.size() << " entries, expected " << kLlrTableSize);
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
           "cpu::ColumnPrefix: prefix is " << prefix.width() << "x" << prefix.height()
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

}  // namespace cpu

namespace {

// The CPU path fuses stages 2 and 3 (the same additions in the same order, so the result is the
// reference's to the bit) and never materialises the llr image.
class CpuDenseStages final : public DenseStages {
 public:
  void ComputeEdgeCount(ImageView<const uint8_t> grey, int edge_threshold,
                        ImageView<uint8_t> edge_count, TimingReport& timing) override {
    ScopedStageTimer t(timing, "features");
    cpu::EdgeCount(grey, edge_threshold, edge_count);
  }
  void ComputePrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
                     const std::vector<float>& table, const SkyTrend& trend,
                     ImageView<float> prefix, TimingReport& timing) override {
    ScopedStageTimer t(timing, "llr+prefix");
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
};

}  // namespace

std::unique_ptr<DenseStages> CreateCpuDenseStages() { return std::make_unique<CpuDenseStages>(); }

}  // namespace terranav::horizon
