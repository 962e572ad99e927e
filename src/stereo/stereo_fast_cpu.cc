// The fast CPU stereo path: the stages of stages_cpu.h fused row by row and run on a small pool
// of threads (core's ThreadPool), with the row kernels of stereo_fast_kernels.inc at the SIMD level
// of stages_fast.h (AVX-512, AVX2 or scalar; TERRANAV_SIMD or the widest available). Memory is
// bounded by processing the image in blocks of kBlockRows rows: only the costs and path costs of
// one block are held, and the upward SGM paths restart each block from checkpoints saved by a
// first, bottom-to-top pass. Bit-exact with the reference for census and NCC (the NCC cost is the
// reference's, per strip).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages_cpu.h"
#include "stereo/internal/stages_fast.h"
#include "terranav/core/thread_pool.h"

namespace terranav::stereo {

namespace {

constexpr int kBlockRows = 16;

// Keeps the allocation when the size is unchanged (the contents are overwritten by the caller).
template <typename T>
void Reuse(Image<T>& image, int w, int h) {
  if (image.width() != w || image.height() != h) image = Image<T>(w, h);
}
constexpr int kColumnChunk = 64;  // columns per task of a vertical path

// Path costs of one SGM direction over one block, with one extra row (the neighbour row of the
// block: row 0 for downward paths, row kBlockRows for upward ones).
// uint16 storage with kPad elements before and after: the SGM step reads one lane beyond each
// end of a pixel's vector.
constexpr size_t kPad = 32;
struct PaddedBuffer {
  std::vector<uint16_t> storage;
  void resize(size_t n) {
    if (storage.size() != n + 2 * kPad) storage.assign(n + 2 * kPad, 0);
  }
  uint16_t* data() { return storage.data() + kPad; }
};

struct PathBuffer {
  int dx = 0, dy = 0;
  PaddedBuffer l;                                      // (kBlockRows + 1) x W x ndp
  std::vector<uint16_t> m;                             // (kBlockRows + 1) x W
  std::vector<uint16_t> checkpoints_l, checkpoints_m;  // upward paths: per block, its top row
};

class StereoMatcherCpuFast final : public StereoMatcher {
 public:
  StereoMatcherCpuFast(const StereoMatcherOptions& options, fast::SimdLevel level)
      : StereoMatcher(options, Backend::kCpu), k_(fast::KernelsFor(level)) {}

  std::string device_name() const override { return std::string("cpu (") + k_.name + ")"; }

 protected:
  void DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                 ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4) override;

 private:
  // The steps of DoCompute, in order.
  void BeginFrame(ImageView<const uint8_t> left, ImageView<const uint8_t> right);
  void ComputeCensus();  // codes of both images, and the right codes reversed along each row
  void PrepareBuffers();
  void SaveUpwardCheckpoints();              // pass 1, bottom to top
  void AggregateAndSelect(bool need_right);  // pass 2, top to bottom: raw_left_, raw_right_
  void FilterMedian(bool need_right);        // raw_* -> out_*
  void CheckLeftRight();
  void RemoveSpeckles();
  void CopyOut(ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4) const;

  // Pieces of the passes.
  void Census(ImageView<const uint8_t> image, Image<uint64_t>& codes);
  // Cost rows of a block into cost_, in parallel over rows; with_horizontal: also the horizontal
  // path costs into horizontal_.
  void CostBlock(int y0, int rows, bool with_horizontal);
  // local_cost: census costs are recomputed per task (into a per-worker row) instead of read
  // from cost_, which then need not be filled (the checkpoint pass).
  void RunPaths(int y0, int rows, bool down, bool up, bool local_cost = false);
  // Before block b of pass 2: the downward paths continue from the previous block's last row, the
  // upward ones from the checkpoint of the block below.
  void CarryPathRows(int b, int rows, int num_blocks);
  void SumWtaBlock(int y0, int rows, bool need_right);
  void Median(const Image<int16_t>& in, Image<int16_t>& out);

  // fn(task, worker) for task in [0, n) on pool_ (worker indexes the per-worker scratch).
  template <typename Fn>
  void Run(int n, Fn&& fn) {
    pool_->ParallelFor(0, n, [&](int64_t task, int worker) { fn(static_cast<int>(task), worker); });
  }

