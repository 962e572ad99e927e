#include "middlebury.h"

#include <zlib.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/opencv.h"

namespace terranav::stereo::middlebury {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

Image<float> GtFromPng(const std::string& path, double scale, bool first_channel) {
  cv::Mat m = cv::imread(path, cv::IMREAD_UNCHANGED);
  TN_CHECK(!m.empty(), IoError, path << ": unreadable ground truth");
  if (m.channels() > 1) {
    TN_CHECK(first_channel, IoError, path << ": unexpected colour ground truth");
    cv::extractChannel(m, m, 0);
  }
  Image<float> gt(m.cols, m.rows);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) {
      const int v = m.depth() == CV_16U ? m.at<uint16_t>(y, x) : m.at<uint8_t>(y, x);
      gt(x, y) = v == 0 ? kNaN : static_cast<float>(v / scale);
    }
  return gt;
}

// arr_0 of a NumPy .npz (zip, deflated or stored): a little-endian float32 2-D array.
Image<float> GtFromNpz(const std::string& path) {
  const std::string zip = ReadFileToString(path);
  TN_CHECK(zip.size() > 30 && zip.compare(0, 4, "PK\x03\x04") == 0, IoError,
           path << ": not a zip file");
  auto u16 = [&](size_t o) {
    return static_cast<uint32_t>(static_cast<uint8_t>(zip[o])) |
           static_cast<uint32_t>(static_cast<uint8_t>(zip[o + 1])) << 8;
  };
  auto u32 = [&](size_t o) { return u16(o) | u16(o + 2) << 16; };
  const uint32_t method = u16(8), csize = u32(18), usize = u32(22);
  const size_t data = 30 + u16(26) + u16(28);
  TN_CHECK(data + csize <= zip.size(), IoError, path << ": truncated zip entry");
  std::string npy(usize, '\0');
  if (method == 0) {
    npy = zip.substr(data, usize);
  } else {
    TN_CHECK(method == 8, IoError, path << ": unsupported zip method " << method);
    z_stream s{};
    TN_CHECK(inflateInit2(&s, -MAX_WBITS) == Z_OK, IoError, path << ": inflateInit failed");
    s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(zip.data() + data));
    s.avail_in = csize;
    s.next_out = reinterpret_cast<Bytef*>(npy.data());
    s.avail_out = usize;
    const int rc = inflate(&s, Z_FINISH);
    inflateEnd(&s);
    TN_CHECK(rc == Z_STREAM_END, IoError, path << ": inflate failed (" << rc << ")");
  }
  TN_CHECK(npy.compare(0, 6, "\x93NUMPY") == 0, IoError, path << ": not a .npy entry");
  const size_t hlen = static_cast<uint8_t>(npy[8]) | static_cast<uint8_t>(npy[9]) << 8;
  const std::string header = npy.substr(10, hlen);
  TN_CHECK(header.find("'<f4'") != std::string::npos &&
               header.find("'fortran_order': False") != std::string::npos,
           IoError, path << ": expected C-order float32, header " << header);
  const size_t sp = header.find("'shape': (");
  int rows = 0, cols = 0;
  TN_CHECK(
      sp != std::string::npos && std::sscanf(header.c_str() + sp + 10, "%d, %d", &rows, &cols) == 2,
      IoError, path << ": no 2-D shape in " << header);
  TN_CHECK(10 + hlen + static_cast<size_t>(rows) * cols * 4 <= npy.size(), IoError,
           path << ": short data");
  Image<float> gt(cols, rows);
  std::memcpy(gt.data(), npy.data() + 10 + hlen, static_cast<size_t>(rows) * cols * 4);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x)
      if (!std::isfinite(gt(x, y))) gt(x, y) = kNaN;
  return gt;
}

int RangeFor(const Image<float>& gt) {
  float mx = 0;
  for (int y = 0; y < gt.height(); ++y)
    for (int x = 0; x < gt.width(); ++x)
      if (gt(x, y) == gt(x, y)) mx = std::max(mx, gt(x, y));
  return std::min(256, (static_cast<int>(std::ceil(mx)) + 1 + 15) / 16 * 16);
}

}  // namespace

