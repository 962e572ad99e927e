// `terranav dem` end to end on a small simulated acquisition (README.md, "Lander site DEM"): a copy
// of the dataset without truth.json and truth/ gives the same DEM (every band) and the same mesh
// files; --head with the true head and the nominal head both run; every bad input exits with its
// code and one line naming file, field and value, writes nothing and leaves an existing output as
// it was.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "terranav/core/dataset.h"
#include "terranav/terrain/site_dem.h"
#include "testing/data.h"
#include "testing/expect.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

testing::CommandResult Exec(const std::string& args) {
  return testing::RunCommand(std::string(TERRANAV_CLI) + " " + args);
}

std::string Bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// The dataset (128 px, the innermost ring of 19 pairs, a 16 m terrain) and its copy without the
// truth, simulated once for the whole binary's tests: ctest runs every test in its own process, so
// the first test (DemCliSetup.SimulatesTheDataset, a ctest fixture the others require:
// tests/tools/CMakeLists.txt) writes it under the build tree (TERRANAV_DEM_CLI_DATA) and the
// others read it there. The tests never write into it (their outputs go to a fresh TempDir).
// A marker tells the readers how the simulation went: "ready", or "no-egl" when there was no EGL
// context to simulate with. Run by hand without the setup test, a test simulates it itself.
struct Data {
  std::string dataset, observed;
};
const std::string kDataDir = TERRANAV_DEM_CLI_DATA;
const std::string kMarker = kDataDir + "/status.txt";

// Simulates the dataset and its truth-free copy into kDataDir (from scratch) and writes the
// marker; a failure to simulate fails the calling test.
void SimulateDataset() {
  fs::remove_all(kDataDir);
  fs::create_directories(kDataDir);
  const std::string dataset = kDataDir + "/lander", observed = kDataDir + "/lander_observed";
  const testing::CommandResult r = Exec(
      "simulate lander --seed 4 --extent-m 16 --posting-m 0.05 --image-size-px 128 "
      "--rings 1 --max-range-m 6 -o " +
      dataset);
  const char* require = std::getenv("TERRANAV_REQUIRE_EGL");
  if (r.code == 4 && !(require && std::string(require) == "1")) {
    std::ofstream(kMarker) << "no-egl";
    return;
  }
  ASSERT_EQ(r.code, 0) << r.out;
  fs::copy(dataset, observed, fs::copy_options::recursive);
  fs::remove(observed + "/truth.json");
  fs::remove_all(observed + "/truth");
  std::ofstream(kMarker) << "ready";
}

// The shared dataset; empty when there is no EGL context to simulate with.
const Data& Dataset() {
  static const Data data = [] {
    if (!fs::exists(kMarker)) SimulateDataset();
    if (Bytes(kMarker) != "ready") return Data{};
    return Data{kDataDir + "/lander", kDataDir + "/lander_observed"};
  }();
  return data;
}

// The ctest fixture that simulates the dataset once (declared first: run by hand, gtest runs it
// before the tests that read it).
TEST(DemCliSetup, SimulatesTheDataset) {
  SimulateDataset();
  if (Bytes(kMarker) != "ready") GTEST_SKIP() << "no EGL context to simulate with";
}

#define REQUIRE_DATASET()                                                                  \
  do {                                                                                     \
    if (Dataset().dataset.empty()) {                                                       \
      GTEST_SKIP() << "no EGL context to simulate with (TERRANAV_REQUIRE_EGL=1 fails it)"; \
    }                                                                                      \
  } while (0)

