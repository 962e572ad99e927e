// OutputTransaction: outputs appear only at Commit(), a failure leaves no new file and every
// previous output intact, and an output that is an input (by path, inode or folder) is refused.
#include "terranav/core/output_transaction.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

class OutputTransactionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("tn_txn_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string P(const std::string& name) const { return (dir_ / name).string(); }
  static void Write(const std::string& path, const std::string& text) {
    std::ofstream(path, std::ios::binary) << text;
  }
  static std::string Read(const std::string& path) { return ReadFileToString(path); }
  // Every entry of the test folder, recursively (to prove nothing new was left behind).
  std::vector<std::string> Listing() const {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      out.push_back(fs::relative(e.path(), dir_).string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

TEST_F(OutputTransactionTest, FilesAppearOnlyAtCommit) {
  Write(P("old.csv"), "previous");
  OutputTransaction t;
  const std::string a = t.AddFile(P("old.csv"), "-o");
  const std::string b = t.AddFile(P("new.png"), "--png", ImageWriteExtensions());
  EXPECT_EQ(fs::path(a).parent_path(), dir_);
  EXPECT_EQ(fs::path(b).extension(), ".png");  // writers choose the format by extension
  EXPECT_NE(fs::path(b).filename().string().front(), 'n');  // a hidden temporary name
  Write(a, "fresh");
  Write(b, "png bytes");
  EXPECT_EQ(Read(P("old.csv")), "previous");
  EXPECT_FALSE(fs::exists(P("new.png")));
  t.Commit();
  EXPECT_EQ(Read(P("old.csv")), "fresh");
  EXPECT_EQ(Read(P("new.png")), "png bytes");
  EXPECT_EQ(Listing(), (std::vector<std::string>{"new.png", "old.csv"}));
}

TEST_F(OutputTransactionTest, FailureBeforeCommitLeavesNothingNew) {
  Write(P("old.csv"), "previous");
  const std::vector<std::string> before = Listing();
  {
    OutputTransaction t;
    Write(t.AddFile(P("old.csv"), "-o"), "half");
    Write(t.AddFile(P("other.pfm"), "--right-disparity", {".pfm"}), "half");
    fs::create_directory(t.AddFolder(P("pyr"), "-o", "index.json") + "/sub");
  }  // no Commit: as when a later step throws
  EXPECT_EQ(Listing(), before);
  EXPECT_EQ(Read(P("old.csv")), "previous");
}

TEST_F(OutputTransactionTest, CommitRefusesAnUnwrittenOutputAndReplacesNothing) {
  Write(P("a.csv"), "previous a");
  OutputTransaction t;
  Write(t.AddFile(P("a.csv"), "-o"), "new a");
  t.AddFile(P("b.csv"), "--csv");  // never written
  EXPECT_THROW(t.Commit(), IoError);
  EXPECT_EQ(Read(P("a.csv")), "previous a");
}

TEST_F(OutputTransactionTest, RefusesBadPathsBeforeAnyWork) {
  fs::create_directory(P("folder"));
  OutputTransaction t;
  EXPECT_THROW(t.AddFile(P("folder"), "--points"), InvalidArgument);
  EXPECT_THROW(t.AddFile(P("missing/x.png"), "--mask"), InvalidArgument);
  EXPECT_THROW(t.AddFile(P("x.gif"), "--png", ImageWriteExtensions()), InvalidArgument);
  EXPECT_THROW(t.AddFile(P("x.xyz"), "--png", ImageWriteExtensions()), InvalidArgument);
  EXPECT_THROW(t.AddFile("", "-o"), InvalidArgument);
  EXPECT_NO_THROW(t.AddFile(P("X.PNG"), "--png", ImageWriteExtensions()));  // case-insensitive
  try {
    t.AddFile(P("y.gif"), "--png", ImageWriteExtensions());
    FAIL();
  } catch (const InvalidArgument& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("--png"), std::string::npos) << m;
    EXPECT_NE(m.find("y.gif"), std::string::npos) << m;
    EXPECT_NE(m.find(".gif"), std::string::npos) << m;
  }
  EXPECT_EQ(Listing(), std::vector<std::string>{"folder"});
}

TEST_F(OutputTransactionTest, RefusesAnOutputThatIsAnInput) {
  Write(P("l.png"), "left");
  fs::create_hard_link(P("l.png"), P("link.png"));
  fs::create_directory(P("sub"));
  OutputTransaction t;
  t.AddInput(P("l.png"), "left image");
  EXPECT_THROW(t.AddFile(P("l.png"), "-o"), InvalidArgument);
  EXPECT_THROW(t.AddFile(P("sub/../l.png"), "-o"), InvalidArgument);              // the same path
  EXPECT_THROW(t.AddFile(P("link.png"), "-o"), InvalidArgument);                  // the same inode
  EXPECT_THROW(t.AddFolder(dir_.string(), "-o", "index.json"), InvalidArgument);  // holds it
  EXPECT_NO_THROW(t.AddFile(P("other.png"), "-o"));
  EXPECT_EQ(Read(P("l.png")), "left");
}

TEST_F(OutputTransactionTest, RefusesToOverwriteAFileOfAnInputFolder) {
  fs::create_directory(P("tiles"));
  Write(P("tiles/index.json"), "{}");
  OutputTransaction t;
  t.AddInput(P("tiles"), "--tiles");
  EXPECT_THROW(t.AddFile(P("tiles/index.json"), "-o"), InvalidArgument);
  EXPECT_THROW(t.AddFolder(P("tiles"), "-o", "index.json"), InvalidArgument);
  EXPECT_NO_THROW(t.AddFile(P("tiles/profile.csv"), "-o"));  // a new file beside them
}

TEST_F(OutputTransactionTest, RefusesTwoOutputsOnOnePath) {
  OutputTransaction t;
  t.AddFile(P("d.pfm"), "-o");
  EXPECT_THROW(t.AddFile(P("d.pfm"), "--right-disparity"), InvalidArgument);
  t.AddFolder(P("rect"), "--rectified", "rig_rectified.json");
  EXPECT_THROW(t.AddFile(P("rect/x.png"), "--png"), InvalidArgument);
}

TEST_F(OutputTransactionTest, FolderIsSwappedWholeAtCommit) {
  fs::create_directory(P("pyr"));
  Write(P("pyr/index.json"), "old index");
  Write(P("pyr/level_3.tif"), "old level");  // a level the new version does not have
  {
    OutputTransaction t;
    const std::string tmp = t.AddFolder(P("pyr"), "-o", "index.json");
    EXPECT_TRUE(fs::is_directory(tmp));
    EXPECT_TRUE(fs::is_empty(tmp));
    Write(tmp + "/index.json", "new index");
    Write(tmp + "/level_0.tif", "new level");
    EXPECT_EQ(Read(P("pyr/index.json")), "old index");
    t.Commit();
  }
  EXPECT_EQ(Read(P("pyr/index.json")), "new index");
  EXPECT_EQ(Listing(), (std::vector<std::string>{"pyr", "pyr/index.json", "pyr/level_0.tif"}));
}

TEST_F(OutputTransactionTest, FailedFolderBuildKeepsThePreviousVersion) {
  fs::create_directory(P("pyr"));
  Write(P("pyr/index.json"), "old index");
  const std::vector<std::string> before = Listing();
  {
    OutputTransaction t;
    Write(t.AddFolder(P("pyr"), "-o", "index.json") + "/level_0.tif", "NaN everywhere");
  }
  EXPECT_EQ(Listing(), before);
  EXPECT_EQ(Read(P("pyr/index.json")), "old index");
  {
    OutputTransaction t;  // a fresh folder that fails leaves no half folder
    Write(t.AddFolder(P("fresh"), "-o", "index.json") + "/level_0.tif", "x");
  }
  EXPECT_EQ(Listing(), before);
}

TEST_F(OutputTransactionTest, RefusesToReplaceAFolderOfAnotherKind) {
  fs::create_directory(P("photos"));
  Write(P("photos/holiday.jpg"), "precious");
  Write(P("afile"), "x");
  OutputTransaction t;
  EXPECT_THROW(t.AddFolder(P("photos"), "-o", "index.json"), InvalidArgument);
  EXPECT_THROW(t.AddFolder(P("afile"), "--rectified", "rig_rectified.json"), InvalidArgument);
  EXPECT_THROW(t.AddFolder(P("afile/sub"), "-o", "index.json"), InvalidArgument);
  fs::create_directory(P("empty"));
  EXPECT_NO_THROW(t.AddFolder(P("empty/"), "-o", "index.json"));
  EXPECT_EQ(Read(P("photos/holiday.jpg")), "precious");
}

TEST_F(OutputTransactionTest, FolderOutputMakesItsParentsAndRemovesThemOnFailure) {
  {
    OutputTransaction t;
    Write(t.AddFolder(P("a/b/ds"), "-o", "manifest.json") + "/manifest.json", "m");
    EXPECT_TRUE(fs::is_directory(P("a/b")));
  }
  EXPECT_TRUE(Listing().empty());
  OutputTransaction t;
  Write(t.AddFolder(P("a/b/ds"), "-o", "manifest.json") + "/manifest.json", "m");
  t.Commit();
  EXPECT_EQ(Read(P("a/b/ds/manifest.json")), "m");
  EXPECT_EQ(Listing(), (std::vector<std::string>{"a", "a/b", "a/b/ds", "a/b/ds/manifest.json"}));
}

TEST(PathIsWithin, ComparesWholeComponents) {
  EXPECT_TRUE(PathIsWithin("/a/b/c", "/a/b"));
  EXPECT_TRUE(PathIsWithin("/a/b", "/a/b"));
  EXPECT_TRUE(PathIsWithin("/a/b/c", "/a/b/"));
  EXPECT_FALSE(PathIsWithin("/a/bc", "/a/b"));
  EXPECT_FALSE(PathIsWithin("/a", "/a/b"));
}

}  // namespace
}  // namespace terranav
