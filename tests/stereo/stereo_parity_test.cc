// Parity: the Vulkan stereo stages (shaders/stereo/*.comp, src/stereo/*_vk.cc) against their ref::
// reference stages, then the whole Vulkan matcher against the CPU reference matcher. Census and
// every integer stage are bit-exact; NCC costs agree within kNccCostMaxDiff on at most
// kNccCostMaxMismatchFraction of the costs, and everything after the cost is bit-exact given the
// same cost. Awkward sizes (1x1, 7x5, one workgroup + 1, 631x479 with padded strides), negative
// and positive min_disparity, 1/4/8 paths, strips down to one row (the path state carried across
// strip boundaries), threads per path line from 1 up, and a sweep of VulkanTuning shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <random>
#include <sstream>
#include <vector>

#include "gpu/recorder.h"
#include "parity_harness.h"
#include "stereo/internal/matcher_factory.h"
#include "stereo/internal/stages.h"
#include "stereo_scenes.h"
#include "testing/images.h"
#include "testing/tolerances.h"
#include "testing/vulkan_test.h"

namespace terranav::stereo {
namespace {

using testing::ImagesEqual;
using testing::RandomImage;
using testing::TexturedImage;

const VulkanTuning kTunings[] = {{16, 8}, {8, 8}, {32, 4}, {64, 1}};

std::string TuningName(const VulkanTuning& t) {
  std::ostringstream s;
  s << t.local_x << "x" << t.local_y;
  return s.str();
}

// A right image that sees the left one shifted by `shift` px, plus noise: real matches exist.
Image<uint8_t> ShiftedRight(const Image<uint8_t>& left, int shift, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-3, 3);
  Image<uint8_t> right(left.width(), left.height());
  for (int y = 0; y < left.height(); ++y) {
    for (int x = 0; x < left.width(); ++x) {
      const int xs = std::clamp(x + shift + (y / 9) % 3, 0, left.width() - 1);
      right(x, y) = static_cast<uint8_t>(std::clamp(left(xs, y) + noise(rng), 0, 255));
    }
  }
  return right;
}

// Rows [y_begin, y_begin + rows) of a CPU volume in the device layout (padding d >= D is 0).
template <typename T>
std::vector<T> PackStrip(const Volume<T>& v, const vk::DisparityLayout& layout, int y_begin,
                         int rows) {
  std::vector<T> out(static_cast<size_t>(v.width) * rows * layout.padded(), T{});
  for (int r = 0; r < rows; ++r) {
    for (int x = 0; x < v.width; ++x) {
      std::copy(v.at(x, y_begin + r), v.at(x, y_begin + r) + v.depth,
                out.data() + (static_cast<size_t>(r) * v.width + x) * layout.padded());
    }
  }
  return out;
}

// Compares a downloaded device strip with rows [y_begin, y_begin + rows) of the CPU volume:
// mismatch count, largest difference and first (x, y, d).
template <typename T>
::testing::AssertionResult StripNear(const Volume<T>& expected, const std::vector<T>& actual,
                                     const vk::DisparityLayout& layout, int y_begin, int rows,
                                     int tolerance, double max_fraction = 0.0) {
  long long mismatches = 0, total = 0;
  int largest = 0, fx = -1, fy = -1, fd = -1, fe = 0, fa = 0;
  for (int r = 0; r < rows; ++r) {
    for (int x = 0; x < expected.width; ++x) {
      const T* e = expected.at(x, y_begin + r);
      const T* a = actual.data() + (static_cast<size_t>(r) * expected.width + x) * layout.padded();
      for (int d = 0; d < expected.depth; ++d) {
        ++total;
        const int diff = std::abs(static_cast<int>(e[d]) - static_cast<int>(a[d]));
        if (diff == 0) continue;
        if (mismatches == 0) {
          fx = x, fy = y_begin + r, fd = d, fe = e[d], fa = a[d];
        }
        ++mismatches;
        largest = std::max(largest, diff);
      }
    }
  }
  const double fraction = total > 0 ? static_cast<double>(mismatches) / total : 0.0;
  if (largest <= tolerance && fraction <= max_fraction) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << mismatches << " of " << total << " elements differ (share " << fraction << ", allowed "
         << max_fraction << "); largest difference " << largest << " (allowed " << tolerance
         << "); first at (x " << fx << ", y " << fy << ", d " << fd << "): expected " << fe
         << ", actual " << fa;
}

template <typename T>
std::vector<T> Download(gpu::Recorder& rec, const gpu::Buffer& buffer, size_t count) {
  std::vector<T> out(count);
  rec.DownloadBytes(buffer, out.data(), count * sizeof(T));
  return out;
}

template <typename T>
ImageView<const T> ConstView(const Image<T>& image) {
  return image.view();
}

class StereoParity : public testing::VulkanTest {};

// --- stage 2: census cost ---

TEST_F(StereoParity, CensusCostBitExact) {
  struct Case {
    int w, h, min_d, num_d, strip_rows;
    std::ptrdiff_t code_stride;
  };
  const Case cases[] = {{1, 1, 0, 16, 1, -1},         {7, 5, -3, 16, 2, 9},
                        {17, 9, 5, 20, 4, -1},        {33, 9, -40, 37, 9, -1},
                        {631, 479, -8, 64, 200, 640}, {290, 3, 5, 288, 2, -1}};  // a span above 256
  for (const Case& c : cases) {
    const Image<uint8_t> left = TexturedImage(c.w, c.h, 11 + c.w);
    const Image<uint8_t> right = ShiftedRight(left, 3, 12);
    for (CensusWindow window : {CensusWindow::k5x5, CensusWindow::k9x7}) {
      Image<uint64_t> cl(c.w, c.h), cr(c.w, c.h);
      ref::CensusTransform(left, window, cl);
      ref::CensusTransform(right, window, cr);
      CostVolume expected(c.w, c.h, c.num_d);
      ref::CensusCost(cl, cr, c.min_d, GetCensusShape(window).bits(), expected);
      for (const VulkanTuning& t : kTunings) {
        if (c.w > 100 && t.local_x != 16) continue;  // the big case once: it checks size, not shape
        const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx_, c.num_d);
        vk::CensusCost kernel(ctx_, layout, c.min_d, window, t);
        gpu::DeviceImage<uint64_t> dl(ctx_, c.w, c.h, 1, c.code_stride),
            dr(ctx_, c.w, c.h, 1, c.code_stride);
        gpu::Buffer cost(ctx_, vk::CostStripBytes(layout, c.w, c.strip_rows));
        for (int y0 = 0; y0 < c.h; y0 += c.strip_rows) {
          const int rows = std::min(c.strip_rows, c.h - y0);
          gpu::Recorder rec(ctx_);
          rec.Upload(dl, ConstView(cl));
          rec.Upload(dr, ConstView(cr));
          kernel.Record(rec, dl, dr, cost, y0, rows);
          auto actual = Download<uint8_t>(rec, cost, vk::CostStripBytes(layout, c.w, rows));
          rec.SubmitAndWait();
          ASSERT_TRUE(StripNear(expected, actual, layout, y0, rows, testing::kCostExact))
              << c.w << "x" << c.h << " d [" << c.min_d << ", +" << c.num_d << ") window "
              << CensusWindowName(window) << " rows " << y0 << "+" << rows << " tuning "
              << TuningName(t);
        }
      }
    }
  }
}

