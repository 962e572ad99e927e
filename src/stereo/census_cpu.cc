// CPU reference of the census transform: the specification the Vulkan shader
// (shaders/stereo/census.comp) must reproduce bit for bit.
#include <algorithm>

#include "terranav/stereo/census.h"

namespace terranav::stereo {

CensusShape GetCensusShape(CensusWindow window) {
  switch (window) {
    case CensusWindow::k5x5:
      return {5, 5};
    case CensusWindow::k7x7:
      return {7, 7};
    case CensusWindow::k9x7:
      return {9, 7};
  }
  TN_THROW(InvalidArgument, "CensusWindow=" << static_cast<int>(window) << ": unknown window");
}

std::string_view CensusWindowName(CensusWindow window) {
  switch (window) {
    case CensusWindow::k5x5:
      return "5x5";
    case CensusWindow::k7x7:
      return "7x7";
    case CensusWindow::k9x7:
      return "9x7";
  }
  return "?";
}

void CensusTransformReference(ImageView<const uint8_t> image, CensusWindow window,
                              ImageView<uint64_t> codes) {
  CheckSameSize(image, codes, "CensusTransformReference(image, codes)");
  TN_CHECK(image.channels() == 1 && codes.channels() == 1, InvalidArgument,
           "CensusTransformReference: image and codes must have one channel");
  const CensusShape shape = GetCensusShape(window);
  const int rw = shape.width / 2, rh = shape.height / 2;
  const int w = image.width(), h = image.height();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const uint8_t centre = image(x, y);
      uint64_t code = 0;
      for (int dy = -rh; dy <= rh; ++dy) {
        const int yy = std::clamp(y + dy, 0, h - 1);
        for (int dx = -rw; dx <= rw; ++dx) {
          if (dx == 0 && dy == 0) continue;
          const int xx = std::clamp(x + dx, 0, w - 1);
          code = (code << 1) | (image(xx, yy) < centre ? 1u : 0u);
        }
      }
      codes(x, y) = code;
    }
  }
}

}  // namespace terranav::stereo
