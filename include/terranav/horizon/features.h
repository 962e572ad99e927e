// Dense per-pixel features for horizon detection (Nefian et al. 2019, "Planetary rover
// localization within orbital maps", section 4.1): grey intensity and local edge density, the
// share of 3x3 Sobel edge pixels in a 7x7 window around each pixel.
//
// Definitions (the CPU reference, the Vulkan shader and the fast paths follow them to the bit):
//  - Sobel gx, gy on the grey image with clamp-to-edge borders; a pixel is an edge pixel when
//    |gx| + |gy| >= edge_threshold (integer arithmetic, so the threshold is in Sobel units: a
//    step of a grey levels gives |gx| = 4a).
//  - edge_count(x, y) = number of edge pixels among the 49 pixels of the 7x7 window centred on
//    (x, y), with clamp-to-edge indices (a window always has 49 samples, so near a border the
//    edge pixels on the border are counted more than once). Edge density = edge_count / 49.
//  - Computed with separable running sums: O(1) per pixel, independent of the window size.
#pragma once

#include <cstdint>

#include "terranav/core/image.h"

namespace terranav::horizon {

inline constexpr int kEdgeWindow = 7;                              // [px] window side
inline constexpr int kEdgeWindowArea = kEdgeWindow * kEdgeWindow;  // 49 samples
inline constexpr int kDefaultEdgeThreshold = 48;                   // Sobel |gx|+|gy| units

// edge_count: same size as grey, values in [0, 49]. Throws InvalidArgument when the sizes differ,
// the image is empty or edge_threshold < 1.
void ComputeEdgeCountReference(ImageView<const uint8_t> grey, int edge_threshold,
                               ImageView<uint8_t> edge_count);

}  // namespace terranav::horizon
