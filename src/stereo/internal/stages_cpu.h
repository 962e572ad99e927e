// cpu:: stages of the stereo pipeline: the reference loops (the specification). See stages.h for
// the contract both implementations follow.
#pragma once

#include <cstdint>

#include "terranav/core/image.h"
#include "terranav/stereo/census.h"

namespace terranav::stereo {

namespace cpu {
inline void CensusTransform(ImageView<const uint8_t> image, CensusWindow window, ImageView<uint64_t> codes) {
  CensusTransformReference(image, window, codes);
}
}  // namespace cpu

}  // namespace terranav::stereo
