// The Vulkan stage of vertical-line ray casting beyond its declaration in raycast_stages.h
// (vk::RayCastDem): the batch plan and the knobs the parity tests and the bench turn. One
// invocation per DEM cell (shaders/site/raycast.comp); the pairs' disparity maps in device
// buffers within RayCastOptions::vulkan_budget_bytes. When they all fit, one dispatch per strip
// does both candidate passes of contract steps 2 and 9; otherwise the pairs are streamed in
// batches of consecutive pairs, the first-choice pass over every batch and then the
// second-choice pass over every batch again, with each cell's accumulator (step 9, and its
// first-choice count) carried between batches in a device buffer and extended in pair index
// order, so the result does not depend on the batching. The grid is cast in strips of rows
// under the device's buffer and workgroup limits.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "site/internal/raycast_stages.h"
#include "terranav/core/backend.h"
#include "terranav/core/timing.h"
#include "terranav/site/raycast.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::site::vk {

// Pairs resident together, in index order; pairs whose two cell boxes are empty (neither a
// first-choice candidate for a cell of the grid nor with a line of it in view) are in no batch.
struct PairBatch {
  std::vector<size_t> pairs;
  size_t left_bytes = 0, right_bytes = 0;  // of the batch's left and right maps
};

// Device bytes of one pair's maps (left, and right when it has one).
size_t PairMapBytes(const RayCastPair& pair);

// Greedy batches in pair order: as many pairs as fit budget_bytes (left plus right maps), with
// each of the two map buffers at most max_binding_bytes (maxStorageBufferRange). Throws
// InvalidArgument naming RayCastOptions.vulkan_budget_bytes and the pair that does not fit alone.
std::vector<PairBatch> PlanPairBatches(const std::vector<RayCastPair>& pairs,
                                       const std::vector<PairConstants>& consts,
                                       long long budget_bytes, uint64_t max_binding_bytes);

// vk::RayCastDem with its workgroup shape (never changes results) and, when max_strip_rows > 0,
// strips of at most that many rows (tests use it to exercise several strips on a small grid).
// Stage times added to *timing: "raycast upload" and "raycast wait" (wall), "raycast" (GPU
// timestamps of the dispatches, when the device has them).
terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs,
                            const std::vector<PairConstants>& consts, const CastParams& params,
                            const terrain::DemGrid& grid, long long budget_bytes,
                            const std::shared_ptr<gpu::Context>& context, TimingReport* timing,
                            const VulkanTuning& tuning, int max_strip_rows = 0);

}  // namespace terranav::site::vk
