// The dense half of the horizon detector behind one interface, so that the detector chains the
// same steps on either backend: (1) edge counts of the grey image, (2) with a lookup table,
// the column prefix sums of the per-pixel log-likelihood ratio (detect_stages.h contract).
#pragma once

#include <memory>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/horizon/detect.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::horizon {

class DenseStages {
 public:
  virtual ~DenseStages() = default;
  // Keeps (a copy of, or a device copy of) grey for the following ComputePrefix.
  virtual void ComputeEdgeCount(ImageView<const uint8_t> grey, int edge_threshold,
                                ImageView<uint8_t> edge_count, TimingReport& timing) = 0;
  // prefix: W x (H + 1), of the image given to the last ComputeEdgeCount.
  virtual void ComputePrefix(ImageView<const uint8_t> grey, ImageView<const uint8_t> edge_count,
                             const std::vector<float>& table, const SkyTrend& trend,
                             ImageView<float> prefix, TimingReport& timing) = 0;
};

// reference: the ref:: stages (Backend::kCpuReference); else the fast:: ones (Backend::kCpu).
std::unique_ptr<DenseStages> CreateCpuDenseStages(bool reference);
// Throws DeviceUnavailableError / VulkanError. Defined in detect_vk.cc.
std::unique_ptr<DenseStages> CreateVulkanDenseStages(std::shared_ptr<gpu::Context> context,
                                                     const VulkanTuning& tuning);

}  // namespace terranav::horizon