// --- stage 2: NCC cost ---

TEST_F(StereoParity, NccCostWithinTolerance) {
  struct Case {
    int w, h, min_d, num_d, window;
    std::ptrdiff_t stride;
  };
  const Case cases[] = {{1, 1, 0, 4, 3, -1},
                        {7, 5, -2, 8, 3, 12},
                        {17, 9, 1, 16, 5, -1},
                        {61, 37, -6, 32, 7, 64},
                        {96, 40, 3, 24, 11, -1}};
  long long mismatched = 0, total = 0;
  for (const Case& c : cases) {
    const Image<uint8_t> left_c = TexturedImage(c.w, c.h, 21 + c.w);
    const Image<uint8_t> right_c = ShiftedRight(left_c, 2, 22);
    // Padded host strides; a flat band gives zero-variance windows (rho = 0).
    Image<uint8_t> left(c.w, c.h, 1, 0, c.stride), right(c.w, c.h, 1, 0, c.stride);
    for (int y = 0; y < c.h; ++y) {
      for (int x = 0; x < c.w; ++x) {
        left(x, y) = y < c.h / 4 && c.h > 4 ? 77 : left_c(x, y);
        right(x, y) = y < c.h / 4 && c.h > 4 ? 77 : right_c(x, y);
      }
    }
    CostVolume expected(c.w, c.h, c.num_d);
    ref::NccCost(left, right, c.window, c.min_d, expected);
    for (const VulkanTuning& t : kTunings) {
      const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx_, c.num_d);
      vk::NccCost kernel(ctx_, layout, c.min_d, c.window, t);
      gpu::DeviceImage<uint8_t> dl(ctx_, c.w, c.h, 1, c.stride), dr(ctx_, c.w, c.h);
      gpu::Buffer sl(ctx_, vk::NccCost::StatsBytes(c.w, c.h)),
          sr(ctx_, vk::NccCost::StatsBytes(c.w, c.h));
      const int strip = std::max(1, c.h / 2);
      gpu::Buffer cost(ctx_, vk::CostStripBytes(layout, c.w, strip));
      for (int y0 = 0; y0 < c.h; y0 += strip) {
        const int rows = std::min(strip, c.h - y0);
        gpu::Recorder rec(ctx_);
        rec.Upload(dl, ConstView(left));
        rec.Upload(dr, ConstView(right));
        kernel.RecordStats(rec, dl, sl);
        kernel.RecordStats(rec, dr, sr);
        kernel.Record(rec, dl, dr, sl, sr, cost, y0, rows);
        auto actual = Download<uint8_t>(rec, cost, vk::CostStripBytes(layout, c.w, rows));
        rec.SubmitAndWait();
        ASSERT_TRUE(StripNear(expected, actual, layout, y0, rows, testing::kNccCostMaxDiff,
                              testing::kNccCostMaxMismatchFraction))
            << c.w << "x" << c.h << " window " << c.window << " rows " << y0 << "+" << rows
            << " tuning " << TuningName(t);
        for (int r = 0; r < rows; ++r) {
          for (int x = 0; x < c.w; ++x) {
            for (int d = 0; d < c.num_d; ++d) {
              ++total;
              mismatched += expected.at(x, y0 + r)[d] !=
                            actual[(static_cast<size_t>(r) * c.w + x) * layout.padded() + d];
            }
          }
        }
      }
    }
  }
  std::cout << "NCC cost parity: " << mismatched << " of " << total
            << " costs differ by one step (share " << static_cast<double>(mismatched) / total
            << ")\n";
}