// Every band of two DEM GeoTIFFs, sample by sample as bits (NaN == NaN).
void ExpectSameBands(const std::string& a, const std::string& b) {
  const terrain::SiteDem x = terrain::ReadSiteDemGeoTiff(a), y = terrain::ReadSiteDemGeoTiff(b);
  ASSERT_EQ(x.grid.width, y.grid.width);
  ASSERT_EQ(x.grid.height, y.grid.height);
  EXPECT_EQ(x.grid.x0_m, y.grid.x0_m);
  EXPECT_EQ(x.grid.y0_m, y.grid.y0_m);
  const std::pair<const Image<float>*, const Image<float>*> bands[] = {{&x.height_m, &y.height_m},
                                                                       {&x.sigma_m, &y.sigma_m},
                                                                       {&x.count, &y.count},
                                                                       {&x.pair, &y.pair}};
  const char* names[] = {"height", "sigma", "count", "pair"};
  for (int k = 0; k < 4; ++k) {
    long long differ = 0;
    for (int r = 0; r < x.grid.height; ++r) {
      for (int c = 0; c < x.grid.width; ++c) {
        const float p = (*bands[k].first)(c, r), q = (*bands[k].second)(c, r);
        differ += std::memcmp(&p, &q, sizeof(float)) != 0;
      }
    }
    EXPECT_EQ(differ, 0) << names[k] << " band: " << differ << " cells differ";
  }
  EXPECT_GT(x.seen_cells(), 100);
}

// The true head, written from the truth in the head-model schema, standing in for the
// calibration's output (the nominal head's 0.5 degree rig error leaves most pixels unmatched at
// this size, which would make the comparisons below weak). It lies outside both datasets.
std::string TrueHeadFile() {
  const Data& d = Dataset();
  static const std::string dir = testing::TempDir();
  const std::string path = dir + "/true_head.json";
  if (!fs::exists(path)) {
    const nlohmann::json truth = nlohmann::json::parse(Bytes(d.dataset + "/truth.json"));
    WriteHeadModelJson(path, HeadModelFromJsonText(truth["head"].dump(), "truth.json (head)"));
  }
  return path;
}

TEST(DemCli, TruthFreeCopyGivesTheSameDemAndMesh) {
  REQUIRE_DATASET();
  const Data& d = Dataset();
  const std::string base = testing::TempDir();
  const std::string with = base + "/out_with", without = base + "/out_without";
  fs::create_directories(with);
  fs::create_directories(without);
  const std::string outputs = " --backend cpu --resolution-m 0.05 --head " + TrueHeadFile();
  auto run = [&](const std::string& dataset, const std::string& out, const std::string& extra) {
    const testing::CommandResult r =
        Exec(extra + "dem " + dataset + " -o " + out + "/dem.tif --mesh " + out +
             "/mesh.obj --ply " + out + "/mesh.ply --hillshade " + out +
             "/hillshade.png --relief " + out + "/relief.png --texture-size-px 512" + outputs);
    EXPECT_EQ(r.code, 0) << r.out;
    // A progress line per stage on stderr (merged into the output here).
    EXPECT_CONTAINS(r.out, "dem: rectified and matched 19 pairs");
    EXPECT_CONTAINS(r.out, "dem: raycast on");
    EXPECT_CONTAINS(r.out, "dem: mesh");
  };
  run(d.dataset, with, "");
  run(d.observed, without, "");
  ExpectSameBands(with + "/dem.tif", without + "/dem.tif");
  EXPECT_TRUE(Bytes(with + "/dem.tif") == Bytes(without + "/dem.tif"));
  for (const char* file :
       {"mesh.obj", "mesh.mtl", "mesh.png", "mesh.ply", "hillshade.png", "relief.png"}) {
    const std::string a = Bytes(with + "/" + file);
    EXPECT_FALSE(a.empty()) << file;
    EXPECT_TRUE(a == Bytes(without + "/" + file)) << file << " differs without the truth";
  }
  // One thread gives the same bands as every core (deterministic reductions).
  const std::string one = base + "/out_one_thread";
  fs::create_directories(one);
  const testing::CommandResult r =
      Exec("--threads 1 dem " + d.observed + " -o " + one + "/dem.tif" + outputs);
  ASSERT_EQ(r.code, 0) << r.out;
  ExpectSameBands(with + "/dem.tif", one + "/dem.tif");
}

