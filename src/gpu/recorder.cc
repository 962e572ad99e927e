// Command recording with barriers derived from declared reads and writes.
#include "gpu/recorder.h"

#include <algorithm>

namespace terranav::gpu {

namespace {
constexpr uint32_t kSetsPerPool = 64;
constexpr uint32_t kBuffersPerPool = 64 * 8;
constexpr uint64_t kWaitTimeoutNs = 600ull * 1000 * 1000 * 1000;  // lavapipe runs big jobs slowly
}  // namespace

Recorder::Recorder(std::shared_ptr<Context> ctx) : ctx_(std::move(ctx)) {
  TN_CHECK(ctx_ != nullptr, InvalidArgument, "Recorder: null Vulkan context");
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  impl.CheckUsable();
  VkCommandPoolCreateInfo pci{};
  pci.sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO;
  pci.flags = VK_COMMAND_POOL_CREATE_TRANSIENT_BIT;
  pci.queueFamilyIndex = impl.queue_family;
  TN_VK_CHECK_CTX(&impl, vkCreateCommandPool(impl.device, &pci, nullptr, &pool_));
  VkCommandBufferAllocateInfo ai{};
  ai.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO;
  ai.commandPool = pool_;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  TN_VK_CHECK_CTX(&impl, vkAllocateCommandBuffers(impl.device, &ai, &cmd_));
  VkFenceCreateInfo fci{};
  fci.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO;
  TN_VK_CHECK_CTX(&impl, vkCreateFence(impl.device, &fci, nullptr, &fence_));
  timer_ = std::make_unique<QueryTimer>(impl, cmd_);
}

Recorder::~Recorder() {
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  if (submitted_) vkWaitForFences(impl.device, 1, &fence_, VK_TRUE, kWaitTimeoutNs);
  timer_.reset();
  staging_.clear();
  for (VkDescriptorPool p : descriptor_pools_) vkDestroyDescriptorPool(impl.device, p, nullptr);
  if (fence_ != VK_NULL_HANDLE) vkDestroyFence(impl.device, fence_, nullptr);
  if (pool_ != VK_NULL_HANDLE) vkDestroyCommandPool(impl.device, pool_, nullptr);
}

void Recorder::Begin() {
  if (recording_) return;
  TN_CHECK(!submitted_, InvalidArgument,
           "Recorder: Wait() for the submitted work before recording more");
  ContextAccess::Of(*ctx_).CheckUsable();
  VkCommandBufferBeginInfo bi{};
  bi.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO;
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  TN_VK_CHECK_CTX(&ContextAccess::Of(*ctx_), vkBeginCommandBuffer(cmd_, &bi));
  timer_->Reset(cmd_);
  recording_ = true;
}

void Recorder::Hazard(const std::vector<std::pair<const Buffer*, Access>>& uses) {
  auto contains = [](const std::vector<const Buffer*>& v, const Buffer* b) {
    return std::find(v.begin(), v.end(), b) != v.end();
  };
  bool barrier = false;
  for (const auto& [buf, access] : uses) {
    if (contains(written_, buf)) barrier = true;                           // RAW, WAW
    if (access == Access::kWrite && contains(read_, buf)) barrier = true;  // WAR
  }
  if (barrier) {
    VkMemoryBarrier mb{};
    mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT |
                       VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    const VkPipelineStageFlags stages =
        VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    vkCmdPipelineBarrier(cmd_, stages, stages, 0, 1, &mb, 0, nullptr, 0, nullptr);
    written_.clear();
    read_.clear();
  }
  for (const auto& [buf, access] : uses) {
    auto& set = access == Access::kWrite ? written_ : read_;
    if (!contains(set, buf)) set.push_back(buf);
    if (!contains(used_, buf)) used_.push_back(buf);
  }
}

VkDescriptorSet Recorder::AllocateSet(VkDescriptorSetLayout layout) {
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  for (;;) {
    if (pool_cursor_ == descriptor_pools_.size()) {
      VkDescriptorPoolSize size{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, kBuffersPerPool};
      VkDescriptorPoolCreateInfo pci{};
      pci.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO;
      pci.maxSets = kSetsPerPool;
      pci.poolSizeCount = 1;
      pci.pPoolSizes = &size;
      VkDescriptorPool pool = VK_NULL_HANDLE;
      TN_VK_CHECK_CTX(&impl, vkCreateDescriptorPool(impl.device, &pci, nullptr, &pool));
      descriptor_pools_.push_back(pool);
    }
    VkDescriptorSetAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO;
    ai.descriptorPool = descriptor_pools_[pool_cursor_];
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &layout;
    VkDescriptorSet set = VK_NULL_HANDLE;
    const VkResult r = vkAllocateDescriptorSets(impl.device, &ai, &set);
    if (r == VK_SUCCESS) return set;
    if (r != VK_ERROR_OUT_OF_POOL_MEMORY && r != VK_ERROR_FRAGMENTED_POOL) {
      ThrowVkError(r, "vkAllocateDescriptorSets", __FILE__, __LINE__, &impl);
    }
    ++pool_cursor_;  // this pool is full: the next one, or a new one
  }
}

void Recorder::Dispatch(const Kernel& kernel, std::vector<BufferRange> reads,
                        std::vector<BufferRange> writes, Groups groups, const void* push,
                        size_t push_size) {
  Begin();
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  const KernelSpec& spec = kernel.spec();
  TN_CHECK(reads.size() + writes.size() == spec.num_bindings, InvalidArgument,
           "Recorder::Dispatch(" << kernel.name() << "): " << reads.size() << " reads + "
                                 << writes.size() << " writes, but the kernel has "
                                 << spec.num_bindings << " bindings");
  TN_CHECK(push_size == spec.push_bytes, InvalidArgument,
           "Recorder::Dispatch(" << kernel.name() << "): push constants of " << push_size
                                 << " bytes, the kernel expects " << spec.push_bytes);
  for (int i = 0; i < 3; ++i) {
    const uint32_t g = i == 0 ? groups.x : i == 1 ? groups.y : groups.z;
    TN_CHECK(g <= impl.info.max_workgroup_count[i], InvalidArgument,
             "Recorder::Dispatch("
                 << kernel.name() << "): " << g << " groups in dimension " << i
                 << " exceed maxComputeWorkGroupCount=" << impl.info.max_workgroup_count[i]);
  }
  if (groups.x == 0 || groups.y == 0 || groups.z == 0) return;  // nothing to do

  std::vector<BufferRange> all = reads;
  all.insert(all.end(), writes.begin(), writes.end());
  std::vector<std::pair<const Buffer*, Access>> uses;
  std::vector<VkDescriptorBufferInfo> infos(all.size());
  const VkDeviceSize align = impl.limits.minStorageBufferOffsetAlignment;
  for (size_t i = 0; i < all.size(); ++i) {
    const BufferRange& r = all[i];
    TN_CHECK(r.buffer != nullptr && r.buffer->handle() != VK_NULL_HANDLE, InvalidArgument,
             "Recorder::Dispatch(" << kernel.name() << "): binding " << i << " is an empty buffer");
    TN_CHECK(r.offset % align == 0, InvalidArgument,
             "Recorder::Dispatch("
                 << kernel.name() << "): binding " << i << " offset " << r.offset
                 << " is not a multiple of minStorageBufferOffsetAlignment=" << align);
    TN_CHECK(r.offset + r.size <= r.buffer->size() && r.offset < r.buffer->size(), InvalidArgument,
             "Recorder::Dispatch(" << kernel.name() << "): binding " << i << " range [" << r.offset
                                   << ", " << r.offset + r.size << ") outside the buffer of "
                                   << r.buffer->size() << " bytes");
    infos[i].buffer = r.buffer->handle();
    infos[i].offset = r.offset;
    infos[i].range = r.size == 0 ? VK_WHOLE_SIZE : r.size;
    uses.emplace_back(r.buffer, i < reads.size() ? Access::kRead : Access::kWrite);
  }
  Hazard(uses);

  VkDescriptorSet set = AllocateSet(kernel.set_layout());
  std::vector<VkWriteDescriptorSet> w(all.size());
  for (size_t i = 0; i < all.size(); ++i) {
    w[i] = {};
    w[i].sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET;
    w[i].dstSet = set;
    w[i].dstBinding = static_cast<uint32_t>(i);
    w[i].descriptorCount = 1;
    w[i].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    w[i].pBufferInfo = &infos[i];
  }
  vkUpdateDescriptorSets(impl.device, static_cast<uint32_t>(w.size()), w.data(), 0, nullptr);
  vkCmdBindPipeline(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.pipeline());
  vkCmdBindDescriptorSets(cmd_, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.layout(), 0, 1, &set, 0,
                          nullptr);
  if (push_size > 0) {
    vkCmdPushConstants(cmd_, kernel.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0,
                       static_cast<uint32_t>(push_size), push);
  }
  vkCmdDispatch(cmd_, groups.x, groups.y, groups.z);
}

void Recorder::UploadBytes(const Buffer& dst, const void* src, size_t bytes, size_t dst_offset) {
  Begin();
  TN_CHECK(dst_offset + bytes <= dst.size(), InvalidArgument,
           "Recorder::UploadBytes: " << bytes << " bytes at offset " << dst_offset
                                     << " exceed the buffer of " << dst.size() << " bytes");
  if (bytes == 0) return;
  const bool untouched = std::find(used_.begin(), used_.end(), &dst) == used_.end();
  if (dst.host_visible() && untouched) {
    // No command of this recording uses dst yet, and recorders are waited on before reuse, so the
    // host may write it now: no staging copy (lavapipe, unified memory).
    std::memcpy(static_cast<char*>(dst.mapped()) + dst_offset, src, bytes);
    return;
  }
  Buffer staging(ctx_, bytes, BufferUsage::kReadback);
  std::memcpy(staging.mapped(), src, bytes);
  Hazard({{&dst, Access::kWrite}});
  VkBufferCopy region{0, dst_offset, bytes};
  vkCmdCopyBuffer(cmd_, staging.handle(), dst.handle(), 1, &region);
  staging_.push_back(std::move(staging));
}

void Recorder::DownloadBytes(const Buffer& src, void* dst, size_t bytes, size_t src_offset) {
  Begin();
  TN_CHECK(src_offset + bytes <= src.size(), InvalidArgument,
           "Recorder::DownloadBytes: " << bytes << " bytes at offset " << src_offset
                                       << " exceed the buffer of " << src.size() << " bytes");
  if (bytes == 0) return;
  // Always through a readback copy: the copy captures the contents at this point of the
  // recording even when later commands overwrite src.
  Buffer staging(ctx_, bytes, BufferUsage::kReadback);
  Hazard({{&src, Access::kRead}, {&staging, Access::kWrite}});
  VkBufferCopy region{src_offset, 0, bytes};
  vkCmdCopyBuffer(cmd_, src.handle(), staging.handle(), 1, &region);
  void* mapped = staging.mapped();
  after_wait_.insert(after_wait_.begin() + static_cast<std::ptrdiff_t>(copies_),
                     [mapped, dst, bytes]() { std::memcpy(dst, mapped, bytes); });
  ++copies_;
  staging_.push_back(std::move(staging));
}

void Recorder::Fill(const BufferRange& dst, uint32_t word) {
  Begin();
  TN_CHECK(dst.buffer != nullptr && dst.offset % 4 == 0, InvalidArgument,
           "Recorder::Fill: offset " << dst.offset << " must be a multiple of 4");
  Hazard({{dst.buffer, Access::kWrite}});
  VkDeviceSize size = dst.size == 0 ? VK_WHOLE_SIZE : (dst.size + 3) / 4 * 4;
  vkCmdFillBuffer(cmd_, dst.buffer->handle(), dst.offset, size, word);
}

QueryTimer::Scope Recorder::Time(const std::string& stage) {
  Begin();
  return timer_->Begin(stage);
}

void Recorder::Submit() {
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  impl.CheckUsable();
  TN_CHECK(!submitted_, InvalidArgument, "Recorder::Submit: already submitted; call Wait() first");
  Begin();  // an empty recording still submits (and signals) cleanly
  VkMemoryBarrier mb{};
  mb.sType = VK_STRUCTURE_TYPE_MEMORY_BARRIER;
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
  vkCmdPipelineBarrier(cmd_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                       VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
  TN_VK_CHECK_CTX(&impl, vkEndCommandBuffer(cmd_));
  recording_ = false;
  VkSubmitInfo si{};
  si.sType = VK_STRUCTURE_TYPE_SUBMIT_INFO;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  {
    std::lock_guard<std::mutex> lock(impl.queue_mutex);
    TN_VK_CHECK_CTX(&impl, vkQueueSubmit(impl.queue, 1, &si, fence_));
  }
  submitted_ = true;
}

void Recorder::Wait() {
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  TN_CHECK(submitted_, InvalidArgument, "Recorder::Wait: nothing submitted");
  const VkResult r = vkWaitForFences(impl.device, 1, &fence_, VK_TRUE, kWaitTimeoutNs);
  submitted_ = false;
  if (r != VK_SUCCESS) ThrowVkError(r, "vkWaitForFences", __FILE__, __LINE__, &impl);
  for (auto& f : after_wait_) f();
  after_wait_.clear();
  copies_ = 0;
  timing_.Clear();
  timer_->Collect(timing_);
  staging_.clear();
  written_.clear();
  read_.clear();
  used_.clear();
  TN_VK_CHECK_CTX(&impl, vkResetFences(impl.device, 1, &fence_));
  TN_VK_CHECK_CTX(&impl, vkResetCommandPool(impl.device, pool_, 0));
  for (VkDescriptorPool p : descriptor_pools_)
    TN_VK_CHECK_CTX(&impl, vkResetDescriptorPool(impl.device, p, 0));
  pool_cursor_ = 0;
}

}  // namespace terranav::gpu
