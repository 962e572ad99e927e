// The readers' defects as the CLI shows them (README.md, "Command line" and "Limits on input
// files"): bad content of an input file exits 3 (an I/O error) with one line naming the file
// and the field, before any output is written; these used to be "internal error" (exit 1), a
// std::bad_alloc, a 3.6 GB allocation, or a truncated JPEG accepted with exit 0.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "terranav/core/image.h"
#include "terranav/core/image_io.h"
#include "testing/data.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

struct Case {
  std::string args, needle;
};

TEST(ReadersCli, BadFileContentExits3NamingFileAndField) {
  const std::string dir = testing::TempDir();
  Image<uint8_t> img(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x) img(x, y) = static_cast<uint8_t>(x * 5 + y * 3);
  WriteImage(dir + "/l.png", img);
  WriteImage(dir + "/r.png", img);
  WriteImage(dir + "/whole.jpg", img);
  const std::string jpg = ReadFileToString(dir + "/whole.jpg");
  WriteFileAtomic(dir + "/cut.jpg", jpg.substr(0, jpg.size() / 2));
  WriteFileAtomic(
      dir + "/rig.json",
      R"({"left": {"width": 64, "height": 48, "fx": 1e400, "fy": 50, "cx": 31.5, "cy": 23.5},
      "right": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
      "right_from_left": {"rotation_wxyz": [1, 0, 0, 0], "translation_m": [-0.3, 0, 0]}})");
  WriteFileAtomic(dir + "/big.pfm", "Pf\n30000 30000\n-1\n" + std::string(16, '\0'));
  fs::create_directories(dir + "/tiles");
  WriteFileAtomic(
      dir + "/tiles/index.json",
      R"({"format_version": 2, "crs_wkt": "", "origin_en_m": [0, 0], "tile_size_posts": 128,
      "post0_local_m": [0, 0], "height_range_m": [0, 1], "sources": [],
      "levels": [{"spacing_m": 1, "size_posts": [300, 300], "tiles": [1000000, 1000000],
                  "max_height_error_m": 0, "heights": "l.tif", "fill": "f.tif", "present_tiles": []}]})");
  const std::string out = dir + "/out";
  const Case cases[] = {
      {"stereo " + dir + "/l.png " + dir + "/r.png --rig " + dir + "/rig.json -o " + out + ".pfm",
       "rig.json: field 'left.fx': number overflow parsing '1e400'"},
      {"stereo " + dir + "/cut.jpg " + dir + "/r.png -o " + out + ".pfm",
       "cut.jpg: truncated JPEG"},
      {"horizon detect " + dir + "/big.pfm -o " + out + ".csv",
       "big.pfm: PFM of 30000x30000 px x 1 channels would decode to"},
      {"tiles info " + dir + "/tiles", "index.json: field 'levels[0].tiles' = [1000000,1000000]"},
  };
  for (const Case& c : cases) {
    const testing::CommandResult r = testing::RunCommand(std::string(TERRANAV_CLI) + " " + c.args);
    EXPECT_EQ(r.code, 3) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.needle), std::string::npos) << c.args << "\n" << r.out;
    EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
  }
  EXPECT_FALSE(fs::exists(out + ".pfm"));
  EXPECT_FALSE(fs::exists(out + ".csv"));
}

}  // namespace
}  // namespace terranav
