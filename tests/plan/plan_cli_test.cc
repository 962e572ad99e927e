// terranav plan and simulate traverse --path-json end to end: outputs and their formats, and bad
// input (a NaN heading, a tether of 0, an all-nodata DEM, a geographic CRS, a rover wider than the
// map, a start outside it): exit codes, one clear line, no output left behind.
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "terranav/terrain/dem_reader.h"
#include "testing/data.h"

namespace {

using terranav::testing::RunCommand;
using terranav::testing::TempDir;

terranav::testing::CommandResult Exec(const std::string& args) {
  return RunCommand(std::string(TERRANAV_CLI) + " " + args);
}

// A side_m square DEM centred on the site origin in UTM 33N metres, rising 5 % to the east,
// with a 0.5 m block at (1, 1); all nodata when `nodata`.
std::string WriteDem(const std::string& name, double side_m, double posting_m, bool nodata) {
  terranav::terrain::InitGdal();
  const std::string path = TempDir() + "/" + name;
  const int n = static_cast<int>(std::lround(side_m / posting_m)) + 1;
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  GDALDataset* ds = drv->Create(path.c_str(), n, n, 1, GDT_Float32, nullptr);
  double gt[6] = {-0.5 * side_m - 0.5 * posting_m, posting_m, 0,
                  0.5 * side_m + 0.5 * posting_m,  0,         -posting_m};
  ds->SetGeoTransform(gt);
  OGRSpatialReference srs;
  srs.importFromEPSG(32633);
  ds->SetSpatialRef(&srs);
  std::vector<float> z(static_cast<size_t>(n) * n);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double px = gt[0] + (x + 0.5) * posting_m, py = gt[3] - (y + 0.5) * posting_m;
      z[y * n + x] =
          nodata ? -9999.0f
                 : static_cast<float>(
                       0.05 * px + (std::abs(px - 1) < 0.3 && std::abs(py - 1) < 0.3 ? 0.5 : 0.0));
    }
  }
  ds->GetRasterBand(1)->SetNoDataValue(-9999);
  EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Write, 0, 0, n, n, z.data(), n, n, GDT_Float32, 0, 0),
            CE_None);
  GDALClose(ds);
  return path;
}

const std::string kSimRover = std::string(TERRANAV_SOURCE_DIR) + "/tools/rovers/sim_rover.json";

TEST(PlanCli, PlansWritesEveryOutputAndDrivesIt) {
  const std::string dem = WriteDem("dem.tif", 6, 0.05, false);
  const std::string d = TempDir();
  const auto r =
      Exec("plan --dem " + dem + " --rover " + kSimRover + " --start -2,-2,0 --goal -2,2,90 -o " +
           d + "/p.json --csv " + d + "/p.csv --png " + d + "/p.png --cost-map " + d +
           "/c.tif --cost-png " + d + "/c.png");
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* f : {"/p.json", "/p.csv", "/p.png", "/c.tif", "/c.png"}) {
    EXPECT_TRUE(std::filesystem::exists(d + f)) << f;
  }
  std::ifstream csv(d + "/p.csv");
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_EQ(header, "x_m,y_m,heading_deg");
  EXPECT_EQ(first.rfind("-2.000000,-2.000000,0.000000", 0), 0u) << first;
  // Cost map: band 1 the cost (-1 impassable), band 2 the mask; the block is impassable.
  GDALDataset* ds = static_cast<GDALDataset*>(GDALOpen((d + "/c.tif").c_str(), GA_ReadOnly));
  ASSERT_NE(ds, nullptr);
  ASSERT_EQ(ds->GetRasterCount(), 2);
  float cost = 0, mask = 0;
  const int col = static_cast<int>(std::lround((1 + 3) / 0.05)),
            row = col - static_cast<int>(2 / 0.05);
  EXPECT_EQ(ds->GetRasterBand(1)->RasterIO(GF_Read, col, row, 1, 1, &cost, 1, 1, GDT_Float32, 0, 0),
            CE_None);
  EXPECT_EQ(ds->GetRasterBand(2)->RasterIO(GF_Read, col, row, 1, 1, &mask, 1, 1, GDT_Float32, 0, 0),
            CE_None);
  EXPECT_EQ(cost, -1.0f);
  EXPECT_EQ(mask, 1.0f);
  GDALClose(ds);
  // Driven over the same terrain: no tip-over, no collision.
  const auto drive = Exec("simulate traverse -o " + d + "/drive --terrain " + dem +
                          " --path-json " + d + "/p.json --no-render");
  EXPECT_EQ(drive.code, 0) << drive.out;
  EXPECT_NE(drive.out.find("0 tip-overs, 0 collisions"), std::string::npos) << drive.out;
  EXPECT_TRUE(std::filesystem::exists(d + "/drive/drive.json"));
}

void ExpectRefused(const std::string& args, int code, const std::string& words) {
  const std::string out = TempDir() + "/refused.json";
  const auto r = Exec(args + " -o " + out);
  EXPECT_EQ(r.code, code) << r.out;
  EXPECT_NE(r.out.find(words), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out)) << args;
}

TEST(PlanCli, BadInputIsOneClearLineAndNoOutput) {
  const std::string dem = WriteDem("bad.tif", 6, 0.05, false);
  const std::string base = "plan --dem " + dem + " --rover " + kSimRover;
  ExpectRefused(base + " --start -2,-2,nan --goal 2,2,0", 2, "heading_deg");
  ExpectRefused(base + " --start -2,-2,0 --goal 2,2,0 --tether-m 0", 2, "--tether-m: value 0");
  ExpectRefused(base + " --start -20,-2,0 --goal 2,2,0", 2, "outside the map");
  ExpectRefused(base + " --start -2,-2,0 --goal 2,2,0 --csv x.txt", 2, "--csv x.txt");
  ExpectRefused(
      "plan --dem " + WriteDem("nodata.tif", 6, 0.05, true) + " --start 0,0,0 --goal 1,1,0", 3,
      "no valid height");
  ExpectRefused("plan --dem " + WriteDem("tiny.tif", 0.5, 0.05, false) + " --rover " + kSimRover +
                    " --start 0,0,0 --goal 0.1,0.1,0",
                2, "larger than the map");
  ExpectRefused(
      "plan --dem " + dem + " --start -2,-2,0 --goal 2,2,0 --rover /nonexistent/rover.json", 3,
      "/nonexistent/rover.json");
  const std::string data = terranav::testing::DataDir();
  if (!data.empty()) {
    ExpectRefused("plan --dem " + data + "/geotiff-test-data-dems/LisbonElevation.tif" +
                      " --start 0,0,0 --goal 1,1,0",
                  3, "geographic");
  }
}

}  // namespace