// --- stage 3: SGM, strips and carried path state ---

struct SgmCase {
  int w, h, num_d, paths, strip_rows, threads;
  bool edge_adaptive;
  int p1, p2;
};

void RunSgmCase(const std::shared_ptr<gpu::Context>& ctx, const SgmCase& c, const VulkanTuning& t,
                int max_cost, uint32_t seed, bool subgroup_ops = true) {
  // Random costs stress the recurrence (every branch of the min); grey drives edge-adaptive P2.
  CostVolume cost(c.w, c.h, c.num_d);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, max_cost);
  for (uint8_t& v : cost.data) v = static_cast<uint8_t>(dist(rng));
  const Image<uint8_t> grey = RandomImage<uint8_t>(c.w, c.h, seed + 1, 0, 255, c.w + 3);
  const SgmParams params{c.paths, c.p1, c.p2, c.edge_adaptive};
  CostSum expected;
  ref::AggregateSgm(cost, grey, params, expected);

  const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx, c.num_d, c.threads);
  vk::SgmAggregate sgm(ctx, layout, params, max_cost, t, subgroup_ops);
  sgm.Prepare(c.w, c.h, c.strip_rows);
  gpu::DeviceImage<uint8_t> d_grey(ctx, c.w, c.h, 1, c.w + 1);
  std::vector<gpu::Buffer> strips;  // one cost buffer per strip, uploaded once
  {
    gpu::Recorder rec(ctx);
    rec.Upload(d_grey, ConstView(grey));
    for (int s = 0; s < sgm.num_strips(); ++s) {
      const auto packed = PackStrip(cost, layout, sgm.StripBegin(s), sgm.StripRows(s));
      strips.emplace_back(ctx, packed.size());
      rec.UploadBytes(strips.back(), packed.data(), packed.size());
    }
    rec.SubmitAndWait();
  }
  gpu::Recorder rec(ctx);
  if (sgm.has_upward_sweep()) {
    for (int s = sgm.num_strips() - 1; s >= 1; --s) sgm.RecordUpward(rec, s, strips[s], d_grey);
  }
  gpu::Buffer sum(ctx, vk::SumStripBytes(layout, c.w, sgm.strip_rows()));
  std::vector<std::vector<uint16_t>> actual;
  for (int s = 0; s < sgm.num_strips(); ++s) {
    sgm.RecordStrip(rec, s, strips[s], d_grey, sum);
    actual.push_back(
        Download<uint16_t>(rec, sum, vk::SumStripBytes(layout, c.w, sgm.StripRows(s)) / 2));
  }
  rec.SubmitAndWait();
  for (int s = 0; s < sgm.num_strips(); ++s) {
    ASSERT_TRUE(StripNear(expected, actual[s], layout, sgm.StripBegin(s), sgm.StripRows(s),
                          testing::kSgmExact))
        << c.w << "x" << c.h << "x" << c.num_d << " paths " << c.paths << " strip " << s << " of "
        << sgm.num_strips() << " (" << sgm.strip_rows() << " rows) threads " << layout.threads
        << "x" << layout.per_thread << " edge_adaptive " << c.edge_adaptive << " tuning "
        << TuningName(t) << " subgroup ops " << sgm.subgroup_ops();
  }
}

