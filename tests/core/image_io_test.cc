#include "terranav/core/image_io.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "terranav/core/opencv.h"
#include "testing/data.h"
#include "testing/images.h"

namespace terranav {
namespace {

namespace fs = std::filesystem;

bool NoTempFiles(const std::string& dir) {
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().string().find(".tmp-") != std::string::npos) return false;
  }
  return true;
}

TEST(ImageIo, PngRoundTripGreyAndColour) {
  const std::string dir = testing::TempDir();
  const Image<uint8_t> grey = testing::RandomImage<uint8_t>(31, 17, 1);
  WriteImage(dir + "/g.png", grey);
  EXPECT_TRUE(testing::ImagesEqual<uint8_t>(grey, ReadGray8(dir + "/g.png")));
  const Image<uint8_t> bgr = testing::RandomImage<uint8_t>(9, 5, 2, 0, 255, -1, 3);
  WriteImage(dir + "/c.png", bgr);
  const Image<uint8_t> back = ReadImage8(dir + "/c.png");
  EXPECT_EQ(back.channels(), 3);
  EXPECT_TRUE(testing::ImagesEqual<uint8_t>(bgr, back));
  EXPECT_TRUE(NoTempFiles(dir));
}

TEST(ImageIo, ColourAnd16BitConvertToGrey) {
  const std::string dir = testing::TempDir();
  cv::Mat m16(4, 4, CV_16UC1, cv::Scalar(257 * 200));
  cv::imwrite(dir + "/w.png", m16);
  const Image<uint8_t> g = ReadGray8(dir + "/w.png");
  EXPECT_EQ(g(2, 2), 200);
  cv::Mat bgr(2, 2, CV_8UC3, cv::Scalar(255, 0, 0));  // pure blue
  cv::imwrite(dir + "/b.png", bgr);
  EXPECT_EQ(ReadGray8(dir + "/b.png")(0, 0), 29);  // 0.114 * 255, OpenCV's weights
}

// PFM as Middlebury defines it: "Pf", width height, negative scale = little-endian, bottom row
// first.
TEST(ImageIo, PfmLayoutIsMiddleburys) {
  const std::string dir = testing::TempDir();
  Image<float> img(3, 2);
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 3; ++x) img(x, y) = static_cast<float>(10 * y + x);
  img(1, 1) = std::numeric_limits<float>::infinity();
  WritePfm(dir + "/d.pfm", img);
  const std::string bytes = ReadFileToString(dir + "/d.pfm");
  ASSERT_EQ(bytes.substr(0, 10), "Pf\n3 2\n-1\n");
  float first;
  std::memcpy(&first, bytes.data() + 10, 4);
  EXPECT_EQ(first, 10.0f);  // bottom row (y = 1) comes first
  const Image<float> back = ReadPfm(dir + "/d.pfm");
  EXPECT_TRUE(testing::ImagesEqual<float>(img, back));
  // A big-endian file (positive scale) reads the same values.
  std::string be = "Pf\n1 1\n1.0\n";
  const uint32_t u = 0x40490fdb;  // 3.1415927f
  be += std::string{char(u >> 24), char((u >> 16) & 0xff), char((u >> 8) & 0xff), char(u & 0xff)};
  WriteFileAtomic(dir + "/be.pfm", be);
  EXPECT_FLOAT_EQ(ReadPfm(dir + "/be.pfm")(0, 0), 3.1415927f);
}

TEST(ImageIo, PfmRejectsBadFiles) {
  const std::string dir = testing::TempDir();
  WriteFileAtomic(dir + "/bad.pfm", "P6\n1 1\n255\nxxx");
  EXPECT_THROW(ReadPfm(dir + "/bad.pfm"), IoError);
  WriteFileAtomic(dir + "/short.pfm", "Pf\n4 4\n-1\n0000");
  try {
    ReadPfm(dir + "/short.pfm");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("short.pfm: truncated PFM"), std::string::npos)
        << e.what();
  }
  WriteFileAtomic(dir + "/neg.pfm", "Pf\n-4 4\n-1\n");
  EXPECT_THROW(ReadPfm(dir + "/neg.pfm"), IoError);
}

TEST(ImageIo, FloatTiffRoundTrip) {
  const std::string dir = testing::TempDir();
  const Image<float> img = testing::RandomImage<float>(13, 7, 5, -1000.0f, 1000.0f);
  WriteFloatTiff(dir + "/h.tif", img);
  EXPECT_TRUE(testing::ImagesEqual<float>(img, ReadFloatTiff(dir + "/h.tif")));
  EXPECT_THROW(ReadFloatTiff(dir + "/missing.tif"), IoError);
  WriteImage(dir + "/u8.tif", testing::RandomImage<uint8_t>(4, 4, 1));
  EXPECT_THROW(ReadFloatTiff(dir + "/u8.tif"), IoError);
}

TEST(ImageIo, UnreadableAndUnwritable) {
  const std::string dir = testing::TempDir();
  WriteFileAtomic(dir + "/junk.png", "this is not a png");
  try {
    ReadGray8(dir + "/junk.png");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.png: unreadable"), std::string::npos) << e.what();
  }
  EXPECT_THROW(ReadGray8(dir + "/none.png"), IoError);
  const Image<uint8_t> img(4, 4);
  EXPECT_THROW(WriteImage(dir + "/x.bmpx", img), IoError);
  EXPECT_THROW(WriteImage("/nonexistent-dir/x.png", img), IoError);
  EXPECT_FALSE(fs::exists(dir + "/x.bmpx"));
  EXPECT_TRUE(NoTempFiles(dir));
}

}  // namespace
}  // namespace terranav
