// Vulkan vertical-line ray casting (shaders/site/raycast.comp): the pairs' disparity maps in
// device buffers, in batches of consecutive pairs within RayCastOptions::vulkan_budget_bytes (the
// two candidate passes of contract steps 2 and 9 in one dispatch when every pair is resident, one
// after the other over the batches otherwise); the grid in strips of rows under the device's
// buffer and workgroup limits. Held against the CPU reference by
// tests/site/raycast_parity_test.cc (kRayCastVulkan* in tests/testing/tolerances.h).
#include "site/internal/raycast_vk.h"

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
#include "site/internal/raycast_stages.h"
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

abi::RayCastPairGpu PairRecord(const PairConstants& pc, int index, uint32_t left_offset,
                               uint32_t right_offset) {
  abi::RayCastPairGpu g{};
  float* r[9] = {&g.r0, &g.r1, &g.r2, &g.r3, &g.r4, &g.r5, &g.r6, &g.r7, &g.r8};
  for (int k = 0; k < 9; ++k) *r[k] = pc.r[k];
  g.t0 = pc.t[0];
  g.t1 = pc.t[1];
  g.t2 = pc.t[2];
  g.f_px = pc.f_px;
  g.cx_px = pc.cx_px;
  g.cy_px = pc.cy_px;
  g.fb_px_m = pc.fb_px_m;
  g.dcx_px = pc.dcx_px;
  g.cam_z_m = pc.cam_z_m;
  g.width = pc.width;
  g.height = pc.height;
  g.has_right = pc.has_right;
  g.col0 = pc.col0;
  g.col1 = pc.col1;
  g.row0 = pc.row0;
  g.row1 = pc.row1;
  g.fcol0 = pc.fcol0;
  g.fcol1 = pc.fcol1;
  g.frow0 = pc.frow0;
  g.frow1 = pc.frow1;
  g.left_offset = left_offset;
  g.right_offset = right_offset;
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
                                       const std::vector<PairConstants>& consts,
                                       long long budget_bytes, uint64_t max_binding_bytes) {
  std::vector<PairBatch> batches;
  const uint64_t budget = budget_bytes > 0 ? static_cast<uint64_t>(budget_bytes) : 0;
  // Float offsets into a map buffer are 32-bit in the shader.
  const uint64_t binding =
      std::min<uint64_t>(max_binding_bytes, uint64_t(std::numeric_limits<uint32_t>::max()));
  PairBatch cur;
  for (size_t i = 0; i < pairs.size(); ++i) {
    const PairConstants& pc = consts[i];
    const bool first = pc.col0 < pc.col1 && pc.row0 < pc.row1;
    const bool line = pc.fcol0 < pc.fcol1 && pc.frow0 < pc.frow1;
    if (!first && !line) continue;  // neither candidate for a cell of the grid nor in its view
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
    if (!cur.pairs.empty() && !fits) {
      batches.push_back(std::move(cur));
      cur = PairBatch{};
    }
    cur.pairs.push_back(i);
    cur.left_bytes += map;
    cur.right_bytes += right;
  }
  if (!cur.pairs.empty()) batches.push_back(std::move(cur));
  return batches;
}

terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs,
                            const std::vector<PairConstants>& consts, const CastParams& params,
                            const terrain::DemGrid& grid, long long budget_bytes,
                            std::shared_ptr<gpu::Context> context, TimingReport* timing) {
  return RayCastDem(pairs, consts, params, grid, budget_bytes, context, timing, VulkanTuning{}, 0);
}

terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs,
                            const std::vector<PairConstants>& consts, const CastParams& params,
                            const terrain::DemGrid& grid, long long budget_bytes,
                            const std::shared_ptr<gpu::Context>& context, TimingReport* timing,
                            const VulkanTuning& tuning, int max_strip_rows) {
  TN_CHECK(context != nullptr, DeviceUnavailableError,
           "RayCastDem: Vulkan requested without a device");
  TN_CHECK(
      consts.size() == pairs.size(), InvalidArgument,
      "vk::RayCastDem: " << consts.size() << " pair constants for " << pairs.size() << " pairs");
  const gpu::DeviceInfo& info = context->info();
  const int w = grid.width, h = grid.height;
  terrain::SiteDem dem = UnseenDem(grid);
  const std::vector<PairBatch> batches =
      PlanPairBatches(pairs, consts, budget_bytes, info.max_storage_buffer_range);
  if (batches.empty()) return dem;
  size_t max_left = 0, max_right = 0, max_pairs = 0;
  for (const PairBatch& b : batches) {
    max_left = std::max(max_left, b.left_bytes);
    max_right = std::max(max_right, b.right_bytes);
    max_pairs = std::max(max_pairs, b.pairs.size());
  }

  gpu::KernelSpec spec;
  spec.local_x = tuning.local_x;
  spec.local_y = tuning.local_y;
  spec.num_bindings = 6;
  spec.push_bytes = sizeof(abi::RayCastPush);
  const std::shared_ptr<gpu::Kernel> kernel = gpu::Kernel::Get(context, "site/raycast.comp", spec);

  // Strips: the accumulators (24 B per cell) and the bands (16 B per cell) of a strip each stay
  // under maxStorageBufferRange, and its rows under the workgroup-count limit.
  const uint64_t range = info.max_storage_buffer_range;
  const uint64_t row_bytes = static_cast<uint64_t>(w) * sizeof(abi::RayCastAccumGpu);
  TN_CHECK(row_bytes <= range && static_cast<uint64_t>(w) + h <= range / sizeof(float),
           InvalidArgument,
           "grid.width=" << w << ": one row of accumulators (" << row_bytes
                         << " bytes) exceeds the device's maxStorageBufferRange=" << range);
  uint64_t rows = std::min<uint64_t>(static_cast<uint64_t>(h), range / row_bytes);
  rows =
      std::min<uint64_t>(rows, static_cast<uint64_t>(info.max_workgroup_count[1]) * spec.local_y);
  if (max_strip_rows > 0) rows = std::min<uint64_t>(rows, static_cast<uint64_t>(max_strip_rows));
  const int strip_rows = static_cast<int>(rows);
  const bool multi = batches.size() > 1;
  std::vector<Strip> strips;
  for (int r0 = 0; r0 < h; r0 += strip_rows) {
    Strip s;
    s.row0 = r0;
    s.rows = std::min(strip_rows, h - r0);
    const size_t cells = static_cast<size_t>(s.rows) * w;
    s.accum = gpu::Buffer(
        context, multi ? cells * sizeof(abi::RayCastAccumGpu) : sizeof(abi::RayCastAccumGpu));
    s.dem = gpu::Buffer(context, 4 * cells * sizeof(float));
    strips.push_back(std::move(s));
  }
  // Step 0's cell centres, rounded from double as the reference rounds them.
  std::vector<float> coords(static_cast<size_t>(w) + h);
  for (int c = 0; c < w; ++c) coords[static_cast<size_t>(c)] = static_cast<float>(grid.X(c));
  for (int r = 0; r < h; ++r) coords[static_cast<size_t>(w) + r] = static_cast<float>(grid.Y(r));
  gpu::Buffer d_coords(context, coords.size() * sizeof(float));
  gpu::Buffer d_pairs(context, max_pairs * sizeof(abi::RayCastPairGpu));
  gpu::Buffer d_left(context, max_left);
  gpu::Buffer d_right(context, std::max<size_t>(max_right, sizeof(float)));
  std::vector<std::vector<float>> bands(strips.size());

  abi::RayCastPush push{};
  push.grid_width = static_cast<uint32_t>(w);
  push.grid_height = static_cast<uint32_t>(h);
  push.min_depth_m = kMinDepthM;
  push.min_sigma_m = kMinSigmaM;
  push.ref_z_m = params.ref_z_m;
  push.z_min_m = params.z_min_m;
  push.z_max_m = params.z_max_m;
  push.step_px = params.step_px;
  push.sigma_px = params.sigma_px;
  push.max_jump_px = params.max_jump_px;
  push.max_lr_diff_px = params.max_lr_diff_px;
  push.border_px = params.border_px;
  push.second_choice = static_cast<uint32_t>(params.second_choice);

  TimingReport local;
  // Contract steps 2 and 9: with every pair resident one pass does both choices (pass 3);
  // streamed, the first-choice pass runs over every batch, then the second-choice pass again.
  struct Step {
    size_t batch;
    uint32_t pass;
  };
  std::vector<Step> steps;
  if (batches.size() == 1) {
    steps.push_back({0, 3u});
  } else {
    for (uint32_t pass : {1u, 2u})
      for (size_t b = 0; b < batches.size(); ++b) steps.push_back({b, pass});
  }
  for (size_t st_index = 0; st_index < steps.size(); ++st_index) {
    const size_t b = steps[st_index].batch;
    const PairBatch& batch = batches[b];
    // One recording per batch, waited on before the next reuses the map buffers.
    gpu::Recorder rec(context);
    {
      ScopedStageTimer t(local, "raycast upload");
      if (st_index == 0) rec.UploadBytes(d_coords, coords.data(), coords.size() * sizeof(float));
      std::vector<abi::RayCastPairGpu> records;
      size_t left = 0, right = 0;
      for (size_t i : batch.pairs) {
        const RayCastPair& pr = pairs[i];
        records.push_back(PairRecord(consts[i], static_cast<int>(i), static_cast<uint32_t>(left),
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
    push.num_pairs = static_cast<uint32_t>(batch.pairs.size());
    push.pass = steps[st_index].pass;
    push.first_batch = st_index == 0 ? 1u : 0u;
    push.last_batch = st_index + 1 == steps.size() ? 1u : 0u;
    {
      auto scope = rec.Time("raycast");
      for (Strip& s : strips) {
        push.row0 = static_cast<uint32_t>(s.row0);
        push.strip_rows = static_cast<uint32_t>(s.rows);
        uint32_t groups[3];
        kernel->GroupsFor(push.grid_width, push.strip_rows, 1, groups);
        rec.Dispatch(*kernel, {d_pairs, d_coords, d_left, d_right}, {s.accum, s.dem},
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
      ScopedStageTimer t(local, "raycast wait");
      rec.SubmitAndWait();
    }
    for (const StageTiming& t : rec.timing().stages()) local.Add(t.stage, t.ms);
  }
  for (size_t k = 0; k < strips.size(); ++k) {
    const size_t plane = static_cast<size_t>(strips[k].rows) * w;
    const size_t row_size = static_cast<size_t>(w) * sizeof(float);
    for (int r = 0; r < strips[k].rows; ++r) {
      const size_t o = static_cast<size_t>(r) * w;
      const int row = strips[k].row0 + r;
      std::memcpy(dem.height_m.row(row), bands[k].data() + o, row_size);
      std::memcpy(dem.sigma_m.row(row), bands[k].data() + plane + o, row_size);
      std::memcpy(dem.count.row(row), bands[k].data() + 2 * plane + o, row_size);
      std::memcpy(dem.pair.row(row), bands[k].data() + 3 * plane + o, row_size);
    }
  }
  if (timing)
    for (const StageTiming& st : local.stages()) timing->Add(st.stage, st.ms);
  return dem;
}

}  // namespace terranav::site::vk
