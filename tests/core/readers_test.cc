// The readers of untrusted bytes at their limits (README.md, "Limits on input files"): numbers
// beyond double's range in JSON, image headers that claim more than the file holds or more than the
// stated limits, truncated files. Each case is refused with an IoError naming the file before
// anything large is allocated. The inputs the fuzzers found (tests/fuzz) are here too.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "testing/data.h"
#include "testing/expect.h"

namespace terranav {
namespace {

template <typename F>
std::string IoErrorOf(F&& f) {
  try {
    f();
  } catch (const IoError& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not an IoError: ") + e.what();
  }
  return "no error";
}

const char* kRig =
    R"({"left": {"width": 64, "height": 48, "fx": FX, "fy": 50, "cx": 31.5, "cy": 23.5},
        "right": {"width": 64, "height": 48, "fx": 50, "fy": 50, "cx": 31.5, "cy": 23.5},
        "right_from_left": {"rotation_wxyz": [1, 0, 0, 0], "translation_m": [-0.3, 0, 0]}})";

std::string RigWithFx(const std::string& fx) {
  const std::string rig = kRig;
  const size_t at = rig.find("FX");
  return rig.substr(0, at).append(fx).append(rig.substr(at + 2));
}

// nlohmann-json throws out_of_range (not parse_error) for 1e400; it used to escape every
// reader as "internal error" naming no file.
TEST(JsonReaders, NumberBeyondDoubleNamesFileAndField) {
  EXPECT_NO_THROW(RigFromJsonText(RigWithFx("50"), "rig.json"));
  const std::string e = IoErrorOf([] { RigFromJsonText(RigWithFx("1e400"), "rig.json"); });
  EXPECT_CONTAINS(e, "rig.json: field 'left.fx'");
  EXPECT_CONTAINS(e, "1e400");
  const std::string c = IoErrorOf([] {
    CameraFromJsonText(R"({"width": 4, "height": 4, "fx": 1, "fy": 1, "cx": -1e999, "cy": 0})",
                       "cam.json");
  });
  EXPECT_CONTAINS(c, "cam.json: field 'cx'");
  // Inside an array: the element's index.
  const std::string a = IoErrorOf(
      [] { ParseJsonText(R"({"levels": [{"a": 1}, {"size_posts": [3, 1e500]}]})", "index.json"); });
  EXPECT_CONTAINS(a, "index.json: field 'levels[1].size_posts[1]'");
  // A syntax error names the byte and the field being read.
  const std::string s = IoErrorOf([] { ParseJsonText(R"({"left": {"fx": 5,, }})", "r.json"); });
  EXPECT_CONTAINS(s, "r.json: malformed JSON at byte");
  EXPECT_CONTAINS(s, "left.fx");
}

TEST(JsonReaders, DatasetManifestNumberBeyondDouble) {
  const std::string dir = testing::TempDir();
  const std::string text = R"({"format": "terranav-sim-dataset", "schema_version": 2,
      "scenario": "terrain", "site_frame": {"definition": "d", "crs_wkt": "",
      "body_radius_m": 1e400}})";
  const std::string e =
      IoErrorOf([&] { DatasetManifestFromJsonText(text, dir + "/manifest.json", dir); });
  EXPECT_CONTAINS(e, "manifest.json: field 'site_frame.body_radius_m'");
}

// A PFM header claiming 30000 x 30000 used to be decoded by OpenCV (through ReadGray8) into
// 3.6 GB before failing; now the header is checked against the stated limits and then against
// the file's length before anything is decoded.
TEST(ImageReaders, PfmHeaderBeyondTheFileIsRefusedBeforeDecoding) {
  const std::string dir = testing::TempDir();
  WriteFileAtomic(dir + "/big.pfm", "Pf\n30000 30000\n-1\n" + std::string(64, '\0'));
  WriteFileAtomic(dir + "/short.pfm", "Pf\n10000 10000\n-1\n" + std::string(64, '\0'));
  for (const auto& read :
       {+[](const std::string& p) { ReadGray8(p); }, +[](const std::string& p) { ReadPfm(p); }}) {
    EXPECT_CONTAINS(IoErrorOf([&] { read(dir + "/big.pfm"); }),
                    "big.pfm: PFM of 30000x30000 px x 1 channels would decode to 3433.23 MiB, "
                    "more than the limit of 1024 MiB");
    EXPECT_CONTAINS(IoErrorOf([&] { read(dir + "/short.pfm"); }),
                    "short.pfm: truncated PFM (10000x10000 px needs 4e+08 bytes of samples, the "
                    "file holds 64)");
  }
  const std::string wide = "Pf\n2000000 1\n-1\n" + std::string(64, '\0');
  EXPECT_CONTAINS(IoErrorOf([&] { DecodePfm(wide, "wide.pfm"); }),
                  "wide.pfm: PFM header size 2000000x1 px: each side must be in [1, 1048576]");
}