TEST(DemCli, TrueAndNominalHeadsBothRun) {
  REQUIRE_DATASET();
  const Data& d = Dataset();
  const std::string out = testing::TempDir() + "/heads";
  fs::create_directories(out);
  fs::copy_file(TrueHeadFile(), out + "/true_head.json");
  const std::string common = " --backend cpu --resolution-m 0.1 --method ";
  for (const char* method : {"vertical-line", "gridding"}) {
    const testing::CommandResult t = Exec("dem " + d.observed + " -o " + out + "/true.tif --head " +
                                          out + "/true_head.json --json" + common + method);
    ASSERT_EQ(t.code, 0) << t.out;
    const testing::CommandResult n =
        Exec("dem " + d.observed + " -o " + out + "/nominal.tif --json" + common + method);
    ASSERT_EQ(n.code, 0) << n.out;
    const terrain::SiteDem a = terrain::ReadSiteDemGeoTiff(out + "/true.tif");
    const terrain::SiteDem b = terrain::ReadSiteDemGeoTiff(out + "/nominal.tif");
    // The simulator's true rig is rotated 0.5 degrees from nominal: rectified with the nominal
    // head, rows are a few pixels apart and fewer pixels match.
    EXPECT_GT(a.seen_cells(), b.seen_cells()) << method;
    // The --json report (stdout's last JSON object): the head used and one entry per pair.
    const std::string& text = t.out;
    const nlohmann::json j = nlohmann::json::parse(text.substr(text.find("{\n")));
    EXPECT_EQ(j["head"], out + "/true_head.json");
    EXPECT_EQ(j["method"], method);
    ASSERT_EQ(j["pairs"].size(), 19u);
    for (const nlohmann::json& p : j["pairs"]) EXPECT_EQ(p["num_disparities"].get<int>() % 16, 0);
    EXPECT_EQ(j["seen_cells"].get<long long>(), a.seen_cells());
  }
}

struct BadCase {
  std::string name, args;
  int code;
  std::vector<std::string> needles;
};

