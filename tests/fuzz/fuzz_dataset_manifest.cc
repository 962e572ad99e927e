// libFuzzer harness: the simulated dataset's manifest.json reader (core/dataset.h), in a
// scratch dataset folder that holds the image files the seeds name (empty files: the reader
// checks that they exist, the pipeline decodes them).
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "fuzz_common.h"
#include "terranav/core/dataset.h"

namespace {

const std::string& Folder() {
  static const std::string folder = [] {
    namespace fs = std::filesystem;
    const fs::path dir =
        fs::temp_directory_path() / ("terranav-fuzz-dataset-" + std::to_string(::getpid()));
    for (const char* rel :
         {"pairs/r0_s00_left.png", "pairs/r0_s00_right.png", "frames/f0000_left.png",
          "frames/f0000_right.png", "frames/f0001_left.png", "frames/f0001_right.png",
          "operator_view.png"}) {
      fs::create_directories((dir / rel).parent_path());
      std::ofstream(dir / rel).put('\0');
    }
    static const std::string remove = dir.string();
    std::atexit([] { std::filesystem::remove_all(remove); });
    return dir.string();
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace terranav;
  fuzz::QuietLog();
  fuzz::Expect([&] {
    DatasetManifestFromJsonText(fuzz::Bytes(data, size), Folder() + "/manifest.json", Folder());
  });
  return 0;
}