TEST_F(StereoParity, SgmBitExactOverPathsStripsAndThreads) {
  const SgmCase cases[] = {
      {1, 1, 16, 8, 1, 0, false, 8, 96},    {7, 5, 16, 1, 5, 0, true, 8, 96},
      {7, 5, 16, 4, 1, 0, false, 3, 40},    {7, 5, 16, 8, 2, 3, true, 8, 96},
      {17, 9, 32, 8, 4, 1, true, 10, 120},  {17, 9, 20, 8, 3, 0, false, 0, 7},
      {9, 23, 48, 4, 5, 5, true, 8, 200},   {40, 13, 256, 8, 6, 0, true, 8, 96},
      {23, 31, 64, 8, 31, 2, false, 8, 96}, {61, 29, 16, 8, 7, 8, true, 30, 1000},
  };
  for (const SgmCase& c : cases) {
    // Both kernels: subgroup operations (where supported) and the shared-memory exchange.
    for (bool subgroup_ops : {true, false}) {
      RunSgmCase(ctx_, c, {16, 8}, 62, 100 + c.w * 7 + c.paths, subgroup_ops);
      if (HasFatalFailure()) return;
    }
  }
  // Workgroup shapes only change lines per group, never the result; {64, 8} and {32, 16} put
  // several lines (several subgroups) in one group, synchronised by full barriers.
  std::vector<VulkanTuning> tunings(std::begin(kTunings), std::end(kTunings));
  tunings.push_back({64, 8});
  tunings.push_back({32, 16});
  for (const VulkanTuning& t : tunings) {
    for (bool subgroup_ops : {true, false}) {
      RunSgmCase(ctx_, {33, 17, 32, 8, 6, 0, true, 8, 96}, t, 127, 7, subgroup_ops);
      if (HasFatalFailure()) return;
    }
  }
}

TEST_F(StereoParity, SgmBigImageInStrips) {
  RunSgmCase(ctx_, {631, 479, 64, 8, 100, 0, true, 8, 96}, {16, 8}, 62, 5);
}

TEST_F(StereoParity, SgmRejectsOverflowAndOversizedStrips) {
  const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx_, 64);
  EXPECT_THROW(vk::SgmAggregate(ctx_, layout, SgmParams{8, 8, 9000, false}, 127), InvalidArgument);
  vk::SgmAggregate sgm(ctx_, layout, SgmParams{8, 8, 96, false}, 62);
  const int too_wide =
      static_cast<int>(ctx_->info().max_storage_buffer_range / (2 * layout.padded())) + 1;
  EXPECT_THROW(sgm.Prepare(too_wide, 2, 1), InvalidArgument);
  EXPECT_THROW(sgm.MaxStripRows(too_wide, vk::kDefaultSumStripBytes), InvalidArgument);
}

// Layouts up to kMaxNumDisparities = 512: every invocation holds whole words and at most
// kMaxDisparitiesPerThread disparities, whatever threads were asked for; 513 is refused.
TEST_F(StereoParity, DisparityLayoutUpTo512) {
  for (int nd : {16, 256, 272, 320, 512}) {
    for (int threads : {0, 1, 3, 8}) {
      const vk::DisparityLayout l = vk::MakeDisparityLayout(*ctx_, nd, threads);
      EXPECT_GE(l.padded(), nd) << nd << " " << threads;
      EXPECT_EQ(l.per_thread % 4, 0) << nd << " " << threads;
      EXPECT_LE(l.per_thread, vk::kMaxDisparitiesPerThread) << nd << " " << threads;
      EXPECT_LE(l.threads, (nd + 3) / 4) << nd << " " << threads;
    }
  }
  try {
    vk::MakeDisparityLayout(*ctx_, 513);
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("num_disparities=513: must be in [1, 512]"),
              std::string::npos)
        << e.what();
  }
}

// SGM at spans above 256, both kernels: 1024 px lines (more than 32 disparities per invocation
// over a long line), strips of a few rows (the carried state), one requested thread raised to the
// per-invocation limit, and a line of 10 invocations (more than lavapipe's subgroup of 8, not a
// multiple of it).
TEST_F(StereoParity, SgmSpanAbove256) {
  const SgmCase cases[] = {{1024, 2, 320, 1, 2, 0, false, 8, 96},
                           {19, 7, 320, 8, 3, 0, true, 8, 96},
                           {11, 5, 512, 4, 2, 1, false, 8, 200},
                           {23, 5, 80, 4, 2, 10, true, 8, 96}};
  for (const SgmCase& c : cases) {
    for (bool subgroup_ops : {true, false}) {
      RunSgmCase(ctx_, c, {16, 8}, 62, 300 + c.w, subgroup_ops);
      if (HasFatalFailure()) return;
    }
  }
}