  std::unique_ptr<ThreadPool> pool_;  // NumThreads() threads, remade when that changes
  int pool_threads_ = 0;
  const fast::Kernels& k_;
  // Per call.
  int w_ = 0, h_ = 0, nd_ = 0, ndp_ = 0;  // ndp_: pixel stride of the volumes, multiple of 32
  size_t row_l_ = 0;                      // elements of one volume row: w_ * ndp_
  int num_blocks_ = 0;
  bool ncc_ = false;
  ImageView<const uint8_t> left_, right_;
  Image<uint64_t> codes_left_, codes_right_, codes_right_rev_;
  Image<uint8_t> padded_;
  Image<int16_t> raw_left_, raw_right_, out_left_, out_right_;
  std::vector<uint8_t> cost_;  // kBlockRows x W x ndp
  PaddedBuffer horizontal_;    // kBlockRows x W x ndp
  std::vector<PathBuffer> paths_;
  std::vector<std::vector<uint16_t>> scratch_h_, scratch_s_;  // per worker
  std::vector<std::vector<uint32_t>> scratch_keys_;
  std::vector<std::vector<uint8_t>> scratch_cost_;
  uint16_t p2_table_[256] = {};
};

void StereoMatcherCpuFast::Census(ImageView<const uint8_t> image, Image<uint64_t>& codes) {
  const CensusWindow window = CensusWindowOf(options_.cost);
  fast::PadForCensus(image, window, padded_);
  Reuse(codes, w_, h_);
  const int chunks = (h_ + 31) / 32;
  Run(chunks, [&](int c, int) {
    fast::CensusRows(k_, padded_.view(), window, codes.view(), c * 32, std::min(h_, c * 32 + 32));
  });
}

void StereoMatcherCpuFast::RunPaths(int y0, int rows, bool down, bool up, bool local_cost) {
  const StereoMatcherOptions& o = options_;
  const size_t row_l = row_l_;
  // Tasks: a vertical path split in column chunks, a diagonal one as a whole.
  struct Task {
    PathBuffer* path;
    int x0, x1;
  };
  std::vector<Task> tasks;
  auto wanted = [&](const PathBuffer& p) { return p.dy < 0 ? up : down; };
  for (PathBuffer& p : paths_) {
    if (wanted(p) && p.dx != 0) tasks.insert(tasks.begin(), Task{&p, 0, w_});  // big tasks first
  }
  for (PathBuffer& p : paths_) {
    if (!wanted(p) || p.dx != 0) continue;
    for (int x0 = 0; x0 < w_; x0 += kColumnChunk)
      tasks.push_back(Task{&p, x0, std::min(w_, x0 + kColumnChunk)});
  }
  Run(static_cast<int>(tasks.size()), [&](int t, int worker) {
    const Task& task = tasks[t];
    PathBuffer& p = *task.path;
    const bool upward = p.dy < 0;
    const bool has_neighbour_row = upward ? (y0 + rows < h_) : (y0 > 0);
    for (int i = 0; i < rows; ++i) {
      // Block row r (image row y0 + r) lives in buffer row r + 1 (downward) or r (upward).
      const int r = upward ? rows - 1 - i : i;
      const int buf = upward ? r : r + 1;
      const int prev_buf = upward ? r + 1 : r;
      const bool has_prev = i > 0 || has_neighbour_row;
      const int y = y0 + r;
      const int y_prev = upward ? y + 1 : y - 1;
      const uint16_t* prev_l = has_prev ? p.l.data() + prev_buf * row_l : nullptr;
      const uint16_t* prev_m = has_prev ? p.m.data() + static_cast<size_t>(prev_buf) * w_ : nullptr;
      const uint8_t* cost_row = cost_.data() + r * row_l;
      if (local_cost) {
        uint8_t* c = scratch_cost_[worker].data();
        k_.census_cost_row(codes_left_.row(y), codes_right_rev_.row(y), w_, task.x0, task.x1, nd_,
                           ndp_, o.min_disparity, o.census_bits(), c);
        cost_row = c;
      }
      k_.path_row(prev_l, prev_m, p.dx, cost_row, left_.row(y),
                  has_prev ? left_.row(y_prev) : left_.row(y), task.x0, task.x1, w_, nd_, ndp_,
                  o.p1, p2_table_, p.l.data() + buf * row_l,
                  p.m.data() + static_cast<size_t>(buf) * w_);
    }
  });
}

void StereoMatcherCpuFast::DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                                     ImageView<int16_t> disparity_q4,
                                     ImageView<int16_t> right_disparity_q4) {
  const StereoMatcherOptions& o = options_;
  const bool need_right = o.lr_check || !right_disparity_q4.empty();
  BeginFrame(left, right);
  if (!ncc_) {
    ScopedStageTimer t(timing_, "census");
    ComputeCensus();
  }
  PrepareBuffers();
  if (o.paths > 1) {
    ScopedStageTimer t(timing_, "sgm_up_checkpoints");
    SaveUpwardCheckpoints();
  }
  AggregateAndSelect(need_right);
  FilterMedian(need_right);
  if (o.lr_check) {
    ScopedStageTimer t(timing_, "lr_check");
    CheckLeftRight();
  }
  if (o.speckle_window_size > 0) {
    ScopedStageTimer t(timing_, "speckle");
    RemoveSpeckles();
  }
  CopyOut(disparity_q4, right_disparity_q4);
}

