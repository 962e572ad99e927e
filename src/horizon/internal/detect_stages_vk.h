// vk:: stages of horizon detection: Vulkan kernels recorded into a gpu::Recorder, built in the
// constructor (never inside Detect()). See detect_stages.h for the contract.
#pragma once

#include <cstdint>
#include <memory>

#include "gpu/buffer.h"
#include "gpu/device_image.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "horizon/internal/detect_stages.h"
#include "terranav/core/backend.h"

namespace terranav::horizon::vk {

class DetectStages {
 public:
  DetectStages(std::shared_ptr<gpu::Context> ctx, const VulkanTuning& tuning = {});
  // Stage 1. grey and counts: 8-bit, strides multiples of 4; scratch_a/b: W x H uint.
  void RecordEdgeCount(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& grey,
                       int edge_threshold, const gpu::DeviceImage<uint32_t>& scratch_a,
                       const gpu::DeviceImage<uint32_t>& scratch_b,
                       const gpu::DeviceImage<uint8_t>& counts) const;
  // Stage 2. table: kLlrTableSize floats; row_base: H int32 (SkyTrend::row_base, or 128s).
  void RecordPixelLlr(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& grey,
                      const gpu::DeviceImage<uint8_t>& counts, const gpu::Buffer& table,
                      const gpu::Buffer& row_base, int32_t trend_bx_q16,
                      const gpu::DeviceImage<float>& llr) const;
  // Stage 3. prefix: W x (H + 1).
  void RecordColumnPrefix(gpu::Recorder& rec, const gpu::DeviceImage<float>& llr,
                          const gpu::DeviceImage<float>& prefix) const;

 private:
  std::shared_ptr<gpu::Context> ctx_;
  std::shared_ptr<gpu::Kernel> edges_, box_h_, box_v_, llr_, prefix_;
};

}  // namespace terranav::horizon::vk
