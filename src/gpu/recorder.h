// Recorder: one command buffer. Upload, Download, Fill and Dispatch record work in order; the
// barriers between them come from the declared reads and writes (a hazard on any buffer
// inserts one memory barrier). Submit() sends it to the queue; Wait() blocks, copies staged
// downloads into host memory and collects the QueryTimer scopes into a TimingReport.
//
//   gpu::Recorder rec(ctx);
//   rec.Upload(d_image, image);                      // ImageView -> DeviceImage (any stride)
//   { auto t = rec.Time("census");
//     rec.Dispatch(*kernel, {d_image}, {d_codes}, groups, push); }
//   rec.Download(d_codes, codes);
//   rec.SubmitAndWait();
#pragma once

#include <cstring>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "gpu/buffer.h"
#include "gpu/device_image.h"
#include "gpu/kernel.h"
#include "gpu/query_timer.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"

namespace terranav::gpu {

struct Groups {
  uint32_t x = 1, y = 1, z = 1;
};

class Recorder {
 public:
  explicit Recorder(std::shared_ptr<Context> ctx);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // Bindings are the reads first, then the writes, in binding order 0, 1, ...; their count must
  // equal the kernel's num_bindings. push is copied (size == kernel spec push_bytes).
  void Dispatch(const Kernel& kernel, std::vector<BufferRange> reads,
                std::vector<BufferRange> writes, Groups groups, const void* push = nullptr,
                size_t push_size = 0);
  template <typename Push>
  void Dispatch(const Kernel& kernel, std::vector<BufferRange> reads,
                std::vector<BufferRange> writes, Groups groups, const Push& push) {
    Dispatch(kernel, std::move(reads), std::move(writes), groups, &push, sizeof(Push));
  }

  // Host bytes -> buffer at offset. The bytes are copied at record time.
  void UploadBytes(const Buffer& dst, const void* src, size_t bytes, size_t dst_offset = 0);
  // Buffer -> host bytes, valid after Wait(). dst must stay alive until then.
  void DownloadBytes(const Buffer& src, void* dst, size_t bytes, size_t src_offset = 0);
  // Fills the buffer range with a repeated 32-bit word (vkCmdFillBuffer).
  void Fill(const BufferRange& dst, uint32_t word);

  template <typename T>
  void Upload(const DeviceImage<T>& dst, ImageView<const T> src);
  template <typename T>
  void Download(const DeviceImage<T>& src, ImageView<T> dst);

  // RAII timestamp scope; its time is reported by timing() after Wait() under `stage`.
  QueryTimer::Scope Time(const std::string& stage);

  void Submit();
  void Wait();
  void SubmitAndWait() {
    Submit();
    Wait();
  }
  // Stage times [ms] from GPU timestamps (empty when the device has none).
  const TimingReport& timing() const { return timing_; }
  const std::shared_ptr<Context>& context() const { return ctx_; }

 private:
  enum class Access { kRead, kWrite };
  void Hazard(const std::vector<std::pair<const Buffer*, Access>>& uses);
  VkDescriptorSet AllocateSet(VkDescriptorSetLayout layout);
  void Begin();

  std::shared_ptr<Context> ctx_;
  VkCommandPool pool_ = VK_NULL_HANDLE;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  VkFence fence_ = VK_NULL_HANDLE;
  std::vector<VkDescriptorPool> descriptor_pools_;
  std::vector<Buffer> staging_;  // kept alive until Wait()
  std::vector<std::function<void()>> after_wait_;
  std::vector<const Buffer*> written_, read_;  // since the last barrier
  std::vector<const Buffer*> used_;            // by any command of this recording
  size_t copies_ = 0;                          // readback copies at the front of after_wait_
  size_t pool_cursor_ = 0;
  std::unique_ptr<QueryTimer> timer_;
  TimingReport timing_;
  bool recording_ = false, submitted_ = false;
};

template <typename T>
void Recorder::Upload(const DeviceImage<T>& dst, ImageView<const T> src) {
  TN_CHECK(src.width() == dst.width() && src.height() == dst.height() &&
               src.channels() == dst.channels(),
           InvalidArgument,
           "Recorder::Upload: host image " << src.width() << "x" << src.height() << "x"
                                           << src.channels() << " does not match device image "
                                           << dst.width() << "x" << dst.height() << "x"
                                           << dst.channels());
  if (src.stride() == dst.stride()) {
    UploadBytes(dst.buffer(), src.data(), dst.size_bytes());
    return;
  }
  const size_t row = static_cast<size_t>(src.width()) * src.channels() * sizeof(T);
  std::vector<uint8_t> packed(dst.size_bytes(), 0);
  for (int y = 0; y < src.height(); ++y) {
    std::memcpy(packed.data() + static_cast<size_t>(y) * dst.stride() * sizeof(T), src.row(y), row);
  }
  UploadBytes(dst.buffer(), packed.data(), packed.size());
}

template <typename T>
void Recorder::Download(const DeviceImage<T>& src, ImageView<T> dst) {
  TN_CHECK(src.width() == dst.width() && src.height() == dst.height() &&
               src.channels() == dst.channels(),
           InvalidArgument,
           "Recorder::Download: device image " << src.width() << "x" << src.height()
                                               << " does not match host image " << dst.width()
                                               << "x" << dst.height());
  if (src.stride() == dst.stride()) {
    DownloadBytes(src.buffer(), dst.data(), src.size_bytes());
    return;
  }
  auto packed = std::make_shared<std::vector<uint8_t>>(src.size_bytes());
  DownloadBytes(src.buffer(), packed->data(), packed->size());
  const std::ptrdiff_t src_stride = src.stride();
  after_wait_.push_back([packed, dst, src_stride]() {
    const size_t row = static_cast<size_t>(dst.width()) * dst.channels() * sizeof(T);
    for (int y = 0; y < dst.height(); ++y) {
      std::memcpy(dst.row(y), packed->data() + static_cast<size_t>(y) * src_stride * sizeof(T),
                  row);
    }
  });
}

}  // namespace terranav::gpu
