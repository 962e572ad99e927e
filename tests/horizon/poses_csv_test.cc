// The poses CSV of `horizon render --poses` (README.md, "Poses CSV"): the columns by name, old
// names, and one rule for bad content: an IoError (exit 3) naming the file, line, column and
// value, whatever the fault (the CLI used to exit 2 for a field that is not a number and 3 for
// a row with the wrong number of fields).
#include "terranav/horizon/poses_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "terranav/core/error.h"
#include "testing/expect.h"

namespace terranav::horizon {
namespace {

std::string ErrorOf(const std::string& text) {
  try {
    PosesFromCsvText(text, "poses.csv", 1.5);
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an IoError: ") + e.what();
  }
  return "no error";
}

TEST(PosesCsv, ReadsColumnsByName) {
  const auto poses = PosesFromCsvText(
      "north_m, east_m ,azimuth_deg,z_m\r\n10,20,90,1500\r\n\n -5 ,6e1,45,2\n", "p.csv", 1.5);
  ASSERT_EQ(poses.size(), 2u);
  EXPECT_EQ(poses[0].position.x_m, 20);
  EXPECT_EQ(poses[0].position.y_m, 10);
  EXPECT_EQ(poses[0].position.height_m, 1500);
  EXPECT_FALSE(poses[0].position.height_above_ground);
  EXPECT_DOUBLE_EQ(poses[0].heading_rad, M_PI / 2);
  EXPECT_EQ(poses[1].position.x_m, 60);
  const auto old = PosesFromCsvText("east,north,yaw_deg\n1,2,30\n", "p.csv", 1.5);
  EXPECT_EQ(old[0].position.height_m, 1.5);
  EXPECT_TRUE(old[0].position.height_above_ground);
}

TEST(PosesCsv, EveryContentFaultIsAnIoErrorNamingLineColumnAndValue) {
  const std::string h = "east_m,north_m,height_m\n";
  EXPECT_CONTAINS(ErrorOf(h + "1,2,abc\n"),
                  "poses.csv:2: column 'height_m' = 'abc': expected a finite number");
  EXPECT_CONTAINS(ErrorOf(h + "1,2,3\n1,2\n"), "poses.csv:3: 2 fields for 3 columns");
  EXPECT_CONTAINS(ErrorOf(h + "1,nan,3\n"), "poses.csv:2: column 'north_m' = 'nan'");
  EXPECT_CONTAINS(ErrorOf(h + "1,2,1e400\n"), "poses.csv:2: column 'height_m' = '1e400'");
  EXPECT_CONTAINS(ErrorOf(h + "1,2,0x10\n"), "column 'height_m' = '0x10'");
  EXPECT_CONTAINS(ErrorOf(h + "1,2,\n"), "poses.csv:2: column 'height_m' = ''");
  EXPECT_CONTAINS(ErrorOf(h), "poses.csv: no poses");
  EXPECT_CONTAINS(ErrorOf(""), "poses.csv: empty file");
  EXPECT_CONTAINS(ErrorOf("x,y\n1,2\n"),
                  "poses.csv:1: header 'x,y' must name columns east_m,north_m");
  EXPECT_CONTAINS(ErrorOf("east_m,north_m,height_m,z_m\n1,2,3,4\n"),
                  "give height_m or z_m, not both");
}

}  // namespace
}  // namespace terranav::horizon
