// Vulkan census transform (shaders/stereo/census.comp), bit-exact with census_cpu.cc.
#include "abi.h"
#include "stereo/internal/stages.h"

namespace terranav::stereo::vk {

CensusTransform::CensusTransform(std::shared_ptr<gpu::Context> ctx, CensusWindow window,
                                 const VulkanTuning& tuning)
    : shape_(GetCensusShape(window)) {
  gpu::KernelSpec spec;
  spec.local_x = tuning.local_x;
  spec.local_y = tuning.local_y;
  spec.num_bindings = 2;
  spec.push_bytes = sizeof(abi::CensusPush);
  kernel_ = gpu::Kernel::Get(ctx, "stereo/census.comp", spec);
}

void CensusTransform::Record(gpu::Recorder& rec, const gpu::DeviceImage<uint8_t>& image,
                             const gpu::DeviceImage<uint64_t>& codes) const {
  TN_CHECK(image.width() == codes.width() && image.height() == codes.height(), InvalidArgument,
           "vk::CensusTransform: image " << image.width() << "x" << image.height() << " and codes "
                                         << codes.width() << "x" << codes.height() << " differ");
  abi::CensusPush push{};
  push.width = static_cast<uint32_t>(image.width());
  push.height = static_cast<uint32_t>(image.height());
  push.in_stride_bytes = static_cast<uint32_t>(image.stride());
  push.out_stride = static_cast<uint32_t>(codes.stride());
  push.window_w = static_cast<uint32_t>(shape_.width);
  push.window_h = static_cast<uint32_t>(shape_.height);
  gpu::Groups g;
  uint32_t groups[3];
  kernel_->GroupsFor(push.width, push.height, 1, groups);
  g.x = groups[0];
  g.y = groups[1];
  rec.Dispatch(*kernel_, {image}, {codes}, g, push);
}

}  // namespace terranav::stereo::vk
