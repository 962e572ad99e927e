// Zero-copy bridges between terranav images and cv::Mat (OpenCV stays at the edges: I/O, test
// oracles, bench baselines).
#pragma once

#include <opencv2/core.hpp>

#include "terranav/core/image.h"

namespace terranav {

template <typename T>
constexpr int CvDepth() {
  if constexpr (std::is_same_v<std::remove_const_t<T>, uint8_t>) return CV_8U;
  if constexpr (std::is_same_v<std::remove_const_t<T>, int8_t>) return CV_8S;
  if constexpr (std::is_same_v<std::remove_const_t<T>, uint16_t>) return CV_16U;
  if constexpr (std::is_same_v<std::remove_const_t<T>, int16_t>) return CV_16S;
  if constexpr (std::is_same_v<std::remove_const_t<T>, int32_t>) return CV_32S;
  if constexpr (std::is_same_v<std::remove_const_t<T>, float>) return CV_32F;
  if constexpr (std::is_same_v<std::remove_const_t<T>, double>) return CV_64F;
  return -1;
}

// A cv::Mat header over the view's memory (no copy). Writes through it modify the view.
template <typename T>
cv::Mat ToCvMat(ImageView<T> v) {
  static_assert(CvDepth<T>() >= 0, "unsupported pixel type");
  return cv::Mat(v.height(), v.width(), CV_MAKETYPE(CvDepth<T>(), v.channels()),
                 const_cast<std::remove_const_t<T>*>(v.data()), v.stride() * sizeof(T));
}

// A view over the cv::Mat's memory (no copy); throws InvalidArgument if the type differs.
template <typename T>
ImageView<T> FromCvMat(const cv::Mat& m) {
  TN_CHECK(m.depth() == CvDepth<T>(), InvalidArgument,
           "FromCvMat: cv::Mat depth " << m.depth() << " does not match the requested pixel type "
                                       << CvDepth<T>());
  TN_CHECK(m.dims == 2 && m.step[0] % sizeof(T) == 0, InvalidArgument,
           "FromCvMat: cv::Mat must be 2-D with a row step that is a multiple of the element size");
  return ImageView<T>(reinterpret_cast<T*>(m.data), m.cols, m.rows,
                      static_cast<std::ptrdiff_t>(m.step[0] / sizeof(T)), m.channels());
}

}  // namespace terranav
