// index.json of a tile pyramid as untrusted input (README.md, "Tile pyramid"): every field is
// checked for type, range and consistency, and sizes against the stated limits before anything
// is allocated; each fault names the file, the field and the value.
#include <gtest/gtest.h>

#include <string>

#include "terranav/core/error.h"
#include "terranav/terrain/tile_pyramid.h"
#include "testing/expect.h"

namespace terranav::terrain {
namespace {

// A valid version 2 index with one level whose fields the tests replace.
std::string Index(const std::string& level_fields,
                  const std::string& top = R"("tile_size_posts": 128)") {
  return R"({"format_version": 2, "crs_wkt": "", "origin_en_m": [500000, 5000000], )" + top +
         R"(, "post0_local_m": [-100, 100], "height_range_m": [10, 20], "sources": ["a.tif"],
            "levels": [{"spacing_m": 1, "max_height_error_m": 0, "heights": "level_0.tif",
                        "fill": "level_0_fill.tif", )" +
         level_fields + "}]}";
}

std::string ErrorOf(const std::string& text) {
  try {
    PyramidIndexFromJsonText(text, "site/index.json");
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an IoError: ") + e.what();
  }
  return "no error";
}

TEST(TileIndex, ReadsAValidIndex) {
  const PyramidIndex ix = PyramidIndexFromJsonText(
      Index(
          R"("size_posts": [300, 129], "tiles": [3, 1], "present_tiles": [[2, 0, 15.5], [0, 0, null]])"),
      "index.json");
  ASSERT_EQ(ix.levels.size(), 1u);
  EXPECT_EQ(ix.levels[0].tiles_x, 3);
  EXPECT_TRUE(ix.levels[0].IsPresent(2, 0));
  EXPECT_FALSE(ix.levels[0].IsPresent(1, 0));
  EXPECT_FLOAT_EQ(ix.levels[0].tile_max_m[2], 15.5f);
}

// `tiles info` on an index claiming 1e6 x 1e6 tiles used to throw std::bad_alloc ("internal
// error", exit 1): the tile grid must follow from the size, and the tiles stay within a limit.
TEST(TileIndex, HugeTileGridIsRefusedBeforeAllocating) {
  EXPECT_CONTAINS(
      ErrorOf(
          Index(R"("size_posts": [300, 129], "tiles": [1000000, 1000000], "present_tiles": [])")),
      "site/index.json: field 'levels[0].tiles' = [1000000,1000000]: expected [3, 1]");
  // Consistent with its size but beyond the limit of tiles per level.
  EXPECT_CONTAINS(
      ErrorOf(Index(
          R"("size_posts": [128000001, 128000001], "tiles": [1000000, 1000000], "present_tiles": [])")),
      "field 'levels[0].size_posts' = [128000001,128000001]: 1000000 x 1000000 tiles: "
      "more than the limit of 16777216 tiles per level");
  EXPECT_CONTAINS(
      ErrorOf(Index(R"("size_posts": [1e12, 3], "tiles": [1, 1], "present_tiles": [])")),
      "field 'levels[0].size_posts[0]' = 1000000000000.0: expected an integer");
  EXPECT_CONTAINS(
      ErrorOf(Index(R"("size_posts": [4294967297, 3], "tiles": [1, 1], "present_tiles": [])")),
      "field 'levels[0].size_posts[0]' = 4294967297: must be in [2, 1073741824]");
}

TEST(TileIndex, FieldsAreCheckedForTypeAndRange) {
  const std::string ok_level = R"("size_posts": [129, 129], "tiles": [1, 1], "present_tiles": [])";
  EXPECT_EQ(ErrorOf(Index(ok_level)), "no error");
  EXPECT_CONTAINS(ErrorOf(Index(ok_level, R"("tile_size_posts": 100)")),
                  "field 'tile_size_posts' = 100: must be a power of two");
  EXPECT_CONTAINS(ErrorOf(Index(ok_level, R"("tile_size_posts": 1e300)")),
                  "field 'tile_size_posts' = 1e+300: expected an integer");
  EXPECT_CONTAINS(ErrorOf(Index(ok_level, R"("tile_size_posts": 1e400)")),
                  "site/index.json: field 'tile_size_posts': number overflow");
  EXPECT_CONTAINS(
      ErrorOf(
          Index(R"("size_posts": [129, 129], "tiles": [1, 1], "present_tiles": [[0, 0, 1e300]])")),
      "field 'levels[0].present_tiles[0][2]' = 1e+300: must be within +-1e30 m");
  EXPECT_CONTAINS(
      ErrorOf(Index(R"("size_posts": [129, 129], "tiles": [1, 1], "present_tiles": [[0]])")),
      "field 'levels[0].present_tiles[0]' = [0]: expected [tx, ty, maximum height");
  EXPECT_CONTAINS(
      ErrorOf(Index(R"("size_posts": [129, 129], "tiles": [1, 1], "present_tiles": [[1, 0, 5]])")),
      "field 'levels[0].present_tiles[0][0]' = 1: must be in [0, 0]");
  EXPECT_CONTAINS(ErrorOf(Index(R"("size_posts": [129], "tiles": [1, 1], "present_tiles": [])")),
                  "field 'levels[0].size_posts' = [129]: expected at least 2 elements");
  std::string abs_level = Index(ok_level);
  abs_level.replace(abs_level.find("\"level_0.tif\""), 13, "\"/etc/passwd\"");
  EXPECT_CONTAINS(ErrorOf(abs_level),
                  "field 'levels[0].heights' = \"/etc/passwd\": expected a file name relative");
  std::string nan_origin = Index(ok_level);
  nan_origin.replace(nan_origin.find("[500000, 5000000]"), 17, "[500000, \"x\"]");
  EXPECT_CONTAINS(ErrorOf(nan_origin), "field 'origin_en_m[1]' = \"x\": expected a number");
}

}  // namespace
}  // namespace terranav::terrain
