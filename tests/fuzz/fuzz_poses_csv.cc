// libFuzzer harness: the poses CSV reader of `horizon render --poses` (horizon/poses_csv.h).
#include "fuzz_common.h"
#include "terranav/horizon/poses_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  fuzz::Expect([&] { horizon::PosesFromCsvText(fuzz::Bytes(data, size), "fuzz_poses.csv", 1.5); });
  return 0;
}
