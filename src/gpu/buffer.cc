// Buffers sub-allocated from per-memory-type arenas.
#include "gpu/buffer.h"

#include <algorithm>

#include "terranav/core/log.h"

namespace terranav::gpu {

MemoryArena::MemoryArena(Context::Impl& ctx, VkDeviceSize block_size)
    : ctx_(ctx), block_size_(block_size) {}

MemoryArena::~MemoryArena() {
  for (Block& b : blocks_) {
    if (b.memory == VK_NULL_HANDLE) continue;
    if (b.mapped != nullptr) vkUnmapMemory(ctx_.device, b.memory);
    vkFreeMemory(ctx_.device, b.memory, nullptr);
  }
}

size_t MemoryArena::block_count() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return blocks_.size();
}

uint32_t MemoryArena::FindType(uint32_t bits, VkMemoryPropertyFlags required,
                               VkMemoryPropertyFlags preferred) const {
  const VkPhysicalDeviceMemoryProperties& mp = ctx_.memory_properties;
  int fallback = -1;
  for (uint32_t i = 0; i < mp.memoryTypeCount; ++i) {
    if (!(bits & (1u << i))) continue;
    const VkMemoryPropertyFlags f = mp.memoryTypes[i].propertyFlags;
    if ((f & required) != required) continue;
    if ((f & preferred) == preferred) return i;
    if (fallback < 0) fallback = static_cast<int>(i);
  }
  if (fallback < 0) {
    throw VulkanError(
        (internal::MessageBuilder() << "no Vulkan memory type with flags 0x" << std::hex << required
                                    << " for buffer type bits 0x" << bits)
            .str(),
        static_cast<int>(VK_ERROR_OUT_OF_DEVICE_MEMORY));
  }
  return static_cast<uint32_t>(fallback);
}