void StereoMatcherCpuFast::BeginFrame(ImageView<const uint8_t> left,
                                      ImageView<const uint8_t> right) {
  if (pool_ == nullptr || pool_threads_ != NumThreads()) {
    pool_.reset();  // its threads end before the new ones start
    pool_threads_ = NumThreads();
    pool_ = std::make_unique<ThreadPool>(pool_threads_);
  }
  const StereoMatcherOptions& o = options_;
  w_ = left.width();
  h_ = left.height();
  nd_ = o.num_disparities;
  ndp_ = (nd_ + 31) / 32 * 32;
  row_l_ = static_cast<size_t>(w_) * ndp_;
  num_blocks_ = (h_ + kBlockRows - 1) / kBlockRows;
  ncc_ = o.cost == MatchingCost::kNcc;
  const SgmParams sgm{o.paths, o.p1, o.p2, o.p2_edge_adaptive};
  for (int diff = 0; diff < 256; ++diff)
    p2_table_[diff] = static_cast<uint16_t>(EffectiveP2(sgm, diff, 0));
  left_ = left;
  right_ = right;
}

void StereoMatcherCpuFast::ComputeCensus() {
  Census(left_, codes_left_);
  Census(right_, codes_right_);
  Reuse(codes_right_rev_, w_, h_);
  for (int y = 0; y < h_; ++y) {
    const uint64_t* src = codes_right_.row(y);
    uint64_t* dst = codes_right_rev_.row(y);
    for (int x = 0; x < w_; ++x) dst[x] = src[w_ - 1 - x];
  }
}

void StereoMatcherCpuFast::PrepareBuffers() {
  const StereoMatcherOptions& o = options_;
  const size_t row_l = row_l_;
  cost_.resize(kBlockRows * row_l);
  horizontal_.resize(kBlockRows * row_l);
  if (paths_.empty()) {
    for (int r = 1; r < o.paths; ++r) {
      if (kPathDirections[r].dy == 0) continue;  // right to left is part of the horizontal pass
      PathBuffer p;
      p.dx = kPathDirections[r].dx;
      p.dy = kPathDirections[r].dy;
      paths_.push_back(std::move(p));
    }
  }
  for (PathBuffer& p : paths_) {
    p.l.resize((kBlockRows + 1) * row_l);
    p.m.resize(static_cast<size_t>(kBlockRows + 1) * w_);
  }
  if (scratch_s_.size() != static_cast<size_t>(pool_->size()) || scratch_s_[0].size() != row_l ||
      scratch_keys_[0].size() != static_cast<size_t>(w_ + 2 * nd_)) {
    scratch_h_.assign(pool_->size(), std::vector<uint16_t>(2 * ndp_ + 2 * kPad));
    scratch_s_.assign(pool_->size(), std::vector<uint16_t>(row_l));
    scratch_keys_.assign(pool_->size(), std::vector<uint32_t>(w_ + 2 * nd_));
    scratch_cost_.assign(pool_->size(), std::vector<uint8_t>(row_l));
  }
}