std::vector<Scene> LoadAll(const std::string& dir, bool aloe_half) {
  namespace fs = std::filesystem;
  std::vector<Scene> scenes;
  auto add = [&](const std::string& name, const std::string& l, const std::string& r,
                 Image<float> gt) {
    Scene s;
    s.name = name;
    s.left = ReadGray8(dir + "/" + l);
    s.right = ReadGray8(dir + "/" + r);
    s.gt = std::move(gt);
    TN_CHECK(s.left.width() == s.gt.width() && s.left.height() == s.gt.height(), IoError,
             name << ": ground truth size differs from the image");
    s.num_disparities = RangeFor(s.gt);
    scenes.push_back(std::move(s));
  };
  add("cones", "middlebury2003-cones/im2.png", "middlebury2003-cones/im6.png",
      GtFromPng(dir + "/middlebury2003-cones/disp2.png", 4, false));
  {
    Image<float> gt = ReadFloatTiff(dir + "/pandora-cones-float-gt/disp_left.tif");
    for (int y = 0; y < gt.height(); ++y)
      for (int x = 0; x < gt.width(); ++x)
        if (!(gt(x, y) > 0) || !std::isfinite(gt(x, y))) gt(x, y) = kNaN;
    add("pandora-cones", "pandora-cones-float-gt/left.png", "pandora-cones-float-gt/right.png",
        std::move(gt));
  }
  add("reindeer", "middlebury2005-reindeer/view1.png", "middlebury2005-reindeer/view5.png",
      GtFromPng(dir + "/middlebury2005-reindeer/disp1.png", 2, false));
  add("cloth3", "middlebury2006-cloth3/view1.png", "middlebury2006-cloth3/view5.png",
      GtFromPng(dir + "/middlebury2006-cloth3/disp1.png", 2, false));
  add("art", "middlebury2005-art/art1.png", "middlebury2005-art/art5.png",
      GtFromPng(dir + "/middlebury2005-art/art1_true.png", 2, true));
  add("dolls", "middlebury2005-dolls/dolls1.png", "middlebury2005-dolls/dolls5.png",
      GtFromPng(dir + "/middlebury2005-dolls/dolls1_true.png", 2, true));
  add("motorcycle", "middlebury2014-motorcycle-skimage/motorcycle_left.png",
      "middlebury2014-motorcycle-skimage/motorcycle_right.png",
      GtFromNpz(dir + "/middlebury2014-motorcycle-skimage/motorcycle_disp.npz"));
  add("aloe", "middlebury2006-aloe/aloeL.jpg", "middlebury2006-aloe/aloeR.jpg",
      GtFromPng(dir + "/middlebury2006-aloe/aloeGT.png", 1, false));
  if (aloe_half) {
    Scene& s = scenes.back();
    s.name = "aloe/2";
    const int w = s.left.width() / 2, h = s.left.height() / 2;
    Image<uint8_t> l(w, h), r(w, h);
    cv::resize(ToCvMat(s.left.view()), ToCvMat(l.view()), cv::Size(w, h), 0, 0, cv::INTER_AREA);
    cv::resize(ToCvMat(s.right.view()), ToCvMat(r.view()), cv::Size(w, h), 0, 0, cv::INTER_AREA);
    Image<float> gt(w, h);
    for (int y = 0; y < h; ++y)  // unknown stays unknown; no mixing across depth edges
      for (int x = 0; x < w; ++x) gt(x, y) = s.gt(2 * x, 2 * y) / 2.0f;
    s.left = std::move(l);
    s.right = std::move(r);
    s.gt = std::move(gt);
    s.num_disparities = RangeFor(s.gt);
  }
  return scenes;
}

Metrics Evaluate(ImageView<const float> d, ImageView<const float> gt) {
  long long n = 0, valid = 0, bad1 = 0, bad2 = 0, bad2_valid = 0;
  for (int y = 0; y < gt.height(); ++y)
    for (int x = 0; x < gt.width(); ++x) {
      const float g = gt(x, y);
      if (!(g == g)) continue;
      ++n;
      const float v = d(x, y);
      if (!std::isfinite(v)) {
        ++bad1;
        ++bad2;
        continue;
      }
      ++valid;
      const float e = std::abs(v - g);
      bad1 += e > 1.0f;
      bad2 += e > 2.0f;
      bad2_valid += e > 2.0f;
    }
  Metrics m;
  if (n == 0) return m;
  m.bad1_all = static_cast<double>(bad1) / n;
  m.bad2_all = static_cast<double>(bad2) / n;
  m.density = static_cast<double>(valid) / n;
  m.bad2_output = valid > 0 ? static_cast<double>(bad2_valid) / valid : 0.0;
  return m;
}

Image<float> RunOpenCvSgbm(const Image<uint8_t>& left, const Image<uint8_t>& right,
                           int min_disparity, int num_disparities, int mode) {
  auto sgbm = cv::StereoSGBM::create(min_disparity, num_disparities, 5, 8 * 5 * 5, 32 * 5 * 5);
  sgbm->setUniquenessRatio(10);
  sgbm->setSpeckleWindowSize(100);
  sgbm->setSpeckleRange(2);
  sgbm->setMode(mode);
  cv::Mat disp;
  sgbm->compute(ToCvMat(left.view()), ToCvMat(right.view()), disp);
  Image<float> out(left.width(), left.height());
  const int16_t invalid = static_cast<int16_t>((min_disparity - 1) * 16);
  for (int y = 0; y < out.height(); ++y)
    for (int x = 0; x < out.width(); ++x) {
      const int16_t v = disp.at<int16_t>(y, x);
      out(x, y) = v == invalid || v < min_disparity * 16 ? std::numeric_limits<float>::infinity()
                                                         : v / 16.0f;
    }
  return out;
}

Image<float> RunTerranav(const Image<uint8_t>& left, const Image<uint8_t>& right,
                         StereoMatcherOptions options, Backend backend) {
  auto m = StereoMatcher::Create(options, backend);
  Image<int16_t> d(left.width(), left.height());
  m->Compute(left, right, d);
  return DisparityQ4ToFloat(d);
}

}  // namespace terranav::stereo::middlebury
