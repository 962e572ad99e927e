// Bad input through the CLI, one class at a time (README.md "Errors, exit codes and limits"):
// each refused run must exit with its code, print one line naming the file or flag, the field
// and the value, create no file (temporaries included) and leave every input and previous
// output byte-identical (a checksum of every file in the work folder before and after). Each
// group also runs its command once on good input, so that a refusal cannot come from a broken
// fixture. Tiny inputs: the whole suite takes a few seconds of CPU.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "terrain/synthetic_dem.h"
#include "terranav/core/image_io.h"
#include "testing/data.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;
using CliRun = testing::CommandResult;

class BadInputCli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        testing::TempDir() + "/" + ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(dir_);
    // A textured pair with a 4 px shift, and a view with sky above ground.
    Image<uint8_t> l(64, 40), r(64, 40), v(64, 40);
    uint32_t s = 12345;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 64; ++x) {
        s = s * 1664525u + 1013904223u;
        l(x, y) = static_cast<uint8_t>(s >> 24);
        v(x, y) = static_cast<uint8_t>(y < 15 ? 200 : 60 + (s >> 27));
      }
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 64; ++x) r(x, y) = l((x + 4) % 64, y);
    WriteImage(P("l.png"), l);
    WriteImage(P("r.png"), r);
    WriteImage(P("v.png"), v);
    // A 2 km DEM at 20 m posts in UTM 10N, the same without a CRS, and one with no data at all.
    testing::PostGrid g = testing::CentredGrid(1000, 20);
    const Image<float> h =
        testing::SampleHeights(g, [](double x, double y) { return 100 + 0.05 * x + 0.02 * y; });
    testing::WriteDemTiff(P("d.tif"), g, h, 32610, 560000, 5120000);
    testing::WriteDemTiff(P("nocrs.tif"), g, h, 0, 560000, 5120000);
    testing::WriteDemTiff(P("nodata.tif"), g, Image<float>(g.width, g.height, 1, std::nanf("")),
                          32610, 560000, 5120000);
    Camera("cam.json", "1050", "1050", "32", "0");
  }

  std::string P(const std::string& name) const { return dir_ + "/" + name; }
  // A 64x48 camera JSON with the given fx, fy, cx and k1 (as text: "1e400" stays unparsed).
  void Camera(const std::string& name, const std::string& fx, const std::string& fy,
              const std::string& cx, const std::string& k1) const {
    std::ofstream(P(name)) << "{\"width\": 64, \"height\": 48, \"fx\": " << fx << ", \"fy\": " << fy
                           << ", \"cx\": " << cx << ", \"cy\": 24, \"distortion\": {\"k1\": " << k1
                           << "}}\n";
  }
  // A rig for the 64x40 pair with the given left fx, cx, k1 and translation.
  void Rig(const std::string& name, const std::string& fx, const std::string& cx,
           const std::string& k1, const std::string& t = "[-0.3, 0, 0]") const {
    std::ofstream(P(name)) << "{\"left\": {\"width\": 64, \"height\": 40, \"fx\": " << fx
                           << ", \"fy\": 60, \"cx\": " << cx
                           << ", \"cy\": 20, \"distortion\": {\"k1\": " << k1 << "}},"
                           << " \"right\": {\"width\": 64, \"height\": 40, \"fx\": 60, \"fy\": 60, "
                              "\"cx\": 32, \"cy\": 20},"
                           << " \"right_from_left\": {\"rotation_wxyz\": [1, 0, 0, 0], "
                              "\"translation_m\": "
                           << t << "}}\n";
  }

  // Every file under the work folder (hidden temporaries included) with a checksum of its bytes.
  std::map<std::string, size_t> Snapshot() const {
    std::map<std::string, size_t> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_)) {
      const std::string rel = fs::relative(e.path(), dir_).string();
      out[rel] =
          e.is_regular_file() ? std::hash<std::string>{}(ReadFileToString(e.path())) : size_t{0};
    }
    return out;
  }

  CliRun Run(const std::string& args) const {
    return testing::RunCommand("cd " + dir_ + " && " + TERRANAV_CLI + " " + args);
  }

  // The run is refused with `code`, one line that holds every piece of `names`, and the work
  // folder is exactly as before.
  void ExpectRefused(const std::string& args, int code, const std::vector<std::string>& names) {
    SCOPED_TRACE(args);
    const std::map<std::string, size_t> before = Snapshot();
    const CliRun r = Run(args);
    EXPECT_EQ(r.code, code) << r.out;
    // The message is one line of its own: the only one that starts "terranav: " (log lines
    // start "terranav info"; progress lines are the command's own).
    std::vector<std::string> messages;
    std::istringstream lines(r.out);
    for (std::string line; std::getline(lines, line);)
      if (line.rfind("terranav: ", 0) == 0) messages.push_back(line);
    ASSERT_EQ(messages.size(), 1u) << r.out;
    for (const std::string& n : names) EXPECT_NE(messages[0].find(n), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find("internal error"), std::string::npos) << r.out;
    const std::map<std::string, size_t> after = Snapshot();
    EXPECT_TRUE(after == before) << "the work folder changed: " << Listing(before) << " -> "
                                 << Listing(after);
  }
  static std::string Listing(const std::map<std::string, size_t>& m) {
    std::string s;
    for (const auto& [k, v] : m) s += k + ":" + std::to_string(v % 10000) + " ";
    return s;
  }
  void ExpectOk(const std::string& args) const {
    const CliRun r = Run(args);
    ASSERT_EQ(r.code, 0) << args << "\n" << r.out;
  }

  std::string dir_;
};