void StereoMatcherCpuFast::CostBlock(int y0, int rows, bool with_horizontal) {
  const StereoMatcherOptions& o = options_;
  const size_t row_l = row_l_;
  const int cost_bits = o.census_bits();
  Run(rows, [&](int r, int worker) {
    const int y = y0 + r;
    uint8_t* c = cost_.data() + r * row_l;
    if (ncc_) {
      CostVolume strip;
      strip.Resize(w_, 1, nd_);
      ref::NccCost(left_, right_, o.ncc_window, o.min_disparity, strip, y);
      for (int x = 0; x < w_; ++x) {
        std::memcpy(c + static_cast<size_t>(x) * ndp_, strip.at(x, 0), nd_);
        std::memset(c + static_cast<size_t>(x) * ndp_ + nd_, 0, ndp_ - nd_);
      }
    } else {
      k_.census_cost_row(codes_left_.row(y), codes_right_rev_.row(y), w_, 0, w_, nd_, ndp_,
                         o.min_disparity, cost_bits, c);
    }
    if (with_horizontal) {
      uint16_t* scratch = scratch_h_[worker].data();
      k_.horizontal_row(c, left_.row(y), w_, nd_, ndp_, o.p1, p2_table_, o.paths > 1,
                        horizontal_.data() + r * row_l, scratch);
    }
  });
}

void StereoMatcherCpuFast::SaveUpwardCheckpoints() {
  const size_t row_l = row_l_;
  for (PathBuffer& p : paths_) {
    if (p.dy < 0) {
      p.checkpoints_l.resize(num_blocks_ * row_l);
      p.checkpoints_m.resize(static_cast<size_t>(num_blocks_) * w_);
    }
  }
  for (int b = num_blocks_ - 1; b >= 1; --b) {
    const int y0 = b * kBlockRows, rows = std::min(kBlockRows, h_ - y0);
    if (ncc_) CostBlock(y0, rows, false);
    RunPaths(y0, rows, false, true, /*local_cost=*/!ncc_);
    for (PathBuffer& p : paths_) {
      if (p.dy >= 0) continue;
      std::memcpy(p.checkpoints_l.data() + b * row_l, p.l.data(), row_l * sizeof(uint16_t));
      std::memcpy(p.checkpoints_m.data() + static_cast<size_t>(b) * w_, p.m.data(),
                  w_ * sizeof(uint16_t));
      // The next block up continues from this row.
      std::memcpy(p.l.data() + kBlockRows * row_l, p.l.data(), row_l * sizeof(uint16_t));
      std::memcpy(p.m.data() + static_cast<size_t>(kBlockRows) * w_, p.m.data(),
                  w_ * sizeof(uint16_t));
    }
  }
}

void StereoMatcherCpuFast::CarryPathRows(int b, int rows, int num_blocks) {
  const size_t row_l = row_l_;
  for (PathBuffer& p : paths_) {
    if (p.dy > 0 && b > 0) {  // previous block's last row -> row 0
      std::memcpy(p.l.data(), p.l.data() + kBlockRows * row_l, row_l * sizeof(uint16_t));
      std::memcpy(p.m.data(), p.m.data() + static_cast<size_t>(kBlockRows) * w_,
                  w_ * sizeof(uint16_t));
    }
    if (p.dy < 0 && b + 1 < num_blocks) {  // checkpoint of the block below -> row `rows`
      std::memcpy(p.l.data() + rows * row_l, p.checkpoints_l.data() + (b + 1) * row_l,
                  row_l * sizeof(uint16_t));
      std::memcpy(p.m.data() + static_cast<size_t>(rows) * w_,
                  p.checkpoints_m.data() + static_cast<size_t>(b + 1) * w_, w_ * sizeof(uint16_t));
    }
  }
}

void StereoMatcherCpuFast::SumWtaBlock(int y0, int rows, bool need_right) {
  const StereoMatcherOptions& o = options_;
  const size_t row_l = row_l_;
  Run(rows, [&](int r, int worker) {
    std::vector<const uint16_t*> parts;
    parts.push_back(horizontal_.data() + r * row_l);
    for (PathBuffer& p : paths_) {
      parts.push_back(p.l.data() + (p.dy > 0 ? r + 1 : r) * row_l);
    }
    uint16_t* s = scratch_s_[worker].data();
    const int y = y0 + r;
    k_.sum_wta_row(parts.data(), static_cast<int>(parts.size()), w_, nd_, ndp_, o.min_disparity,
                   o.uniqueness_ratio, o.subpixel, s, raw_left_.row(y));
    if (need_right) {
      k_.right_row(s, w_, nd_, ndp_, o.min_disparity, o.subpixel, scratch_keys_[worker].data(),
                   raw_right_.row(y));
    }
  });
}

