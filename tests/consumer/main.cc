// Uses the installed headers and libraries: a census transform, a camera and a backend name.
#include <cstdio>

#include "terranav/core/camera.h"
#include "terranav/gpu/context.h"
#include "terranav/stereo/census.h"

int main() {
  using namespace terranav;
  Image<uint8_t> img(9, 7);
  for (int y = 0; y < 7; ++y)
    for (int x = 0; x < 9; ++x) img(x, y) = static_cast<uint8_t>(x * 9 + y * 3);
  Image<uint64_t> codes(9, 7);
  stereo::CensusTransformReference(img, stereo::CensusWindow::k5x5, codes);
  const PinholeCamera cam = PinholeCamera::FromFov(1024, 1024, 0.4);
  std::printf("consumer ok: census(4,3)=%llu fx=%.1f backend=%s\n",
              static_cast<unsigned long long>(codes(4, 3)), cam.fx,
              std::string(BackendName(Backend::kAuto)).c_str());
  return codes(4, 3) != 0 ? 0 : 1;
}
