// DeviceImage<T>: a Buffer holding a width x height image of T with a row stride in elements.
#pragma once

#include "gpu/buffer.h"
#include "terranav/core/image.h"

namespace terranav::gpu {

template <typename T>
class DeviceImage {
 public:
  DeviceImage() = default;
  // stride: elements per row, >= width * channels; -1 packs rows tightly.
  DeviceImage(std::shared_ptr<Context> ctx, int width, int height, int channels = 1,
              std::ptrdiff_t stride = -1)
      : width_(width),
        height_(height),
        channels_(channels),
        stride_(stride < 0 ? static_cast<std::ptrdiff_t>(width) * channels : stride) {
    TN_CHECK(width > 0 && height > 0, InvalidArgument,
             "DeviceImage: size " << width << "x" << height << " must be positive");
    TN_CHECK(stride_ >= static_cast<std::ptrdiff_t>(width) * channels, InvalidArgument,
             "DeviceImage.stride=" << stride_ << ": must be >= width*channels");
    buffer_ = Buffer(std::move(ctx), static_cast<size_t>(stride_) * height * sizeof(T));
  }
  int width() const { return width_; }
  int height() const { return height_; }
  int channels() const { return channels_; }
  std::ptrdiff_t stride() const { return stride_; }  // [elements]
  size_t size_bytes() const { return buffer_.size(); }
  Buffer& buffer() { return buffer_; }
  const Buffer& buffer() const { return buffer_; }
  operator BufferRange() const {
    return BufferRange(buffer_);
  }  // NOLINT(google-explicit-constructor)

 private:
  int width_ = 0, height_ = 0, channels_ = 1;
  std::ptrdiff_t stride_ = 0;
  Buffer buffer_;
};

}  // namespace terranav::gpu