TEST(DemCli, BadInputIsRefusedWithItsCodeAndNothingIsWritten) {
  REQUIRE_DATASET();
  const Data& d = Dataset();
  const std::string dir = testing::TempDir() + "/bad";
  fs::create_directories(dir + "/out");
  // A dataset with a missing image, one with no pair, a terrain (not lander) dataset.
  const std::string missing = dir + "/missing";
  fs::copy(d.observed, missing, fs::copy_options::recursive);
  fs::remove(missing + "/pairs/r0_s03_left.png");
  const std::string no_pair = dir + "/no_pair";
  fs::create_directories(no_pair);
  nlohmann::json m = nlohmann::json::parse(Bytes(d.observed + "/manifest.json"));
  m["pairs"] = nlohmann::json::array();
  WriteText(no_pair + "/manifest.json", m.dump());
  const std::string terrain = dir + "/terrain";
  ASSERT_EQ(Exec("simulate terrain --seed 1 --extent-m 4 --posting-m 0.1 -o " + terrain).code, 0);
  // Heads: a zero baseline, a quaternion that is not a rotation.
  const nlohmann::json head =
      nlohmann::json::parse(HeadModelToJsonText(ReadDatasetManifest(d.observed).head));
  nlohmann::json zero = head;
  zero["rig"]["right_from_left"]["translation_m"] = {0, 0, 0};
  WriteText(dir + "/head_zero_baseline.json", zero.dump());
  nlohmann::json skew = head;
  skew["head_from_left_camera"]["rotation_wxyz"] = {1, 1, 0, 0};
  WriteText(dir + "/head_not_rotation.json", skew.dump());

  const std::string out = " -o " + dir + "/out/dem.tif";
  const std::string ds = d.observed;
  const std::vector<BadCase> cases = {
      {"missing image",
       "dem " + missing + out,
       3,
       {"manifest.json", "'pairs[3].left.image'", "r0_s03_left.png", "no such file"}},
      {"no pair", "dem " + no_pair + out, 3, {"manifest.json", "'pairs'", "[]"}},
      {"not a lander dataset",
       "dem " + terrain + out,
       2,
       {"manifest.json", "'scenario'", "\"terrain\"", "lander"}},
      {"zero baseline",
       "dem " + ds + out + " --head " + dir + "/head_zero_baseline.json",
       3,
       {"head_zero_baseline.json", "right_from_left.translation_m", "baseline must be > 0"}},
      {"not a rotation",
       "dem " + ds + out + " --head " + dir + "/head_not_rotation.json",
       3,
       {"head_not_rotation.json", "'head_from_left_camera.rotation_wxyz' = [1,1,0,0]",
        "unit quaternion"}},
      {"missing head file",
       "dem " + ds + out + " --head " + dir + "/nothing.json",
       3,
       {"nothing.json"}},
      {"resolution zero", "dem " + ds + out + " --resolution-m 0", 2, {"--resolution-m", "0"}},
      {"resolution nan", "dem " + ds + out + " --resolution-m nan", 2, {"--resolution-m", "nan"}},
      {"a billion cells",
       "dem " + ds + out + " --bounds-m -316.3,-316.3,316.3,316.3",
       2,
       {"--bounds-m -316.3,-316.3,316.3,316.3", "31631x31631", "1.00052e+09 cells",
        "more than the limit of 67108864", "--max-cells"}},
      {"bounds malformed", "dem " + ds + out + " --bounds-m 1,2,3", 2, {"--bounds-m=1,2,3"}},
      {"bounds empty",
       "dem " + ds + out + " --bounds-m 1,2,1,3",
       2,
       {"--bounds-m=1,2,1,3", "empty"}},
      {"method unknown", "dem " + ds + out + " --method kriging", 2, {"--method=kriging"}},
      {"backend unknown", "dem " + ds + out + " --backend gpu", 2, {"--backend", "gpu"}},
      {"output extension", "dem " + ds + " -o " + dir + "/out/dem.png", 2, {"-o", "dem.png"}},
      {"output is an input",
       "dem " + ds + out + " --hillshade " + ds + "/pairs/r0_s00_left.png",
       2,
       {"--hillshade", "r0_s00_left.png"}},
      {"mesh folder missing",
       "dem " + ds + out + " --mesh " + dir + "/no/such/mesh.obj",
       2,
       {"--mesh", "no/such"}},
  };
  for (const BadCase& c : cases) {
    const testing::CommandResult r = Exec(c.args);
    EXPECT_EQ(r.code, c.code) << c.name << ": " << r.out;
    for (const std::string& needle : c.needles)
      EXPECT_NE(r.out.find(needle), std::string::npos)
          << c.name << ": '" << needle << "' not in " << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << c.name << ": " << r.out;
    EXPECT_TRUE(fs::is_empty(dir + "/out")) << c.name << ": a file was left behind";
  }
  // An existing output stays as it was when a run fails after the work began: a head calibrated
  // for 64 px images meets the first 128 px image.
  nlohmann::json small = head;
  for (const char* side : {"left", "right"}) {
    nlohmann::json& cam = small["rig"][side];
    cam["width"] = cam["height"] = 64;
    cam["fx"] = cam["fy"] = cam["fx"].get<double>() / 2;
    cam["cx"] = cam["cy"] = 31.5;
  }
  WriteText(dir + "/head_64px.json", small.dump());
  const std::string keep = dir + "/keep.tif";
  WriteText(keep, "previous");
  const testing::CommandResult r =
      Exec("dem " + ds + " -o " + keep + " --head " + dir + "/head_64px.json");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_CONTAINS(r.out,
                  "r0_s00_left.png: 128x128 px, but the head model's rig is calibrated "
                  "for 64x64");
  EXPECT_EQ(Bytes(keep), "previous");
  for (const auto& entry : fs::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".keep.tmp"), std::string::npos)
        << entry.path();
}

}  // namespace
}  // namespace terranav