// --- stages 4-6: WTA, uniqueness, sub-pixel, right map ---

TEST_F(StereoParity, WtaAndRightMapBitExact) {
  struct Case {
    int w, h, min_d, num_d, uniqueness, max_s;
    bool subpixel;
  };
  // Small max_s makes ties and flat minima common (ties take the smallest d; den clamps to 1).
  const Case cases[] = {{1, 1, 0, 16, 5, 300, true},
                        {7, 5, -3, 16, 0, 4, true},
                        {17, 9, 2, 32, 10, 2000, true},
                        {9, 4, -12, 20, 15, 30, false},
                        {33, 17, -40, 48, 5, 65535, true},
                        {631, 479, -8, 64, 5, 900, true},
                        // spans above 256: winners beyond d = 255 on both maps
                        {41, 5, 9, 320, 0, 900, true},
                        {23, 3, -300, 512, 5, 60, true}};
  for (const Case& c : cases) {
    CostSum sum(c.w, c.h, c.num_d);
    std::mt19937 rng(c.w + c.num_d);
    std::uniform_int_distribution<int> dist(0, c.max_s);
    for (uint16_t& v : sum.data) v = static_cast<uint16_t>(dist(rng));
    Image<int16_t> exp_l(c.w, c.h), exp_r(c.w, c.h);
    ref::WinnerTakeAll(sum, c.min_d, c.uniqueness, c.subpixel, exp_l);
    ref::RightDisparity(sum, c.min_d, c.subpixel, exp_r);
    for (const VulkanTuning& t : kTunings) {
      if (c.w > 100 && t.local_x != 16) continue;
      const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx_, c.num_d);
      vk::WinnerTakeAll wta(ctx_, layout, c.min_d, c.uniqueness, c.subpixel, t);
      const int strip = std::max(1, (c.h + 2) / 3);
      gpu::Buffer d_sum(ctx_, vk::SumStripBytes(layout, c.w, strip));
      auto dl = vk::MakeQ4Image(ctx_, c.w, c.h), dr = vk::MakeQ4Image(ctx_, c.w, c.h);
      Image<int16_t> act_l(c.w, c.h, 1, 0, c.w + 5), act_r(c.w, c.h);
      for (int y0 = 0; y0 < c.h; y0 += strip) {
        const int rows = std::min(strip, c.h - y0);
        const auto packed = PackStrip(sum, layout, y0, rows);
        gpu::Recorder rec(ctx_);
        rec.UploadBytes(d_sum, packed.data(), packed.size() * sizeof(uint16_t));
        wta.Record(rec, d_sum, y0, rows, dl, dr);
        rec.SubmitAndWait();
      }
      gpu::Recorder rec(ctx_);
      rec.Download(dl, act_l.view());
      rec.Download(dr, act_r.view());
      rec.SubmitAndWait();
      ASSERT_TRUE(ImagesEqual<int16_t>(exp_l, act_l))
          << "left " << c.w << "x" << c.h << " d [" << c.min_d << ", +" << c.num_d << ") tuning "
          << TuningName(t);
      ASSERT_TRUE(ImagesEqual<int16_t>(exp_r, act_r))
          << "right " << c.w << "x" << c.h << " d [" << c.min_d << ", +" << c.num_d << ") tuning "
          << TuningName(t);
    }
  }
}

// --- stages 7-8: median and left-right check ---

Image<int16_t> RandomQ4(int w, int h, uint32_t seed, double invalid_share, int lo, int hi,
                        std::ptrdiff_t stride = -1) {
  Image<int16_t> img(w, h, 1, 0, stride);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(lo, hi);
  std::bernoulli_distribution invalid(invalid_share);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x)
      img(x, y) = invalid(rng) ? kInvalidQ4 : static_cast<int16_t>(value(rng));
  }
  return img;
}

