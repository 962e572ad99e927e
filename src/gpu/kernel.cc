// Compute pipelines from the embedded SPIR-V registry, cached per (shader, specialisation).
#include "gpu/kernel.h"

#include <sstream>

#include "gpu/shader_registry.h"

namespace terranav::gpu {

std::shared_ptr<Kernel> Kernel::Get(const std::shared_ptr<Context>& ctx, const std::string& shader,
                                    const KernelSpec& spec) {
  TN_CHECK(ctx != nullptr, InvalidArgument, "Kernel::Get(" << shader << "): null Vulkan context");
  std::ostringstream key;
  key << shader << '|' << spec.local_x << ',' << spec.local_y << ',' << spec.local_z << '|'
      << spec.num_bindings << '|' << spec.push_bytes;
  for (uint32_t c : spec.constants) key << ',' << c;
  Context::Impl& impl = ContextAccess::Of(*ctx);
  std::lock_guard<std::mutex> lock(impl.kernel_mutex);
  auto it = impl.kernels.find(key.str());
  if (it != impl.kernels.end()) {
    if (std::shared_ptr<Kernel> k = it->second.lock()) return k;
  }
  std::shared_ptr<Kernel> k(new Kernel(ctx, shader, spec));
  impl.kernels[key.str()] = k;
  return k;
}

Kernel::Kernel(std::shared_ptr<Context> ctx, std::string name, const KernelSpec& spec)
    : ctx_(std::move(ctx)), name_(std::move(name)), spec_(spec) {
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  impl.CheckUsable();
  const DeviceInfo& info = impl.info;
  TN_CHECK(spec.local_x >= 1 && spec.local_y >= 1 && spec.local_z >= 1, InvalidArgument,
           "Kernel " << name_ << ": workgroup size " << spec.local_x << "x" << spec.local_y << "x"
                     << spec.local_z << " must be >= 1 in each dimension");
  TN_CHECK(spec.local_x <= info.max_workgroup_size[0] &&
               spec.local_y <= info.max_workgroup_size[1] &&
               spec.local_z <= info.max_workgroup_size[2],
           InvalidArgument,
           "Kernel " << name_ << ": workgroup size " << spec.local_x << "x" << spec.local_y << "x"
                     << spec.local_z << " exceeds the device's maxComputeWorkGroupSize "
                     << info.max_workgroup_size[0] << "x" << info.max_workgroup_size[1] << "x"
                     << info.max_workgroup_size[2]);
  const uint64_t invocations = uint64_t(spec.local_x) * spec.local_y * spec.local_z;
  TN_CHECK(invocations <= info.max_workgroup_invocations, InvalidArgument,
           "Kernel " << name_ << ": " << invocations << " invocations per workgroup exceed "
                     << "maxComputeWorkGroupInvocations=" << info.max_workgroup_invocations);
  TN_CHECK(spec.push_bytes <= info.max_push_constants_bytes, InvalidArgument,
           "Kernel " << name_ << ": push constants of " << spec.push_bytes << " bytes exceed "
                     << "maxPushConstantsSize=" << info.max_push_constants_bytes);
  TN_CHECK(spec.shared_bytes <= info.max_shared_memory_bytes, InvalidArgument,
           "Kernel " << name_ << ": " << spec.shared_bytes << " bytes of shared memory exceed "
                     << "maxComputeSharedMemorySize=" << info.max_shared_memory_bytes);
  const std::span<const uint32_t> code = FindShader(name_);

  VkDevice dev = impl.device;
  VkShaderModuleCreateInfo smci{};
  smci.sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO;
  smci.codeSize = code.size() * sizeof(uint32_t);
  smci.pCode = code.data();
  TN_VK_CHECK_CTX(&impl, vkCreateShaderModule(dev, &smci, nullptr, &module_));

  std::vector<VkDescriptorSetLayoutBinding> bindings(spec.num_bindings);
  for (uint32_t i = 0; i < spec.num_bindings; ++i) {
    bindings[i] = {};
    bindings[i].binding = i;
    bindings[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    bindings[i].descriptorCount = 1;
    bindings[i].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  }
  VkDescriptorSetLayoutCreateInfo dslci{};
  dslci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO;
  dslci.bindingCount = spec.num_bindings;
  dslci.pBindings = bindings.data();
  TN_VK_CHECK_CTX(&impl, vkCreateDescriptorSetLayout(dev, &dslci, nullptr, &set_layout_));

  VkPushConstantRange range{};
  range.stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
  range.size = spec.push_bytes;
  VkPipelineLayoutCreateInfo plci{};
  plci.sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO;
  plci.setLayoutCount = 1;
  plci.pSetLayouts = &set_layout_;
  plci.pushConstantRangeCount = spec.push_bytes > 0 ? 1 : 0;
  plci.pPushConstantRanges = spec.push_bytes > 0 ? &range : nullptr;
  TN_VK_CHECK_CTX(&impl, vkCreatePipelineLayout(dev, &plci, nullptr, &layout_));

  std::vector<uint32_t> values = {spec.local_x, spec.local_y, spec.local_z};
  values.insert(values.end(), spec.constants.begin(), spec.constants.end());
  std::vector<VkSpecializationMapEntry> entries(values.size());
  for (uint32_t i = 0; i < values.size(); ++i) entries[i] = {i, i * 4u, 4u};
  VkSpecializationInfo si{};
  si.mapEntryCount = static_cast<uint32_t>(entries.size());
  si.pMapEntries = entries.data();
  si.dataSize = values.size() * sizeof(uint32_t);
  si.pData = values.data();

  VkComputePipelineCreateInfo cpci{};
  cpci.sType = VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO;
  cpci.stage.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO;
  cpci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cpci.stage.module = module_;
  cpci.stage.pName = "main";
  cpci.stage.pSpecializationInfo = &si;
  cpci.layout = layout_;
  TN_VK_CHECK_CTX(
      &impl, vkCreateComputePipelines(dev, impl.pipeline_cache, 1, &cpci, nullptr, &pipeline_));
}

Kernel::~Kernel() {
  VkDevice dev = ContextAccess::Of(*ctx_).device;
  if (pipeline_ != VK_NULL_HANDLE) vkDestroyPipeline(dev, pipeline_, nullptr);
  if (layout_ != VK_NULL_HANDLE) vkDestroyPipelineLayout(dev, layout_, nullptr);
  if (set_layout_ != VK_NULL_HANDLE) vkDestroyDescriptorSetLayout(dev, set_layout_, nullptr);
  if (module_ != VK_NULL_HANDLE) vkDestroyShaderModule(dev, module_, nullptr);
}

void Kernel::GroupsFor(uint32_t nx, uint32_t ny, uint32_t nz, uint32_t groups[3]) const {
  groups[0] = (nx + spec_.local_x - 1) / spec_.local_x;
  groups[1] = (ny + spec_.local_y - 1) / spec_.local_y;
  groups[2] = (nz + spec_.local_z - 1) / spec_.local_z;
  const DeviceInfo& info = ContextAccess::Of(*ctx_).info;
  for (int i = 0; i < 3; ++i) {
    TN_CHECK(groups[i] <= info.max_workgroup_count[i], InvalidArgument,
             "Kernel " << name_ << ": " << groups[i] << " workgroups in dimension " << i
                       << " exceed maxComputeWorkGroupCount=" << info.max_workgroup_count[i]
                       << "; use a 2-D grid or split the work");
  }
}

}  // namespace terranav::gpu
