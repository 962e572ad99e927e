// libFuzzer harness: the PFM reader (core/image_io.h DecodePfm).
#include "fuzz_common.h"
#include "terranav/core/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  terranav::fuzz::QuietLog();
  terranav::fuzz::Expect([&] {
    const terranav::Image<float> img =
        terranav::DecodePfm(terranav::fuzz::Bytes(data, size), "fuzz.pfm");
    volatile float sink = img.empty() ? 0.0f : img(img.width() - 1, img.height() - 1);
    (void)sink;
  });
  return 0;
}
