// The fast CPU stereo path: the stages of stages_cpu.h fused row by row and run on a small pool
// of threads (core's ThreadPool), with the row kernels of stereo_fast_kernels.inc vectorised for AVX-512, AVX2
// or the baseline instruction set (chosen at run time). Memory is bounded by processing the image
// in blocks of kBlockRows rows: only the costs and path costs of one block are held, and the
// upward SGM paths restart each block from checkpoints saved by a first, bottom-to-top pass.
// Bit-exact with the reference for census and NCC (the NCC cost is the reference's, per strip).
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages_cpu.h"
#include "terranav/core/thread_pool.h"

// The kernels use GCC vector types in always-inline helpers only: no vector crosses an ABI
// boundary, so the note about AVX vector arguments is moot.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace terranav::stereo {

#define TN_KERNEL_NS kernels_avx512
#define TN_KERNEL_TARGET __attribute__((target("avx512f,avx512bw,avx512vl,avx512dq,avx512vpopcntdq,avx2,popcnt,prefer-vector-width=512")))
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

#define TN_KERNEL_NS kernels_avx2
#define TN_KERNEL_TARGET __attribute__((target("avx2,popcnt")))
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

#define TN_KERNEL_NS kernels_base
#define TN_KERNEL_TARGET
#include "stereo/stereo_fast_kernels.inc"
#undef TN_KERNEL_NS
#undef TN_KERNEL_TARGET

namespace {

// Kernel table for the instruction set of this machine.
struct Kernels {
  decltype(&kernels_base::CensusRow) census_row;
  decltype(&kernels_base::CensusCostRow) census_cost_row;
  decltype(&kernels_base::HorizontalRow) horizontal_row;
  decltype(&kernels_base::PathRow) path_row;
  decltype(&kernels_base::SumWtaRow) sum_wta_row;
  decltype(&kernels_base::RightRow) right_row;
  decltype(&kernels_base::MedianRow) median_row;
  const char* name;
};

#define TN_KERNEL_TABLE(ns, label)                                                              \
  Kernels {                                                                                     \
    ns::CensusRow, ns::CensusCostRow, ns::HorizontalRow, ns::PathRow, ns::SumWtaRow,             \
        ns::RightRow, ns::MedianRow, label                                                      \
  }

const Kernels& SelectKernels() {
  static const Kernels k = [] {
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
        __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vpopcntdq") && __builtin_cpu_supports("avx2") &&
        __builtin_cpu_supports("popcnt")) {
      return TN_KERNEL_TABLE(kernels_avx512, "avx512");
    }
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt")) {
      return TN_KERNEL_TABLE(kernels_avx2, "avx2");
    }
    return TN_KERNEL_TABLE(kernels_base, "baseline");
  }();
  return k;
}

constexpr int kBlockRows = 16;

// Keeps the allocation when the size is unchanged (the contents are overwritten by the caller).
template <typename T>
void Reuse(Image<T>& image, int w, int h) {
  if (image.width() != w || image.height() != h) image = Image<T>(w, h);
}
constexpr int kColumnChunk = 64;  // columns per task of a vertical path

CensusWindow WindowOf(MatchingCost cost) {
  switch (cost) {
    case MatchingCost::kCensus7x7: return CensusWindow::k7x7;
    case MatchingCost::kCensus5x5: return CensusWindow::k5x5;
    default: return CensusWindow::k9x7;
  }
}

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
  PaddedBuffer l;           // (kBlockRows + 1) x W x ndp
  std::vector<uint16_t> m;  // (kBlockRows + 1) x W
  std::vector<uint16_t> checkpoints_l, checkpoints_m;  // upward paths: per block, its top row
};

class StereoMatcherCpuFast final : public StereoMatcher {
 public:
  explicit StereoMatcherCpuFast(const StereoMatcherOptions& options)
      : StereoMatcher(options, Backend::kCpu),
        k_(SelectKernels()) {}

  std::string device_name() const override { return std::string("cpu (") + k_.name + ")"; }

 protected:
  void DoCompute(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                 ImageView<int16_t> disparity_q4, ImageView<int16_t> right_disparity_q4) override;

 private:
  void Census(ImageView<const uint8_t> image, Image<uint64_t>& codes);
  // local_cost: census costs are recomputed per task (into a per-worker row) instead of read
  // from cost_, which then need not be filled (the checkpoint pass).
  void RunPaths(int y0, int rows, bool down, bool up, bool local_cost = false);

  // fn(task, worker) for task in [0, n) on pool_ (worker indexes the per-worker scratch).
  template <typename Fn>
  void Run(int n, Fn&& fn) {
    pool_->ParallelFor(0, n, [&](int64_t task, int worker) { fn(static_cast<int>(task), worker); });
  }