// Defect class 1: NaN or infinite angles, and cameras that overflow (fx = 1e20, k1 = 1e300),
// once crashed horizon render in CurveFromProfile.
TEST_F(BadInputCli, HorizonRenderRefusesNonFiniteAnglesAndAbsurdCameras) {
  const std::string at = "horizon render --dem d.tif --at 560000,5120000 --camera cam.json ";
  ExpectOk(at + "-o ok.csv --backend cpu");
  fs::remove(P("ok.csv"));
  ExpectRefused(at + "-o c.csv --pitch-deg nan", 2, {"--pitch-deg", "nan"});
  ExpectRefused(at + "-o c.csv --roll-deg inf", 2, {"--roll-deg", "inf"});
  ExpectRefused(at + "-o c.csv --azimuth-deg -nan", 2, {"--azimuth-deg", "nan"});
  ExpectRefused(at + "-o c.csv --pitch-deg nan --method raster", 2, {"--pitch-deg", "nan"});
  Camera("cam_fx.json", "1e20", "1e20", "32", "0");
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 --camera cam_fx.json -o c.csv", 3,
                {"cam_fx.json", "fx", "1e+20"});
  Camera("cam_k1.json", "60", "60", "32", "1e300");
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 --camera cam_k1.json -o c.csv", 3,
                {"cam_k1.json", "k1=1e+300"});
}

// Defect class 2: a failed run into an existing pyramid or dataset keeps the previous version
// whole, and a failed fresh build leaves no folder.
TEST_F(BadInputCli, FailedBuildsLeaveThePreviousVersionIntact) {
  ExpectOk("tiles build d.tif -o pyr --tile-size-posts 16");
  ASSERT_TRUE(fs::exists(P("pyr/index.json")));
  ExpectRefused("tiles build nodata.tif -o pyr --tile-size-posts 16", 2,
                {"nodata.tif", "no valid height"});
  ExpectRefused("tiles build nodata.tif -o fresh --tile-size-posts 16", 2, {"nodata.tif"});
  // A dataset, then a traverse that fails after its terrain is made (the default path leaves a
  // 4 m terrain): the previous dataset stays as it was.
  ExpectOk("simulate terrain -o ds --extent-m 4 --posting-m 0.1");
  ASSERT_TRUE(fs::exists(P("ds/manifest.json")));
  ExpectRefused("simulate traverse -o ds --extent-m 4 --posting-m 0.1", 2, {"impossible path"});
  ExpectRefused("simulate traverse -o ds --width-px 100000", 2, {"--width-px", "100000"});
  // A folder that is not a previous output of the command is never replaced.
  fs::create_directory(P("photos"));
  std::ofstream(P("photos/holiday.jpg")) << "precious";
  ExpectRefused("tiles build d.tif -o photos", 2, {"photos", "index.json"});
}

// Defect class 3: every path and extension is checked before any work, with exit 2, and the
// earlier outputs of a refused run are not left behind.
TEST_F(BadInputCli, OutputPathsAndExtensionsAreCheckedFirst) {
  const std::string st = "stereo l.png r.png -o d.pfm --num-disparities 16 --backend cpu ";
  ExpectOk(st + "--png ok.png");
  fs::remove(P("d.pfm"));
  fs::remove(P("ok.png"));
  ExpectRefused(st + "--png p.xyz", 2, {"--png", "p.xyz", ".xyz"});
  ExpectRefused(st + "--png x.gif", 2, {"--png", "x.gif", ".gif"});
  Rig("rig.json", "60", "32", "0");
  fs::create_directory(P("folder"));
  ExpectRefused(st + "--rig rig.json --points folder", 2, {"--points", "folder", "is a folder"});
  ExpectRefused(st + "--png missing/p.png", 2, {"--png", "missing", "does not exist"});
  ExpectRefused("horizon detect v.png -o c.csv --png missing/x.png", 2, {"--png", "missing"});
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 -o c.csv --png x.gif", 2,
                {"--png", ".gif"});
}

// Defect class 4: an output that is an input is refused (by path, inode or folder).
TEST_F(BadInputCli, AnOutputThatIsAnInputIsRefused) {
  ExpectRefused("horizon detect v.png -o v.png", 2, {"-o", "v.png", "input"});
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --png l.png", 2,
                {"--png", "l.png", "input"});
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 -o d.tif", 2,
                {"-o", "d.tif", "input"});
  ExpectOk("tiles build d.tif -o pyr --tile-size-posts 16");
  ExpectRefused("tiles build pyr/level_0.tif -o pyr", 2, {"pyr", "level_0.tif", "input"});
  ExpectRefused("horizon render --tiles pyr --at 560000,5120000 -o pyr/index.json", 2,
                {"index.json", "input folder"});
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --right-disparity d.pfm", 2,
                {"--right-disparity", "d.pfm", "also the output"});
}

