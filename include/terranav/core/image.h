// Owning images (Image<T>) and non-owning views (ImageView<T>): pointer, width, height, stride in
// elements, interleaved channels. Algorithms take views; OpenCV conversion is in core/opencv.h.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <type_traits>
#include <vector>

#include "terranav/core/error.h"

namespace terranav {

template <typename T>
class ImageView {
 public:
  using value_type = T;
  ImageView() = default;
  // stride: elements between the starts of two rows (>= width * channels).
  ImageView(T* data, int width, int height, std::ptrdiff_t stride = -1, int channels = 1)
      : data_(data),
        width_(width),
        height_(height),
        stride_(stride < 0 ? static_cast<std::ptrdiff_t>(width) * channels : stride),
        channels_(channels) {
    TN_CHECK(width >= 0 && height >= 0, InvalidArgument,
             "ImageView: size " << width << "x" << height << " must be non-negative");
    TN_CHECK(channels >= 1, InvalidArgument, "ImageView.channels=" << channels << ": must be >= 1");
    TN_CHECK(stride_ >= static_cast<std::ptrdiff_t>(width) * channels, InvalidArgument,
             "ImageView.stride=" << stride_ << ": must be >= width*channels=" << width * channels);
  }
  // A view of T converts to a view of const T.
  template <typename U,
            typename = std::enable_if_t<std::is_same_v<const U, T> && !std::is_same_v<U, T>>>
  ImageView(const ImageView<U>& other)  // NOLINT(google-explicit-constructor)
      : data_(other.data()),
        width_(other.width()),
        height_(other.height()),
        stride_(other.stride()),
        channels_(other.channels()) {}

  T* data() const { return data_; }
  int width() const { return width_; }
  int height() const { return height_; }
  std::ptrdiff_t stride() const { return stride_; }
  int channels() const { return channels_; }
  bool empty() const { return width_ == 0 || height_ == 0; }
  bool contiguous() const { return stride_ == static_cast<std::ptrdiff_t>(width_) * channels_; }
  T* row(int y) const { return data_ + y * stride_; }
  T& operator()(int x, int y, int c = 0) const { return data_[y * stride_ + x * channels_ + c]; }
  // Sub-rectangle sharing the same memory.
  ImageView sub(int x, int y, int w, int h) const {
    TN_CHECK(x >= 0 && y >= 0 && w >= 0 && h >= 0 && x + w <= width_ && y + h <= height_,
             InvalidArgument,
             "ImageView::sub(" << x << "," << y << "," << w << "," << h << ") outside " << width_
                               << "x" << height_);
    return ImageView(data_ + y * stride_ + x * channels_, w, h, stride_, channels_);
  }

 private:
  T* data_ = nullptr;
  int width_ = 0;
  int height_ = 0;
  std::ptrdiff_t stride_ = 0;
  int channels_ = 1;
};

// Owning, contiguous unless built with an explicit stride (padding for tests and alignment).
template <typename T>
class Image {
 public:
  Image() = default;
  Image(int width, int height, int channels = 1, T fill = T{}, std::ptrdiff_t stride = -1) {
    TN_CHECK(width >= 0 && height >= 0, InvalidArgument,
             "Image: size " << width << "x" << height << " must be non-negative");
    TN_CHECK(channels >= 1, InvalidArgument, "Image.channels=" << channels << ": must be >= 1");
    const std::ptrdiff_t s = stride < 0 ? static_cast<std::ptrdiff_t>(width) * channels : stride;
    TN_CHECK(s >= static_cast<std::ptrdiff_t>(width) * channels, InvalidArgument,
             "Image.stride=" << s << ": must be >= width*channels=" << width * channels);
    storage_.assign(static_cast<size_t>(s) * height, fill);
    view_ = ImageView<T>(storage_.data(), width, height, s, channels);
  }
  Image(const Image& o) : storage_(o.storage_) { Rebind(o.view_); }
  Image& operator=(const Image& o) {
    if (this != &o) {
      storage_ = o.storage_;
      Rebind(o.view_);
    }
    return *this;
  }
  Image(Image&& o) noexcept : storage_(std::move(o.storage_)), view_(o.view_) { o.view_ = {}; }
  Image& operator=(Image&& o) noexcept {
    storage_ = std::move(o.storage_);
    view_ = o.view_;
    o.view_ = {};
    return *this;
  }

  ImageView<T> view() { return view_; }
  ImageView<const T> view() const { return view_; }
  operator ImageView<T>() { return view_; }              // NOLINT(google-explicit-constructor)
  operator ImageView<const T>() const { return view_; }  // NOLINT(google-explicit-constructor)

  T* data() { return view_.data(); }
  const T* data() const { return view_.data(); }
  int width() const { return view_.width(); }
  int height() const { return view_.height(); }
  std::ptrdiff_t stride() const { return view_.stride(); }
  int channels() const { return view_.channels(); }
  bool empty() const { return view_.empty(); }
  T* row(int y) { return view_.row(y); }
  const T* row(int y) const { return view_.row(y); }
  T& operator()(int x, int y, int c = 0) { return view_(x, y, c); }
  const T& operator()(int x, int y, int c = 0) const { return view_(x, y, c); }

  // Deep copy of any view into a contiguous image.
  static Image FromView(ImageView<const T> v) {
    Image out(v.width(), v.height(), v.channels());
    for (int y = 0; y < v.height(); ++y) {
      const T* src = v.row(y);
      std::copy(src, src + static_cast<size_t>(v.width()) * v.channels(), out.row(y));
    }
    return out;
  }

 private:
  void Rebind(const ImageView<T>& o) {
    view_ = ImageView<T>(storage_.data(), o.width(), o.height(), o.stride(), o.channels());
  }
  std::vector<T> storage_;
  ImageView<T> view_;
};

// Throws InvalidArgument naming `what` unless a and b have the same width and height.
template <typename A, typename B>
void CheckSameSize(const ImageView<A>& a, const ImageView<B>& b, const char* what) {
  TN_CHECK(a.width() == b.width() && a.height() == b.height(), InvalidArgument,
           what << ": sizes differ, " << a.width() << "x" << a.height() << " vs " << b.width()
                << "x" << b.height());
}

}  // namespace terranav
