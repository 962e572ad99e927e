// Vulkan vertical-line ray casting (shaders/site/raycast.comp): the pairs' disparity maps in
// device buffers, in batches of consecutive pairs within RayCastOptions::vulkan_budget_bytes; the
// grid in strips of rows under the device's buffer and workgroup limits. Held against the CPU
// reference by tests/site/raycast_parity_test.cc (kRayCastParity* in tests/testing/tolerances.h).
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "abi.h"
#include "gpu/buffer.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "site/internal/raycast_vk.h"
#include "terranav/core/error.h"
#include "terranav/gpu/context.h"

namespace terranav::site::vk {
namespace {

// One strip of grid rows with its own accumulator and band buffers.
struct Strip {
  int row0 = 0, rows = 0;
  gpu::Buffer accum;  // RayCastAccumGpu per cell (only with more than one batch)
  gpu::Buffer dem;    // four planes of rows * width floats
};

abi::RayCastPairGpu PairRecord(const RayCastPair& pair, int index, uint32_t left_offset,
                               uint32_t right_offset) {
  // The rectified left camera's point of a site point: rect_left_from_site * P.
  const Rigid3d rect_from_site = pair.site_from_rect_left.Inverse();
  const Eigen::Matrix3d r = rect_from_site.RotationMatrix();
  const Eigen::Vector3d t = rect_from_site.translation();
  const stereo::RectifiedRig& rig = pair.rig;
  abi::RayCastPairGpu g{};
  g.r00 = static_cast<float>(r(0, 0));
  g.r01 = static_cast<float>(r(0, 1));
  g.r02 = static_cast<float>(r(0, 2));
  g.t0 = static_cast<float>(t.x());
  g.r10 = static_cast<float>(r(1, 0));
  g.r11 = static_cast<float>(r(1, 1));
  g.r12 = static_cast<float>(r(1, 2));
  g.t1 = static_cast<float>(t.y());
  g.r20 = static_cast<float>(r(2, 0));
  g.r21 = static_cast<float>(r(2, 1));
  g.r22 = static_cast<float>(r(2, 2));
  g.t2 = static_cast<float>(t.z());
  g.f_px = static_cast<float>(rig.f_px);
  g.cx_left_px = static_cast<float>(rig.cx_left_px);
  g.cx_right_px = static_cast<float>(rig.cx_right_px);
  g.cy_px = static_cast<float>(rig.cy_px);
  g.fb_px_m = static_cast<float>(rig.f_px * rig.baseline_m);
  g.d_offset_px = static_cast<float>(rig.cx_left_px - rig.cx_right_px);
  g.width = rig.width;
  g.height = rig.height;
  g.left_offset = left_offset;
  g.right_offset = right_offset;
  g.has_right = pair.disparity_right_px.empty() ? 0u : 1u;
  g.index = index;
  return g;
}

// Host rows -> device floats at `offset` (packs a padded stride).
void UploadMap(gpu::Recorder& rec, const gpu::Buffer& dst, size_t offset_floats,
               const Image<float>& map) {
  const ImageView<const float> v = map.view();
  if (v.contiguous()) {
    rec.UploadBytes(dst, v.data(), static_cast<size_t>(v.width()) * v.height() * sizeof(float),
                    offset_floats * sizeof(float));
    return;
  }
  std::vector<float> packed(static_cast<size_t>(v.width()) * v.height());
  for (int y = 0; y < v.height(); ++y)
    std::memcpy(packed.data() + static_cast<size_t>(y) * v.width(), v.row(y),
                static_cast<size_t>(v.width()) * sizeof(float));
  rec.UploadBytes(dst, packed.data(), packed.size() * sizeof(float), offset_floats * sizeof(float));
}

}  // namespace

size_t PairMapBytes(const RayCastPair& pair) {
  const size_t map = static_cast<size_t>(pair.rig.width) * pair.rig.height * sizeof(float);
  return pair.disparity_right_px.empty() ? map : 2 * map;
}

std::vector<PairBatch> PlanPairBatches(const std::vector<RayCastPair>& pairs,
                                       long long budget_bytes, uint64_t max_binding_bytes) {
  std::vector<PairBatch> batches;
  const uint64_t budget = budget_bytes > 0 ? static_cast<uint64_t>(budget_bytes) : 0;
  // Float offsets into a map buffer are 32-bit in the shader.
  const uint64_t binding =
      std::min<uint64_t>(max_binding_bytes, uint64_t(std::numeric_limits<uint32_t>::max()));
  PairBatch cur;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const RayCastPair& pr = pairs[i];
    const size_t map = static_cast<size_t>(pr.rig.width) * pr.rig.height * sizeof(float);
    const size_t right = pr.disparity_right_px.empty() ? 0 : map;
    TN_CHECK(map + right <= budget && map <= binding, InvalidArgument,
             "RayCastOptions.vulkan_budget_bytes="
                 << budget_bytes << ": pair " << i << " (ring " << pr.ring << ", segment "
                 << pr.segment << ") needs " << map + right << " bytes of disparity maps"
                 << (map > binding ? ", one map more than the device's storage-buffer range of " +
                                         std::to_string(binding) + " bytes"
                                   : std::string()));
    const bool fits = cur.left_bytes + cur.right_bytes + map + right <= budget &&
                      cur.left_bytes + map <= binding && cur.right_bytes + right <= binding;
    if (cur.end > cur.begin && !fits) {
      batches.push_back(cur);
      cur = PairBatch{i, i, 0, 0};
    }
    cur.end = i + 1;
    cur.left_bytes += map;
    cur.right_bytes += right;
  }
  if (cur.end > cur.begin) batches.push_back(cur);
  return batches;
}

