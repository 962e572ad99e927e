// libFuzzer harness: the camera and stereo-rig JSON readers (core/json_io.h), and the one JSON
// parser under every JSON reader (ParseJsonText).
#include "fuzz_common.h"
#include "terranav/core/json_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  const std::string text = fuzz::Bytes(data, size);
  fuzz::Expect([&] {
    const StereoRig rig = RigFromJsonText(text, "fuzz_rig.json");
    // What a reader accepts, the writer writes and the reader reads back.
    RigFromJsonText(RigToJsonText(rig), "fuzz_rig_back.json");
  });
  fuzz::Expect([&] {
    const PinholeCamera camera = CameraFromJsonText(text, "fuzz_camera.json");
    CameraFromJsonText(CameraToJsonText(camera), "fuzz_camera_back.json");
  });
  return 0;
}