// Found by fuzz_pfm (tests/fuzz): a NUL inside a header number ("2\0\0Pf") was read as 2 by
// the size check and differently by the sample reader, whose offset then wrapped below the
// buffer (undefined behaviour under UBSan). The header is now parsed once, NULs refused.
TEST(ImageReaders, FuzzPfmNulInsideHeaderNumber) {
  const std::string crash =
      std::string("Pf\n2\0\0Pf\n2\0", 12) + "66666\n" + std::string(48, '6');  // 66 bytes
  EXPECT_CONTAINS(IoErrorOf([&] { DecodePfm(crash, "crash.pfm"); }),
                  "crash.pfm: bad PFM header width '2??Pf'");
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(crash, "crash.pfm"); }), "crash.pfm: bad PFM");
  // A scale that is not a number is refused by the one header parser too.
  EXPECT_CONTAINS(IoErrorOf([&] { DecodePfm("Pf\n1 1\n-1x\n0000", "s.pfm"); }),
                  "s.pfm: bad PFM header scale '-1x'");
}

TEST(ImageReaders, DecodedSizeLimit) {
  // A PNG header of 40000 x 40000 RGBA: 6 GB decoded, in a file of a few hundred bytes.
  cv::Mat small(8, 8, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  std::vector<uchar> png;
  cv::imencode(".png", small, png);
  std::string bytes(png.begin(), png.end());
  const uint32_t side = 40000;
  const unsigned char be[4] = {uint8_t(side >> 24), uint8_t(side >> 16), uint8_t(side >> 8),
                               uint8_t(side)};
  bytes.replace(16, 4, reinterpret_cast<const char*>(be), 4);
  bytes.replace(20, 4, reinterpret_cast<const char*>(be), 4);
  const std::string e = IoErrorOf([&] { DecodeGray8(bytes, "huge.png"); });
  EXPECT_CONTAINS(e, "huge.png: PNG of 40000x40000 px x 4 channels would decode to");
  EXPECT_CONTAINS(e, "more than the limit of 1024 MiB");
}

std::string Encoded(const char* ext, const cv::Mat& m) {
  std::vector<uchar> buf;
  EXPECT_TRUE(cv::imencode(ext, m, buf));
  return std::string(buf.begin(), buf.end());
}

cv::Mat Texture(int w, int h) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 7 + y * 13) ^ (x * y));
  return m;
}

// libjpeg only warns about a JPEG that breaks off and fills the rest with grey; it used to be
// read as a valid image. A complete one still reads, equal to OpenCV's own decode.
TEST(ImageReaders, TruncatedJpegIsRefused) {
  const cv::Mat m = Texture(64, 48);
  const std::string jpg = Encoded(".jpg", m);
  const Image<uint8_t> whole = DecodeGray8(jpg, "whole.jpg");
  const cv::Mat ref =
      cv::imdecode(std::vector<uchar>(jpg.begin(), jpg.end()), cv::IMREAD_GRAYSCALE);
  ASSERT_EQ(whole.width(), 64);
  EXPECT_EQ(std::memcmp(whole.row(47), ref.ptr(47), 64), 0);
  for (size_t keep : {jpg.size() - 2, jpg.size() / 2, size_t(200), size_t(3)}) {
    const std::string e = IoErrorOf([&] { DecodeGray8(jpg.substr(0, keep), "cut.jpg"); });
    EXPECT_CONTAINS(e, "cut.jpg: truncated JPEG");
  }
  // Through the file reader as the CLI calls it.
  const std::string dir = testing::TempDir();
  WriteFileAtomic(dir + "/cut.jpg", jpg.substr(0, jpg.size() / 2));
  EXPECT_CONTAINS(IoErrorOf([&] { ReadGray8(dir + "/cut.jpg"); }), "cut.jpg: truncated JPEG");
}

TEST(ImageReaders, TruncatedPngTiffAndPnmAreRefused) {
  const cv::Mat m = Texture(40, 30);
  const std::string png = Encoded(".png", m);
  EXPECT_EQ(DecodeGray8(png, "a.png").width(), 40);
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(png.substr(0, png.size() - 12), "a.png"); }),
                  "a.png: truncated PNG");
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(png.substr(0, 40), "a.png"); }),
                  "a.png: truncated PNG");
  const std::string pgm = Encoded(".pgm", m);
  EXPECT_EQ(DecodeGray8(pgm, "a.pgm").height(), 30);
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(pgm.substr(0, pgm.size() - 1), "a.pgm"); }),
                  "a.pgm: truncated PNM (40x30 px needs 1200 bytes");
  const std::string tif = Encoded(".tif", m);
  EXPECT_EQ(DecodeGray8(tif, "a.tif").width(), 40);
  EXPECT_THROW(DecodeGray8(tif.substr(0, 9), "a.tif"), IoError);
  // A directory entry pointing far past the end (BitsPerSample of 3 samples at 0xFFFFFFFF).
  const std::string entry = std::string("II*\0\x08\0\0\0\x01\0", 10) +
                            std::string("\x02\x01\x03\0\x03\0\0\0\xff\xff\xff\xff", 12) +
                            std::string(4, '\0');
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(entry, "far.tif"); }),
                  "far.tif: truncated TIFF (26 bytes; a directory entry at byte 4294967295");
  // Formats outside the documented five are not handed to OpenCV's other decoders.
  const std::string bmp = Encoded(".bmp", m);
  EXPECT_CONTAINS(IoErrorOf([&] { DecodeGray8(bmp, "a.bmp"); }),
                  "a.bmp: unreadable image: not a PNG, JPEG, TIFF, PNM or PFM file");
}

}  // namespace
}  // namespace terranav