  std::unique_ptr<ThreadPool> pool_;  // NumThreads() threads, remade when that changes
  int pool_threads_ = 0;
  const Kernels& k_;
  // Per call.
  int w_ = 0, h_ = 0, nd_ = 0, ndp_ = 0;  // ndp_: pixel stride of the volumes, multiple of 32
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
  const CensusShape shape = GetCensusShape(WindowOf(options_.cost));
  const int rw = shape.width / 2, rh = shape.height / 2;
  const int pw = w_ + 2 * rw, ph = h_ + 2 * rh;
  Reuse(padded_, pw, ph);
  Image<uint8_t>& padded = padded_;
  for (int y = 0; y < ph; ++y) {
    const uint8_t* src = image.row(std::clamp(y - rh, 0, h_ - 1));
    uint8_t* dst = padded.row(y);
    std::memset(dst, src[0], rw);
    std::memcpy(dst + rw, src, w_);
    std::memset(dst + rw + w_, src[w_ - 1], rw);
  }
  Reuse(codes, w_, h_);
  const int chunks = (h_ + 31) / 32;
  Run(chunks, [&](int c, int) {
    for (int y = c * 32; y < std::min(h_, c * 32 + 32); ++y) {
      k_.census_row(padded.row(y), padded.stride(), w_, shape.width, shape.height, codes.row(y));
    }
  });
}