Allocation MemoryArena::Allocate(const VkMemoryRequirements& req, VkMemoryPropertyFlags required,
                                 VkMemoryPropertyFlags preferred) {
  const uint32_t type = FindType(req.memoryTypeBits, required, preferred);
  const bool host_visible = (ctx_.memory_properties.memoryTypes[type].propertyFlags &
                             VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0;
  // Offsets must honour both the buffer's alignment and nonCoherentAtomSize for mapped memory.
  const VkDeviceSize align = std::max<VkDeviceSize>(req.alignment, ctx_.limits.nonCoherentAtomSize);
  std::lock_guard<std::mutex> lock(mutex_);
  auto allocate_memory = [&](VkDeviceSize size, VkDeviceMemory* memory, void** mapped) {
    VkMemoryAllocateInfo ai{};
    ai.sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO;
    ai.allocationSize = size;
    ai.memoryTypeIndex = type;
    TN_VK_CHECK_CTX(&ctx_, vkAllocateMemory(ctx_.device, &ai, nullptr, memory));
    *mapped = nullptr;
    if (host_visible)
      TN_VK_CHECK_CTX(&ctx_, vkMapMemory(ctx_.device, *memory, 0, VK_WHOLE_SIZE, 0, mapped));
  };
  if (req.size > block_size_ / 2) {  // dedicated allocation
    Allocation a;
    void* mapped = nullptr;
    allocate_memory(req.size, &a.memory, &mapped);
    a.offset = 0;
    a.size = req.size;
    a.mapped = mapped;
    a.memory_type = type;
    a.block = -1;
    return a;
  }
  for (size_t bi = 0; bi < blocks_.size(); ++bi) {
    Block& b = blocks_[bi];
    if (b.memory == VK_NULL_HANDLE || b.memory_type != type) continue;
    for (size_t fi = 0; fi < b.free.size(); ++fi) {
      auto [off, size] = b.free[fi];
      const VkDeviceSize start = (off + align - 1) / align * align;
      if (start + req.size > off + size) continue;
      // Split the free range: [off, start) stays free, [start + req.size, off + size) stays free.
      std::vector<std::pair<VkDeviceSize, VkDeviceSize>> pieces;
      if (start > off) pieces.emplace_back(off, start - off);
      if (start + req.size < off + size)
        pieces.emplace_back(start + req.size, off + size - start - req.size);
      b.free.erase(b.free.begin() + static_cast<std::ptrdiff_t>(fi));
      b.free.insert(b.free.begin() + static_cast<std::ptrdiff_t>(fi), pieces.begin(), pieces.end());
      Allocation a;
      a.memory = b.memory;
      a.offset = start;
      a.size = req.size;
      a.mapped = b.mapped != nullptr ? static_cast<char*>(b.mapped) + start : nullptr;
      a.memory_type = type;
      a.block = static_cast<int>(bi);
      return a;
    }
  }
  Block b;
  b.memory_type = type;
  b.size = block_size_;
  allocate_memory(block_size_, &b.memory, &b.mapped);
  b.free = {{req.size, block_size_ - req.size}};
  blocks_.push_back(std::move(b));
  Allocation a;
  a.memory = blocks_.back().memory;
  a.offset = 0;
  a.size = req.size;
  a.mapped = blocks_.back().mapped;
  a.memory_type = type;
  a.block = static_cast<int>(blocks_.size() - 1);
  return a;
}

void MemoryArena::Free(const Allocation& a) {
  if (a.memory == VK_NULL_HANDLE) return;
  if (a.block < 0) {
    if (a.mapped != nullptr) vkUnmapMemory(ctx_.device, a.memory);
    vkFreeMemory(ctx_.device, a.memory, nullptr);
    return;
  }
  std::lock_guard<std::mutex> lock(mutex_);
  Block& b = blocks_[static_cast<size_t>(a.block)];
  auto it =
      std::lower_bound(b.free.begin(), b.free.end(), std::make_pair(a.offset, VkDeviceSize(0)));
  it = b.free.insert(it, {a.offset, a.size});
  // Merge with the following and the preceding free ranges.
  if (it + 1 != b.free.end() && it->first + it->second == (it + 1)->first) {
    it->second += (it + 1)->second;
    b.free.erase(it + 1);
  }
  if (it != b.free.begin() && (it - 1)->first + (it - 1)->second == it->first) {
    (it - 1)->second += it->second;
    b.free.erase(it);
  }
}

Buffer::Buffer(std::shared_ptr<Context> ctx, size_t size_bytes, BufferUsage usage)
    : ctx_(std::move(ctx)) {
  TN_CHECK(ctx_ != nullptr, InvalidArgument, "Buffer: null Vulkan context");
  TN_CHECK(size_bytes > 0, InvalidArgument, "Buffer.size_bytes=0: must be > 0");
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  impl.CheckUsable();
  if (usage == BufferUsage::kDevice) {
    TN_CHECK(size_bytes <= impl.info.max_storage_buffer_range, InvalidArgument,
             "Buffer.size_bytes=" << size_bytes << ": exceeds maxStorageBufferRange="
                                  << impl.info.max_storage_buffer_range << " of " << impl.info.name
                                  << "; split the work into strips");
  }
  size_ = size_bytes;
  // Round up to 16 bytes: vkCmdFillBuffer and uint/uvec4 loads of the tail stay in bounds.
  const VkDeviceSize padded = (static_cast<VkDeviceSize>(size_bytes) + 15) / 16 * 16;
  VkBufferCreateInfo bci{};
  bci.sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO;
  bci.size = padded;
  bci.usage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT |
              VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  bci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  TN_VK_CHECK_CTX(&impl, vkCreateBuffer(impl.device, &bci, nullptr, &buffer_));
  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(impl.device, buffer_, &req);
  try {
    if (usage == BufferUsage::kReadback) {
      alloc_ = impl.arena->Allocate(
          req, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
          VK_MEMORY_PROPERTY_HOST_CACHED_BIT);
    } else {
      // Device-local; host-visible too where the device has such memory (lavapipe, unified memory).
      alloc_ = impl.arena->Allocate(
          req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
          VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
      const VkMemoryPropertyFlags f =
          impl.memory_properties.memoryTypes[alloc_.memory_type].propertyFlags;
      if (!(f & VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)) {
        // Mapped but not coherent: treat as device-only and stage, to avoid flush bookkeeping.
        alloc_.mapped = nullptr;
      }
    }
    TN_VK_CHECK_CTX(&impl, vkBindBufferMemory(impl.device, buffer_, alloc_.memory, alloc_.offset));
  } catch (...) {
    impl.arena->Free(alloc_);
    vkDestroyBuffer(impl.device, buffer_, nullptr);
    buffer_ = VK_NULL_HANDLE;
    throw;
  }
}

void Buffer::Release() noexcept {
  if (buffer_ == VK_NULL_HANDLE) return;
  Context::Impl& impl = ContextAccess::Of(*ctx_);
  vkDestroyBuffer(impl.device, buffer_, nullptr);
  impl.arena->Free(alloc_);
  buffer_ = VK_NULL_HANDLE;
  alloc_ = {};
  size_ = 0;
}

Buffer::~Buffer() { Release(); }

Buffer::Buffer(Buffer&& o) noexcept
    : ctx_(std::move(o.ctx_)), buffer_(o.buffer_), alloc_(o.alloc_), size_(o.size_) {
  o.buffer_ = VK_NULL_HANDLE;
  o.alloc_ = {};
  o.size_ = 0;
}

Buffer& Buffer::operator=(Buffer&& o) noexcept {
  if (this != &o) {
    Release();
    ctx_ = std::move(o.ctx_);
    buffer_ = o.buffer_;
    alloc_ = o.alloc_;
    size_ = o.size_;
    o.buffer_ = VK_NULL_HANDLE;
    o.alloc_ = {};
    o.size_ = 0;
  }
  return *this;
}

}  // namespace terranav::gpu
