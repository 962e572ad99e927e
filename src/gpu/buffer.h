// Buffer: move-only RAII storage buffer sub-allocated from the context's memory arenas (NVIDIA
// allows only 4096 allocations). On unified memory (lavapipe, integrated GPUs, resizable BAR) the
// buffer is host-visible and Upload/Download skip staging copies.
#pragma once

#include <cstddef>
#include <memory>

#include "gpu/vk_common.h"

namespace terranav::gpu {

struct Allocation {
  VkDeviceMemory memory = VK_NULL_HANDLE;
  VkDeviceSize offset = 0;
  VkDeviceSize size = 0;
  void* mapped = nullptr;  // non-null when host-visible (already offset)
  uint32_t memory_type = 0;
  int block = -1;  // arena block index; -1 for a dedicated allocation
};

// First-fit sub-allocator over 64 MiB blocks per memory type; larger requests get their own
// allocation. Thread-safe.
class MemoryArena {
 public:
  explicit MemoryArena(Context::Impl& ctx, VkDeviceSize block_size = VkDeviceSize(64) << 20);
  ~MemoryArena();
  Allocation Allocate(const VkMemoryRequirements& req, VkMemoryPropertyFlags required,
                      VkMemoryPropertyFlags preferred);
  void Free(const Allocation& a);
  size_t block_count() const;

 private:
  struct Block {
    VkDeviceMemory memory;
    uint32_t memory_type;
    VkDeviceSize size;
    void* mapped;
    std::vector<std::pair<VkDeviceSize, VkDeviceSize>> free;  // sorted (offset, size)
  };
  uint32_t FindType(uint32_t bits, VkMemoryPropertyFlags required,
                    VkMemoryPropertyFlags preferred) const;
  Context::Impl& ctx_;
  VkDeviceSize block_size_;
  mutable std::mutex mutex_;
  std::vector<Block> blocks_;
};

enum class BufferUsage {
  kDevice,    // read and written by shaders; host access through Recorder Upload/Download
  kReadback,  // host-visible, for staging
};

class Buffer {
 public:
  Buffer() = default;
  // size_bytes > 0; throws InvalidArgument above maxStorageBufferRange for storage use.
  Buffer(std::shared_ptr<Context> ctx, size_t size_bytes, BufferUsage usage = BufferUsage::kDevice);
  ~Buffer();
  Buffer(Buffer&& o) noexcept;
  Buffer& operator=(Buffer&& o) noexcept;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;

  VkBuffer handle() const { return buffer_; }
  size_t size() const { return size_; }
  void* mapped() const { return alloc_.mapped; }  // null unless host-visible
  bool host_visible() const { return alloc_.mapped != nullptr; }
  const std::shared_ptr<Context>& context() const { return ctx_; }

 private:
  void Release() noexcept;
  std::shared_ptr<Context> ctx_;
  VkBuffer buffer_ = VK_NULL_HANDLE;
  Allocation alloc_;
  size_t size_ = 0;
};

// A byte range of a buffer, as bound to one shader binding.
struct BufferRange {
  const Buffer* buffer = nullptr;
  size_t offset = 0;
  size_t size = 0;  // 0: to the end
  BufferRange() = default;
  BufferRange(const Buffer& b) : buffer(&b) {}  // NOLINT(google-explicit-constructor)
  BufferRange(const Buffer& b, size_t off, size_t sz) : buffer(&b), offset(off), size(sz) {}
};

}  // namespace terranav::gpu