void StereoMatcherCpuFast::AggregateAndSelect(bool need_right) {
  Reuse(raw_left_, w_, h_);
  Reuse(raw_right_, w_, h_);
  for (int b = 0; b < num_blocks_; ++b) {
    const int y0 = b * kBlockRows, rows = std::min(kBlockRows, h_ - y0);
    {
      ScopedStageTimer tc(timing_, "cost_horizontal");
      CostBlock(y0, rows, true);
    }
    CarryPathRows(b, rows, num_blocks_);
    {
      ScopedStageTimer tp(timing_, "paths_vertical_diagonal");
      RunPaths(y0, rows, true, true);
    }
    ScopedStageTimer tw(timing_, "sum_wta");
    SumWtaBlock(y0, rows, need_right);
  }
}

void StereoMatcherCpuFast::Median(const Image<int16_t>& in, Image<int16_t>& out) {
  const int chunks = (h_ + 31) / 32;
  Run(chunks, [&](int c, int) {
    std::vector<int16_t> pad(3 * static_cast<size_t>(w_ + 2));
    for (int y = c * 32; y < std::min(h_, c * 32 + 32); ++y) {
      for (int j = 0; j < 3; ++j) {
        const int16_t* src = in.row(std::clamp(y + j - 1, 0, h_ - 1));
        int16_t* dst = pad.data() + j * static_cast<size_t>(w_ + 2);
        dst[0] = src[0];
        std::memcpy(dst + 1, src, w_ * sizeof(int16_t));
        dst[w_ + 1] = src[w_ - 1];
      }
      k_.median_row(pad.data() + 1, pad.data() + (w_ + 2) + 1, pad.data() + 2 * (w_ + 2) + 1, w_,
                    out.row(y));
    }
  });
}

void StereoMatcherCpuFast::FilterMedian(bool need_right) {
  Reuse(out_left_, w_, h_);
  Reuse(out_right_, w_, h_);
  if (options_.median) {
    ScopedStageTimer t(timing_, "median");
    Median(raw_left_, out_left_);
    if (need_right) Median(raw_right_, out_right_);
  } else {
    std::swap(out_left_, raw_left_);
    std::swap(out_right_, raw_right_);
  }
}

void StereoMatcherCpuFast::CheckLeftRight() {
  const int chunks = (h_ + 63) / 64;
  Run(chunks, [&](int c, int) {
    const int y0 = c * 64, rows = std::min(64, h_ - y0);
    ref::LeftRightCheck(out_left_.view().sub(0, y0, w_, rows),
                        ImageView<const int16_t>(out_right_.view().sub(0, y0, w_, rows)),
                        options_.lr_max_diff_px);
  });
}

void StereoMatcherCpuFast::RemoveSpeckles() {
  ref::RemoveSpeckles(out_left_, options_.speckle_window_size, options_.speckle_range);
}

void StereoMatcherCpuFast::CopyOut(ImageView<int16_t> disparity_q4,
                                   ImageView<int16_t> right_disparity_q4) const {
  for (int y = 0; y < h_; ++y) {
    std::memcpy(disparity_q4.row(y), out_left_.row(y), w_ * sizeof(int16_t));
    if (!right_disparity_q4.empty()) {
      std::memcpy(right_disparity_q4.row(y), out_right_.row(y), w_ * sizeof(int16_t));
    }
  }
}

}  // namespace

std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuFast(const StereoMatcherOptions& options) {
  return CreateStereoMatcherCpuFast(options, fast::DefaultSimdLevel());
}

std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuFast(const StereoMatcherOptions& options,
                                                          fast::SimdLevel level) {
  return std::unique_ptr<StereoMatcher>(new StereoMatcherCpuFast(options, level));
}

}  // namespace terranav::stereo