TEST_F(StereoParity, MedianAndLeftRightCheckBitExact) {
  struct Size {
    int w, h;
    std::ptrdiff_t stride;
  };
  const Size sizes[] = {{1, 1, -1}, {2, 1, -1}, {7, 5, 9}, {17, 9, -1}, {631, 479, 640}};
  for (const Size& s : sizes) {
    const Image<int16_t> left = RandomQ4(s.w, s.h, 3 + s.w, 0.2, -40, 16 * 6, s.stride);
    const Image<int16_t> right = RandomQ4(s.w, s.h, 4 + s.w, 0.2, -40, 16 * 6);
    Image<int16_t> exp_median(s.w, s.h);
    ref::Median3x3(left, exp_median);
    for (const VulkanTuning& t : kTunings) {
      if (s.w > 100 && t.local_x != 16) continue;
      vk::Median3x3 median(ctx_, t);
      auto d_in = vk::MakeQ4Image(ctx_, s.w, s.h), d_out = vk::MakeQ4Image(ctx_, s.w, s.h);
      auto d_right = vk::MakeQ4Image(ctx_, s.w, s.h);
      Image<int16_t> act_median(s.w, s.h);
      gpu::Recorder rec(ctx_);
      rec.Upload(d_in, ConstView(left));
      median.Record(rec, d_in, d_out);
      rec.Download(d_out, act_median.view());
      rec.Upload(d_right, ConstView(right));
      rec.SubmitAndWait();
      ASSERT_TRUE(ImagesEqual<int16_t>(exp_median, act_median))
          << "median " << s.w << "x" << s.h << " tuning " << TuningName(t);
      for (int max_diff : {0, 1, 3}) {
        Image<int16_t> expected = Image<int16_t>::FromView(left);
        ref::LeftRightCheck(expected, right, max_diff);
        vk::LeftRightCheck lr(ctx_, max_diff, t);
        Image<int16_t> actual(s.w, s.h);
        gpu::Recorder rec2(ctx_);
        lr.Record(rec2, d_in, d_right, d_out);
        rec2.Download(d_out, actual.view());
        rec2.SubmitAndWait();
        ASSERT_TRUE(ImagesEqual<int16_t>(expected, actual))
            << "lr check " << s.w << "x" << s.h << " max_diff " << max_diff << " tuning "
            << TuningName(t);
      }
    }
  }
}

// --- the chain: Vulkan matcher vs the CPU reference matcher ---

struct ChainCase {
  int w, h;
  std::ptrdiff_t stride;
  StereoMatcherOptions options;
  int strip_rows;  // 0: automatic
};

StereoMatcherOptions Options(MatchingCost cost, int min_d, int num_d, int paths) {
  StereoMatcherOptions o;
  o.cost = cost;
  o.min_disparity = min_d;
  o.num_disparities = num_d;
  o.paths = paths;
  return o;
}

// The reference runs once; the Vulkan matcher with c.strip_rows, or with each of extra_strip_rows.
void RunChain(const std::shared_ptr<gpu::Context>& ctx, const ChainCase& c, const VulkanTuning& t,
              const std::vector<int>& extra_strip_rows = {}) {
  const Image<uint8_t> left_c = TexturedImage(c.w, c.h, 31 + c.w);
  const Image<uint8_t> right_c = ShiftedRight(left_c, 4, 32);
  Image<uint8_t> left(c.w, c.h, 1, 0, c.stride), right(c.w, c.h, 1, 0, c.stride);
  for (int y = 0; y < c.h; ++y) {
    std::copy(left_c.row(y), left_c.row(y) + c.w, left.row(y));
    std::copy(right_c.row(y), right_c.row(y) + c.w, right.row(y));
  }
  auto reference = CreateStereoMatcherCpuReference(c.options);
  Image<int16_t> exp_l(c.w, c.h), exp_r(c.w, c.h);
  reference->Compute(left, right, exp_l, exp_r);
  for (int strip_rows :
       extra_strip_rows.empty() ? std::vector<int>{c.strip_rows} : extra_strip_rows) {
    auto matcher = vk::CreateMatcher(c.options, ctx, t, strip_rows);
    Image<int16_t> act_l(c.w, c.h, 1, 0, c.stride), act_r(c.w, c.h);
    matcher->Compute(left, right, act_l, act_r);
    std::ostringstream what;
    what << c.w << "x" << c.h << " " << MatchingCostName(c.options.cost) << " d ["
         << c.options.min_disparity << ", +" << c.options.num_disparities << ") paths "
         << c.options.paths << " strips of " << vk::MatcherStripRows(*matcher) << " rows, tuning "
         << TuningName(t) << ", median " << c.options.median << " lr " << c.options.lr_check;
    ASSERT_TRUE(ImagesEqual<int16_t>(exp_l, act_l)) << "left map, " << what.str();
    ASSERT_TRUE(ImagesEqual<int16_t>(exp_r, act_r)) << "right map, " << what.str();
    // A matcher that matches nothing would pass trivially: demand a dense valid result.
    EXPECT_GT(DisparityDensity(act_l), 0.3) << what.str();
    if (ctx->info().timestamp_period_ns > 0) {
      EXPECT_GT(matcher->last_timing().Get("sgm"), 0.0) << what.str();
    }
  }
}