// Defect class 5: work sizes are stated and checked before any work.
TEST_F(BadInputCli, WorkLimitsAreCheckedUpFront) {
  ExpectRefused("tiles build d.tif -o pyr --resolution-m 0.001", 2,
                {"posts", "over the limit of 268435456", "--max-posts"});
  ExpectRefused("simulate traverse -o ds --speed-mps 1e-9", 2, {"frames", "max_frames=1000"});
  ExpectRefused("stereo l.png r.png -o d.pfm --max-cells 1000", 2,
                {"l.png", "327680", "--max-cells"});
  ExpectRefused(
      "horizon render --dem d.tif --at 560000,5120000 -o c.csv --azimuth-step-deg "
      "0.001 --max-samples 1000",
      2, {"360000", "--max-samples"});
}

// Defect class 6: what used to be silently wrong with exit 0.
TEST_F(BadInputCli, SilentlyWrongInputsAreErrors) {
  ExpectRefused("horizon detect v.png -o c.csv --camera cam.json --azimuth-deg nan", 2,
                {"--azimuth-deg", "nan"});
  ExpectRefused("horizon detect v.png -o c.csv --azimuth-deg 10", 2, {"--azimuth-deg", "--camera"});
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 -o c.csv --azimuth-deg 10", 2,
                {"--azimuth-deg", "--camera"});
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --max-range-m 5", 2,
                {"--max-range-m", "--points"});
  ExpectRefused("simulate terrain -o ds --lon-deg 10", 2, {"--lon-deg", "--dem"});
  ExpectOk("horizon view v.png -o view.png --sky constant --sky-grey-dn 100");
  ExpectRefused("horizon view v.png -o view2.png --sky-grey-dn 100", 2,
                {"--sky-grey-dn", "--sky constant"});
  const std::string st = "stereo l.png r.png -o d.pfm --num-disparities 16 --rig ";
  Rig("rig_fx.json", "1e308", "32", "0");
  ExpectRefused(st + "rig_fx.json", 3, {"rig_fx.json", "left.fx", "1e+308"});
  Rig("rig_k1.json", "60", "32", "1e6");
  ExpectRefused(st + "rig_k1.json", 3, {"rig_k1.json", "k1=1e+06"});
  Rig("rig_cx.json", "60", "1e9", "0");
  ExpectRefused(st + "rig_cx.json", 3, {"rig_cx.json", "left.cx", "1e+09"});
  ExpectRefused("simulate terrain -o ds --noise-dn nan", 2, {"--noise-dn", "nan"});
  ExpectRefused("simulate terrain -o ds --noise-dn -5", 2, {"--noise-dn", "-5"});
  ExpectRefused("simulate terrain -o ds --seed -1", 2, {"--seed", "-1"});
  ExpectRefused("simulate traverse -o ds --path-xy-m '0,0,0;1,1,1'", 2, {"--path-xy-m", "0,0,0"});
  ExpectRefused("simulate traverse -o ds --path-xy-m ''", 2, {"--path-xy-m", "empty"});
  ExpectRefused("horizon render --dem nocrs.tif --at 560000,5120000 -o c.csv", 2,
                {"nocrs.tif", "no CRS"});
}

// Defect class 7: errors that used to be "internal error" with exit 1.
TEST_F(BadInputCli, FormerInternalErrorsNameTheirCause) {
  Rig("rig.json", "60", "32", "0");
  std::ofstream(P("afile")) << "x";
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --rig rig.json --rectified afile",
                2, {"--rectified", "afile", "is a file"});
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 -o c.csv --host-budget-mib 1e300",
                2, {"--host-budget-mib", "1e300"});
}

// Defect class 8: messages that misled.
TEST_F(BadInputCli, MessagesNameTheFileAndTheFlag) {
  Rig("rig_tiny.json", "1e-300", "32", "0");
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --rig rig_tiny.json", 3,
                {"rig_tiny.json", "left.fx", "1e-300"});
  Rig("rig_fwd.json", "60", "32", "0", "[0, 0, -0.3]");
  ExpectRefused("stereo l.png r.png -o d.pfm --num-disparities 16 --rig rig_fwd.json", 2,
                {"--rig rig_fwd.json", "forward"});
  ExpectRefused("horizon render --dem d.tif --at 560000,5120000 -o c.csv --max-range-m 1e12", 2,
                {"--max-range-m", "1e12"});
  ExpectRefused("simulate lander -o ds --max-range-m 1e12", 2, {"--max-range-m", "1e12"});
  ExpectRefused("bogus", 2, {"unknown command 'bogus'", "stereo"});
  ExpectRefused("tiles bogus", 2, {"unknown command 'bogus'", "build"});
}

}  // namespace
}  // namespace terranav