terrain::SiteDem RayCastDem(const std::shared_ptr<gpu::Context>& context,
                            const std::vector<RayCastPair>& pairs, const terrain::DemGrid& grid,
                            const RayCastOptions& options, const VulkanTuning& tuning,
                            TimingReport* timing, int max_strip_rows) {
  TN_CHECK(context != nullptr, DeviceUnavailableError,
           "RayCastDem: Vulkan requested without a device");
  const gpu::DeviceInfo& info = context->info();
  const int w = grid.width, h = grid.height;
  terrain::SiteDem dem;
  dem.grid = grid;
  dem.height_m = Image<float>(w, h, 1, std::numeric_limits<float>::quiet_NaN());
  dem.sigma_m = Image<float>(w, h, 1, std::numeric_limits<float>::quiet_NaN());
  dem.count = Image<float>(w, h, 1, 0.f);
  dem.pair = Image<float>(w, h, 1, -1.f);
  if (pairs.empty()) return dem;

  const std::vector<PairBatch> batches =
      PlanPairBatches(pairs, options.vulkan_budget_bytes, info.max_storage_buffer_range);
  size_t max_left = 0, max_right = 0, max_pairs = 0;
  for (const PairBatch& b : batches) {
    max_left = std::max(max_left, b.left_bytes);
    max_right = std::max(max_right, b.right_bytes);
    max_pairs = std::max(max_pairs, b.end - b.begin);
  }

  gpu::KernelSpec spec;
  spec.local_x = tuning.local_x;
  spec.local_y = tuning.local_y;
  spec.num_bindings = 5;
  spec.push_bytes = sizeof(abi::RayCastPush);
  const std::shared_ptr<gpu::Kernel> kernel =
      gpu::Kernel::Get(context, "site/raycast.comp", spec);

  // Strips: the accumulators (20 B per cell) and the bands (16 B per cell) of a strip each stay
  // under maxStorageBufferRange, and its rows under the workgroup-count limit.
  const uint64_t range = info.max_storage_buffer_range;
  const uint64_t row_bytes = static_cast<uint64_t>(w) * sizeof(abi::RayCastAccumGpu);
  const uint64_t rows_by_range = range / row_bytes;
  const uint64_t rows_by_groups = static_cast<uint64_t>(info.max_workgroup_count[1]) * tuning.local_y;
  uint64_t rows = std::min<uint64_t>(static_cast<uint64_t>(h), std::min(rows_by_range, rows_by_groups));
  if (max_strip_rows > 0) rows = std::min<uint64_t>(rows, static_cast<uint64_t>(max_strip_rows));
  const int strip_rows = static_cast<int>(rows);
  TN_CHECK(strip_rows >= 1, InvalidArgument,
           "RayCastDem: grid.width=" << w << ": one row of accumulators (" << row_bytes
                                     << " bytes) exceeds maxStorageBufferRange=" << range);
  const bool multi = batches.size() > 1;
  std::vector<Strip> strips;
  for (int r0 = 0; r0 < h; r0 += strip_rows) {
    Strip s;
    s.row0 = r0;
    s.rows = std::min(strip_rows, h - r0);
    const size_t cells = static_cast<size_t>(s.rows) * w;
    s.accum = gpu::Buffer(context, multi ? cells * sizeof(abi::RayCastAccumGpu)
                                         : sizeof(abi::RayCastAccumGpu));
    s.dem = gpu::Buffer(context, 4 * cells * sizeof(float));
    strips.push_back(std::move(s));
  }
  gpu::Buffer d_pairs(context, max_pairs * sizeof(abi::RayCastPairGpu));
  gpu::Buffer d_left(context, max_left);
  gpu::Buffer d_right(context, std::max<size_t>(max_right, sizeof(float)));
  std::vector<std::vector<float>> bands(strips.size());

  abi::RayCastPush push{};
  push.grid_width = static_cast<uint32_t>(w);
  push.x0_m = static_cast<float>(grid.x0_m);
  push.y0_m = static_cast<float>(grid.y0_m);
  push.posting_m = static_cast<float>(grid.posting_m);
  push.reference_height_m = static_cast<float>(options.reference_height_m);
  push.height_min_m = static_cast<float>(options.height_min_m);
  push.height_max_m = static_cast<float>(options.height_max_m);
  push.step_px = static_cast<float>(options.step_px);
  push.disparity_sigma_px = static_cast<float>(options.disparity_sigma_px);
  push.max_jump_px = static_cast<float>(options.max_jump_px);
  push.max_lr_diff_px = static_cast<float>(options.max_lr_diff_px);
  push.border_px = static_cast<float>(options.border_px);

  TimingReport local;
  for (size_t b = 0; b < batches.size(); ++b) {
    const PairBatch& batch = batches[b];
    gpu::Recorder rec(context);
    {
      ScopedStageTimer t(local, "upload");
      std::vector<abi::RayCastPairGpu> records;
      size_t left = 0, right = 0;
      for (size_t i = batch.begin; i < batch.end; ++i) {
        const RayCastPair& pr = pairs[i];
        records.push_back(PairRecord(pr, static_cast<int>(i), static_cast<uint32_t>(left),
                                     static_cast<uint32_t>(right)));
        UploadMap(rec, d_left, left, pr.disparity_left_px);
        left += static_cast<size_t>(pr.rig.width) * pr.rig.height;
        if (!pr.disparity_right_px.empty()) {
          UploadMap(rec, d_right, right, pr.disparity_right_px);
          right += static_cast<size_t>(pr.rig.width) * pr.rig.height;
        }
      }
      rec.UploadBytes(d_pairs, records.data(), records.size() * sizeof(abi::RayCastPairGpu));
    }
    push.num_pairs = static_cast<uint32_t>(batch.end - batch.begin);
    push.first_batch = b == 0 ? 1u : 0u;
    push.last_batch = b + 1 == batches.size() ? 1u : 0u;
    {
      auto scope = rec.Time("raycast");
      for (Strip& s : strips) {
        push.row0 = static_cast<uint32_t>(s.row0);
        push.strip_rows = static_cast<uint32_t>(s.rows);
        uint32_t groups[3];
        kernel->GroupsFor(push.grid_width, push.strip_rows, 1, groups);
        rec.Dispatch(*kernel, {d_pairs, d_left, d_right}, {s.accum, s.dem},
                     gpu::Groups{groups[0], groups[1], 1}, push);
      }
    }
    if (push.last_batch) {
      for (size_t k = 0; k < strips.size(); ++k) {
        bands[k].resize(4 * static_cast<size_t>(strips[k].rows) * w);
        rec.DownloadBytes(strips[k].dem, bands[k].data(), bands[k].size() * sizeof(float));
      }
    }
    {
      ScopedStageTimer t(local, "gpu_wall");
      rec.SubmitAndWait();
    }
    for (const StageTiming& st : rec.timing().stages()) local.Add(st.stage, st.ms);
  }
  for (size_t k = 0; k < strips.size(); ++k) {
    const size_t plane = static_cast<size_t>(strips[k].rows) * w;
    for (int r = 0; r < strips[k].rows; ++r) {
      const size_t o = static_cast<size_t>(r) * w;
      const int row = strips[k].row0 + r;
      std::memcpy(dem.height_m.view().row(row), bands[k].data() + o, w * sizeof(float));
      std::memcpy(dem.sigma_m.view().row(row), bands[k].data() + plane + o, w * sizeof(float));
      std::memcpy(dem.count.view().row(row), bands[k].data() + 2 * plane + o, w * sizeof(float));
      std::memcpy(dem.pair.view().row(row), bands[k].data() + 3 * plane + o, w * sizeof(float));
    }
  }
  if (timing)
    for (const StageTiming& st : local.stages()) timing->Add(st.stage, st.ms);
  return dem;
}

}  // namespace terranav::site::vk