TEST_F(StereoParity, ChainCensusBitExactWithReference) {
  std::vector<ChainCase> cases;
  cases.push_back({40, 23, -1, Options(MatchingCost::kCensus9x7, -3, 16, 8), 0});
  cases.push_back({40, 23, 44, Options(MatchingCost::kCensus5x5, 0, 16, 1), 5});
  cases.push_back({97, 61, -1, Options(MatchingCost::kCensus7x7, 2, 32, 4), 7});
  ChainCase raw{65, 33, -1, Options(MatchingCost::kCensus9x7, -10, 32, 8), 1};
  raw.options.median = false;
  raw.options.lr_check = false;
  raw.options.speckle_window_size = 0;
  raw.options.p2_edge_adaptive = false;
  raw.options.uniqueness_ratio = 0;
  cases.push_back(raw);
  for (const ChainCase& c : cases) {
    RunChain(ctx_, c, {16, 8});
    if (HasFatalFailure()) return;
  }
  for (const VulkanTuning& t : kTunings) {
    RunChain(ctx_, {50, 19, -1, Options(MatchingCost::kCensus9x7, -2, 16, 8), 4}, t);
    if (HasFatalFailure()) return;
  }
}

TEST_F(StereoParity, ChainCensusBigImageInStrips) {
  // Automatic strips (one strip at this size on lavapipe) and strips of 90 rows.
  RunChain(ctx_, {631, 479, 640, Options(MatchingCost::kCensus9x7, -8, 64, 8), 0}, {16, 8},
           {0, 90});
}

// NCC: the Vulkan chain equals the CPU stages run on the Vulkan NCC cost (everything after the
// cost is bit-exact), and that cost is within kNccCostMaxDiff of the CPU's
// (NccCostWithinTolerance).
TEST_F(StereoParity, ChainNccBitExactGivenTheCost) {
  const int w = 77, h = 41;
  StereoMatcherOptions o = Options(MatchingCost::kNcc, -4, 32, 8);
  o.ncc_window = 5;
  const Image<uint8_t> left = TexturedImage(w, h, 41);
  const Image<uint8_t> right = ShiftedRight(left, 5, 42);

  const vk::DisparityLayout layout = vk::MakeDisparityLayout(*ctx_, o.num_disparities);
  vk::NccCost ncc(ctx_, layout, o.min_disparity, o.ncc_window);
  gpu::DeviceImage<uint8_t> dl(ctx_, w, h), dr(ctx_, w, h);
  gpu::Buffer sl(ctx_, vk::NccCost::StatsBytes(w, h)), sr(ctx_, vk::NccCost::StatsBytes(w, h));
  gpu::Buffer d_cost(ctx_, vk::CostStripBytes(layout, w, h));
  gpu::Recorder rec(ctx_);
  rec.Upload(dl, ConstView(left));
  rec.Upload(dr, ConstView(right));
  ncc.RecordStats(rec, dl, sl);
  ncc.RecordStats(rec, dr, sr);
  ncc.Record(rec, dl, dr, sl, sr, d_cost, 0, h);
  const auto packed = Download<uint8_t>(rec, d_cost, vk::CostStripBytes(layout, w, h));
  rec.SubmitAndWait();
  CostVolume cost(w, h, o.num_disparities);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      std::copy_n(packed.data() + (static_cast<size_t>(y) * w + x) * layout.padded(),
                  o.num_disparities, cost.at(x, y));
    }
  }
  CostSum sum;
  ref::AggregateSgm(cost, left, SgmParams{o.paths, o.p1, o.p2, o.p2_edge_adaptive}, sum);
  Image<int16_t> raw_l(w, h), raw_r(w, h), exp_l(w, h), exp_r(w, h);
  ref::WinnerTakeAll(sum, o.min_disparity, o.uniqueness_ratio, o.subpixel, raw_l);
  ref::RightDisparity(sum, o.min_disparity, o.subpixel, raw_r);
  ref::Median3x3(raw_l, exp_l);
  ref::Median3x3(raw_r, exp_r);
  ref::LeftRightCheck(exp_l, exp_r, o.lr_max_diff_px);
  ref::RemoveSpeckles(exp_l, o.speckle_window_size, o.speckle_range);

  for (int strip_rows : {0, 6}) {
    auto matcher = vk::CreateMatcher(o, ctx_, {}, strip_rows);
    Image<int16_t> act_l(w, h), act_r(w, h);
    matcher->Compute(left, right, act_l, act_r);
    ASSERT_TRUE(ImagesEqual<int16_t>(exp_l, act_l)) << "NCC left map, strips " << strip_rows;
    ASSERT_TRUE(ImagesEqual<int16_t>(exp_r, act_r)) << "NCC right map, strips " << strip_rows;
    EXPECT_GT(DisparityDensity(act_l), 0.3);
  }
}