void StereoMatcherCpuFast::RunPaths(int y0, int rows, bool down, bool up, bool local_cost) {
  const StereoMatcherOptions& o = options_;
  const size_t row_l = static_cast<size_t>(w_) * ndp_;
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
    for (int x0 = 0; x0 < w_; x0 += kColumnChunk) tasks.push_back(Task{&p, x0, std::min(w_, x0 + kColumnChunk)});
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
  if (pool_ == nullptr || pool_threads_ != NumThreads()) {
    pool_.reset();  // its threads end before the new ones start
    pool_threads_ = NumThreads();
    pool_ = std::make_unique<ThreadPool>(pool_threads_);
  }
  w_ = left.width();
  h_ = left.height();
  nd_ = o.num_disparities;
  ndp_ = (nd_ + 31) / 32 * 32;
  const SgmParams sgm{o.paths, o.p1, o.p2, o.p2_edge_adaptive};
  for (int diff = 0; diff < 256; ++diff) p2_table_[diff] = static_cast<uint16_t>(EffectiveP2(sgm, diff, 0));
  left_ = left;
  right_ = right;
  const bool ncc = o.cost == MatchingCost::kNcc;
  const bool need_right = o.lr_check || !right_disparity_q4.empty();
  const size_t row_l = static_cast<size_t>(w_) * ndp_;

  if (!ncc) {
    ScopedStageTimer t(timing_, "census");
    Census(left, codes_left_);
    Census(right, codes_right_);
    Reuse(codes_right_rev_, w_, h_);
    for (int y = 0; y < h_; ++y) {
      const uint64_t* src = codes_right_.row(y);
      uint64_t* dst = codes_right_rev_.row(y);
      for (int x = 0; x < w_; ++x) dst[x] = src[w_ - 1 - x];
    }
  }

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
  const int num_blocks = (h_ + kBlockRows - 1) / kBlockRows;
  const bool any_upward = o.paths > 1;
  const int cost_bits = o.census_bits();

  // Cost rows of a block, in parallel over rows.
  auto cost_block = [&](int y0, int rows, bool with_horizontal) {
    Run(rows, [&](int r, int worker) {
      const int y = y0 + r;
      uint8_t* c = cost_.data() + r * row_l;
      if (ncc) {
        CostVolume strip;
        strip.Resize(w_, 1, nd_);
        cpu::NccCost(left_, right_, o.ncc_window, o.min_disparity, strip, y);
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
  };
  if (scratch_s_.size() != static_cast<size_t>(pool_->size()) || scratch_s_[0].size() != row_l ||
      scratch_keys_[0].size() != static_cast<size_t>(w_ + 2 * nd_)) {
    scratch_h_.assign(pool_->size(), std::vector<uint16_t>(2 * ndp_ + 2 * kPad));
    scratch_s_.assign(pool_->size(), std::vector<uint16_t>(row_l));
    scratch_keys_.assign(pool_->size(), std::vector<uint32_t>(w_ + 2 * nd_));
    scratch_cost_.assign(pool_->size(), std::vector<uint8_t>(row_l));
  }

  // Pass 1 (bottom to top): checkpoints of the upward paths at the top row of every block.
  if (any_upward) {
    ScopedStageTimer t(timing_, "sgm_up_checkpoints");
    for (PathBuffer& p : paths_) {
      if (p.dy < 0) {
        p.checkpoints_l.resize(num_blocks * row_l);
        p.checkpoints_m.resize(static_cast<size_t>(num_blocks) * w_);
      }
    }
    for (int b = num_blocks - 1; b >= 1; --b) {
      const int y0 = b * kBlockRows, rows = std::min(kBlockRows, h_ - y0);
      if (ncc) cost_block(y0, rows, false);
      RunPaths(y0, rows, false, true, /*local_cost=*/!ncc);
      for (PathBuffer& p : paths_) {
        if (p.dy >= 0) continue;
        std::memcpy(p.checkpoints_l.data() + b * row_l, p.l.data(), row_l * sizeof(uint16_t));
        std::memcpy(p.checkpoints_m.data() + static_cast<size_t>(b) * w_, p.m.data(), w_ * sizeof(uint16_t));
        // The next block up continues from this row.
        std::memcpy(p.l.data() + kBlockRows * row_l, p.l.data(), row_l * sizeof(uint16_t));
        std::memcpy(p.m.data() + static_cast<size_t>(kBlockRows) * w_, p.m.data(), w_ * sizeof(uint16_t));
      }
    }
  }

  Reuse(raw_left_, w_, h_);
  Reuse(raw_right_, w_, h_);
  Image<int16_t>& raw_left = raw_left_;
  Image<int16_t>& raw_right = raw_right_;
  {
    for (int b = 0; b < num_blocks; ++b) {
      const int y0 = b * kBlockRows, rows = std::min(kBlockRows, h_ - y0);
      {
        ScopedStageTimer tc(timing_, "cost_horizontal");
        cost_block(y0, rows, true);
      }
      for (PathBuffer& p : paths_) {
        if (p.dy > 0 && b > 0) {  // previous block's last row -> row 0
          std::memcpy(p.l.data(), p.l.data() + kBlockRows * row_l, row_l * sizeof(uint16_t));
          std::memcpy(p.m.data(), p.m.data() + static_cast<size_t>(kBlockRows) * w_, w_ * sizeof(uint16_t));
        }
        if (p.dy < 0 && b + 1 < num_blocks) {  // checkpoint of the block below -> row `rows`
          std::memcpy(p.l.data() + rows * row_l, p.checkpoints_l.data() + (b + 1) * row_l,
                      row_l * sizeof(uint16_t));
          std::memcpy(p.m.data() + static_cast<size_t>(rows) * w_,
                      p.checkpoints_m.data() + static_cast<size_t>(b + 1) * w_, w_ * sizeof(uint16_t));
        }
      }
      {
        ScopedStageTimer tp(timing_, "paths_vertical_diagonal");
        RunPaths(y0, rows, true, true);
      }
      ScopedStageTimer tw(timing_, "sum_wta");
      Run(rows, [&](int r, int worker) {
        std::vector<const uint16_t*> parts;
        parts.push_back(horizontal_.data() + r * row_l);
        for (PathBuffer& p : paths_) {
          parts.push_back(p.l.data() + (p.dy > 0 ? r + 1 : r) * row_l);
        }
        uint16_t* s = scratch_s_[worker].data();
        const int y = y0 + r;
        k_.sum_wta_row(parts.data(), static_cast<int>(parts.size()), w_, nd_, ndp_, o.min_disparity,
                       o.uniqueness_ratio, o.subpixel, s, raw_left.row(y));
        if (need_right) {
          k_.right_row(s, w_, nd_, ndp_, o.min_disparity, o.subpixel, scratch_keys_[worker].data(),
                       raw_right.row(y));
        }
      });
    }
  }

  Reuse(out_left_, w_, h_);
  Reuse(out_right_, w_, h_);
  Image<int16_t>& out_left = out_left_;
  Image<int16_t>& out_right = out_right_;
  if (o.median) {
    ScopedStageTimer t(timing_, "median");
    auto median = [&](const Image<int16_t>& in, Image<int16_t>& out) {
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
          k_.median_row(pad.data() + 1, pad.data() + (w_ + 2) + 1, pad.data() + 2 * (w_ + 2) + 1,
                        w_, out.row(y));
        }
      });
    };
    median(raw_left, out_left);
    if (need_right) median(raw_right, out_right);
  } else {
    std::swap(out_left_, raw_left_);
    std::swap(out_right_, raw_right_);
  }
  if (o.lr_check) {
    ScopedStageTimer t(timing_, "lr_check");
    const int chunks = (h_ + 63) / 64;
    Run(chunks, [&](int c, int) {
      const int y0 = c * 64, rows = std::min(64, h_ - y0);
      cpu::LeftRightCheck(out_left.view().sub(0, y0, w_, rows),
                          ImageView<const int16_t>(out_right.view().sub(0, y0, w_, rows)),
                          o.lr_max_diff_px);
    });
  }
  if (o.speckle_window_size > 0) {
    ScopedStageTimer t(timing_, "speckle");
    cpu::RemoveSpeckles(out_left, o.speckle_window_size, o.speckle_range);
  }
  for (int y = 0; y < h_; ++y) {
    std::memcpy(disparity_q4.row(y), out_left.row(y), w_ * sizeof(int16_t));
    if (!right_disparity_q4.empty()) {
      std::memcpy(right_disparity_q4.row(y), out_right.row(y), w_ * sizeof(int16_t));
    }
  }
}

}  // namespace

std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuFast(const StereoMatcherOptions& options) {
  return std::unique_ptr<StereoMatcher>(new StereoMatcherCpuFast(options));
}

}  // namespace terranav::stereo
