// libFuzzer harness: the image loaders (core/image_io.h): the header and size checks, then
// OpenCV's decoders, as ReadGray8, ReadImage8 and ReadFloatTiff call them.
#include "fuzz_common.h"
#include "terranav/core/image_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  const std::string bytes = fuzz::Bytes(data, size);
  fuzz::Expect([&] {
    const Image<uint8_t> grey = DecodeGray8(bytes, "fuzz.img");
    volatile uint8_t sink = grey(grey.width() - 1, grey.height() - 1);
    (void)sink;
  });
  fuzz::Expect([&] { DecodeImage8(bytes, "fuzz.img"); });
  fuzz::Expect([&] { DecodeFloatTiff(bytes, "fuzz.tif"); });
  return 0;
}
