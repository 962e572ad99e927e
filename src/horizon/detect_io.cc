// Conversions and overlay output of the horizon detector.
#include <cmath>
#include <cstdio>
#include <sstream>

#include "terranav/core/image_io.h"
#include "terranav/horizon/detect.h"

namespace terranav::horizon {

Image<uint8_t> ToGrey8(ImageView<const uint8_t> image) {
  const int c = image.channels();
  TN_CHECK(c == 1 || c == 3 || c == 4, InvalidArgument,
           "ToGrey8: " << c << " channels; expected 1 (grey), 3 (BGR) or 4 (BGRA)");
  Image<uint8_t> out(image.width(), image.height());
  for (int y = 0; y < image.height(); ++y) {
    const uint8_t* p = image.row(y);
    uint8_t* o = out.row(y);
    for (int x = 0; x < image.width(); ++x) {
      if (c == 1) {
        o[x] = p[x];
      } else {
        // OpenCV's BGR2GRAY in fixed point: (B*1868 + G*9617 + R*4899 + 8192) >> 14.
        const uint8_t* q = p + x * c;
        o[x] = static_cast<uint8_t>((q[0] * 1868 + q[1] * 9617 + q[2] * 4899 + 8192) >> 14);
      }
    }
  }
  return out;
}

Image<uint8_t> ToGrey8(ImageView<const uint16_t> image) {
  const int c = image.channels();
  TN_CHECK(c == 1 || c == 3 || c == 4, InvalidArgument,
           "ToGrey8: " << c << " channels; expected 1 (grey), 3 (BGR) or 4 (BGRA)");
  Image<uint8_t> eight(image.width(), image.height(), c);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width() * c; ++x) {
      eight.row(y)[x] = static_cast<uint8_t>((image.row(y)[x] + 128) / 257);
    }
  }
  return ToGrey8(eight.view());
}

Image<uint8_t> DrawHorizonOverlay(ImageView<const uint8_t> grey, const HorizonDetectionResult& r) {
  TN_CHECK(
      grey.channels() == 1 && grey.width() == r.width && grey.height() == r.height, InvalidArgument,
      "DrawHorizonOverlay: image " << grey.width() << "x" << grey.height() << "x" << grey.channels()
                                   << " does not match the result " << r.width << "x" << r.height);
  Image<uint8_t> out(grey.width(), grey.height(), 3);
  for (int y = 0; y < grey.height(); ++y) {
    for (int x = 0; x < grey.width(); ++x) {
      for (int c = 0; c < 3; ++c) out(x, y, c) = grey(x, y);
    }
  }
  for (int x = 0; x < r.width; ++x) {
    if (!r.curve.HasBoundary(x)) continue;
    const int k = static_cast<int>(std::lround(EdgeRowFromCentreRow(r.curve.row_px[x])));
    // The boundary lies between rows k-1 and k: paint both, red (BGR), brighter when confident.
    const uint8_t red = static_cast<uint8_t>(128 + 127 * r.curve.confidence[x]);
    for (int y = k - 1; y <= k; ++y) {
      if (y < 0 || y >= r.height) continue;
      out(x, y, 0) = 0;
      out(x, y, 1) = 0;
      out(x, y, 2) = red;
    }
  }
  return out;
}

void WriteHorizonOverlayPng(const std::string& path, ImageView<const uint8_t> grey,
                            const HorizonDetectionResult& result) {
  const Image<uint8_t> overlay = DrawHorizonOverlay(grey, result);
  WriteImage(path, overlay.view());
}

}  // namespace terranav::horizon