// The module's harness (parity_harness.h): ref::, fast:: at every SIMD level and vk:: over the
// tuning sweep from one call, the census stage and the chain, on an odd size with padded strides.
TEST_F(StereoParity, HarnessRunsEveryBackendOnOneCase) {
  const int w = 97, h = 41;
  const Image<uint8_t> left_c = TexturedImage(w, h, 3);
  const Image<uint8_t> right_c = ShiftedRight(left_c, 5, 9);
  for (auto [cost, paths] :
       {std::pair{MatchingCost::kCensus9x7, 8}, {MatchingCost::kCensus7x7, 4}}) {
    parity::ParityCase c{std::string(MatchingCostName(cost)), Image<uint8_t>(w, h, 1, 0, w + 7),
                         Image<uint8_t>(w, h, 1, 0, w + 7), Options(cost, -2, 32, paths)};
    for (int y = 0; y < h; ++y) {
      std::copy(left_c.row(y), left_c.row(y) + w, c.left.row(y));
      std::copy(right_c.row(y), right_c.row(y) + w, c.right.row(y));
    }
    c.options.lr_check = true;
    ASSERT_NO_FATAL_FAILURE(parity::RunStereoParity(c, ctx_, kTunings));
  }
}

// Spans above 256 through every backend: a plane at 270 to 288 px (the lander's innermost ring
// at 1024 px needs about 280 px), census 9x7 over [0, 320) with 8 paths through the harness
// (ref::, fast:: at each SIMD level, vk:: at two tunings: a tuning changes only the pixel
// kernels' shapes, swept in HarnessRunsEveryBackendOnOneCase), then over [16, 320) with 4 paths
// in strips of 5 rows against the reference, whose winners beyond d = 255 must exist.
TEST_F(StereoParity, SpanAbove256BitExactOnEveryBackend) {
  const auto scene = scenes::SlantedPlane(352, 24, 270.0, 0.05, 0.02);
  parity::ParityCase c{"span 320", scene.left, scene.right,
                       Options(MatchingCost::kCensus9x7, 0, 320, 8)};
  const VulkanTuning tunings[] = {{16, 8}, {32, 4}};
  ASSERT_NO_FATAL_FAILURE(parity::RunStereoParity(c, ctx_, tunings));

  const StereoMatcherOptions o = Options(MatchingCost::kCensus9x7, 16, 304, 4);
  const int w = scene.left.width(), h = scene.left.height();
  Image<int16_t> exp_l(w, h), exp_r(w, h), act_l(w, h), act_r(w, h);
  CreateStereoMatcherCpuReference(o)->Compute(scene.left, scene.right, exp_l, exp_r);
  auto matcher = vk::CreateMatcher(o, ctx_, {16, 8}, 5);
  matcher->Compute(scene.left, scene.right, act_l, act_r);
  ASSERT_EQ(vk::MatcherStripRows(*matcher), 5);
  ASSERT_TRUE(ImagesEqual<int16_t>(exp_l, act_l)) << "left map, d [16, +304), strips of 5 rows";
  ASSERT_TRUE(ImagesEqual<int16_t>(exp_r, act_r)) << "right map, d [16, +304), strips of 5 rows";
  int above = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) above += exp_l(x, y) != kInvalidQ4 && exp_l(x, y) > 16 * 260;
  EXPECT_GT(above, 500);
}

TEST_F(StereoParity, CreateThroughTheFactoryReportsTheDevice) {
  StereoMatcherOptions o = Options(MatchingCost::kCensus5x5, 0, 16, 4);
  auto matcher = StereoMatcher::Create(o, Backend::kVulkan, ctx_);
  EXPECT_EQ(matcher->backend(), Backend::kVulkan);
  EXPECT_EQ(matcher->device_name(), ctx_->info().name);
  const Image<uint8_t> left = TexturedImage(32, 8, 5);
  const Image<uint8_t> right = ShiftedRight(left, 2, 6);
  Image<int16_t> disparity(32, 8);
  matcher->Compute(left, right, disparity);
  EXPECT_GT(vk::MatcherDeviceBytes(*matcher), 0u);
  if (ctx_->info().timestamp_period_ns > 0) {  // GPU timestamps per stage
    for (const char* stage : {"census", "cost", "sgm", "wta", "median", "lr_check"}) {
      EXPECT_GT(matcher->last_timing().Get(stage), 0.0) << stage;
    }
  }
  Image<int16_t> wrong(31, 8);
  EXPECT_THROW(matcher->Compute(left, right, wrong), InvalidArgument);
}

}  // namespace
}  // namespace terranav::stereo
