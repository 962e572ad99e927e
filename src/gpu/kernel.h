// Kernel: a compute pipeline for one SPIR-V blob and one specialisation. Bindings 0..n-1 are
// storage buffers (set 0); one push-constant range. Spec constants 0-2 are the workgroup size;
// further spec constants (ids 3, 4, ...) are uint32 values from KernelSpec::constants. Created
// once per (shader, spec) and cached in the Context; limits are checked at creation.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "gpu/vk_common.h"

namespace terranav::gpu {

struct KernelSpec {
  uint32_t local_x = 16, local_y = 8, local_z = 1;
  std::vector<uint32_t> constants;  // spec constant ids 3, 4, ...
  uint32_t num_bindings = 1;        // storage buffers at bindings 0..num_bindings-1
  uint32_t push_bytes = 0;          // size of the push-constant struct (abi.h), <= 128
  uint32_t shared_bytes = 0;        // shared memory the shader declares for this spec (checked)
};

class Kernel {
 public:
  // Throws InvalidArgument when the spec exceeds the device's limits (naming both numbers).
  static std::shared_ptr<Kernel> Get(const std::shared_ptr<Context>& ctx, const std::string& shader,
                                     const KernelSpec& spec);
  ~Kernel();
  Kernel(const Kernel&) = delete;
  Kernel& operator=(const Kernel&) = delete;

  const std::string& name() const { return name_; }
  const KernelSpec& spec() const { return spec_; }
  VkPipeline pipeline() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  // Workgroup counts covering (nx, ny, nz) invocations with this kernel's local size.
  void GroupsFor(uint32_t nx, uint32_t ny, uint32_t nz, uint32_t groups[3]) const;

 private:
  Kernel(std::shared_ptr<Context> ctx, std::string name, const KernelSpec& spec);
  std::shared_ptr<Context> ctx_;
  std::string name_;
  KernelSpec spec_;
  VkShaderModule module_ = VK_NULL_HANDLE;
  VkDescriptorSetLayout set_layout_ = VK_NULL_HANDLE;
  VkPipelineLayout layout_ = VK_NULL_HANDLE;
  VkPipeline pipeline_ = VK_NULL_HANDLE;
};

}  // namespace terranav::gpu
