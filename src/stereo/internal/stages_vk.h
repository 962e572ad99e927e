// vk:: stages of the stereo pipeline: Vulkan kernels recorded into a gpu::Recorder, each built in
// its constructor (never inside Compute()). See stages.h for the contract.
#pragma once

#include <cstdint>
#include <memory>

#include "gpu/device_image.h"
#include "gpu/kernel.h"
#include "gpu/recorder.h"
#include "terranav/core/backend.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo {

namespace vk {
// Census codes of an 8-bit image on the device. The kernel is built in the constructor.
class CensusTransform {
 public:
  CensusTransform(std::shared_ptr<gpu::Context> ctx, CensusWindow window, const VulkanTuning& tuning = {});
  void Record(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& image,
              const gpu::DeviceImage<uint64_t>& codes) const;

 private:
  std::shared_ptr<gpu::Kernel> kernel_;
  CensusShape shape_;
};
}  // namespace vk

}  // namespace terranav::stereo
