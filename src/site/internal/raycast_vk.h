// The Vulkan implementation of vertical-line ray casting (shaders/site/raycast.comp): one
// invocation per DEM cell; the pairs' disparity maps in device buffers within
// RayCastOptions::vulkan_budget_bytes, streamed in batches of consecutive pairs when they do not
// all fit, with each cell's inverse-variance sums carried between batches in a device buffer and
// combined in pair order, so the result does not depend on the batching. Stage contract:
// src/site/internal/raycast_stages.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/timing.h"
#include "terranav/site/raycast.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::site::vk {

// Consecutive pairs [begin, end) whose maps are resident together.
struct PairBatch {
  size_t begin = 0, end = 0;
  size_t left_bytes = 0, right_bytes = 0;  // of the batch's left and right maps
};

// Device bytes of one pair's maps (left, and right when it has one).
size_t PairMapBytes(const RayCastPair& pair);

// Greedy batches in pair order: as many pairs as fit budget_bytes (left plus right maps), with
// each of the two map buffers at most max_binding_bytes (maxStorageBufferRange). Throws
// InvalidArgument naming RayCastOptions.vulkan_budget_bytes and the pair that does not fit alone.
std::vector<PairBatch> PlanPairBatches(const std::vector<RayCastPair>& pairs,
                                       long long budget_bytes, uint64_t max_binding_bytes);

// The DEM of `pairs` on `grid` on the context's device. Expects validated options, pairs and
// grid (site::RayCastDem checks them). Stage times (GPU timestamps: "raycast"; wall: "upload",
// "gpu_wall") are added to *timing when given. max_strip_rows > 0 caps the rows of a grid strip
// below what the device's limits allow (tests use it to exercise several strips on a small grid).
terrain::SiteDem RayCastDem(const std::shared_ptr<gpu::Context>& context,
                            const std::vector<RayCastPair>& pairs, const terrain::DemGrid& grid,
                            const RayCastOptions& options, const VulkanTuning& tuning = {},
                            TimingReport* timing = nullptr, int max_strip_rows = 0);

}  // namespace terranav::site::vk
