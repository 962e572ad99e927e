#include "terranav/core/image_io.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/opencv.h"

namespace terranav {
namespace {

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string Extension(const std::string& path) {
  return Lower(std::filesystem::path(path).extension().string());
}

cv::Mat ReadAny(const std::string& path, int flags) {
  std::error_code ec;
  TN_CHECK(std::filesystem::is_regular_file(path, ec), IoError, path << ": no such file");
  cv::Mat m;
  try {
    m = cv::imread(path, flags);
  } catch (const cv::Exception& e) {
    TN_THROW(IoError, path << ": unreadable image (" << e.what() << ")");
  }
  TN_CHECK(!m.empty(), IoError, path << ": unreadable or empty image (not a PNG/JPEG/TIFF/PNM?)");
  return m;
}

template <typename T>
Image<T> CopyMat(const cv::Mat& m) {
  return Image<T>::FromView(FromCvMat<const T>(m));
}

cv::Mat To8Bit(const cv::Mat& m, const std::string& path) {
  if (m.depth() == CV_8U) return m;
  cv::Mat out;
  if (m.depth() == CV_16U) {
    m.convertTo(out, CV_8U, 1.0 / 257.0);
    return out;
  }
  TN_THROW(IoError, path << ": pixel depth " << m.depth() << " is not 8- or 16-bit unsigned");
}

std::string Encode(const std::string& path, const cv::Mat& m) {
  const std::string ext = Extension(path);
  const std::vector<std::string>& allowed = ImageWriteExtensions();
  TN_CHECK(std::find(allowed.begin(), allowed.end(), ext) != allowed.end(), IoError,
           path << ": unsupported image extension '" << ext
                << "' (use .png, .jpg, .jpeg, .tif, .tiff, .pgm or .ppm)");
  std::vector<uchar> buf;
  bool ok = false;
  try {
    ok = cv::imencode(ext, m, buf);
  } catch (const cv::Exception& e) {
    TN_THROW(IoError, path << ": cannot encode image (" << e.what() << ")");
  }
  TN_CHECK(ok, IoError, path << ": cannot encode image as " << ext);
  return std::string(buf.begin(), buf.end());
}

}  // namespace

const std::vector<std::string>& ImageWriteExtensions() {
  static const std::vector<std::string> kExtensions = {".png",  ".jpg", ".jpeg", ".tif",
                                                       ".tiff", ".pgm", ".ppm"};
  return kExtensions;
}

std::string ReadFileToString(const std::string& path) {
  std::error_code ec;
  TN_CHECK(std::filesystem::is_regular_file(path, ec), IoError, path << ": no such file");
  std::ifstream in(path, std::ios::binary);
  TN_CHECK(in.good(), IoError,
           path << ": cannot open for reading (" << std::strerror(errno) << ")");
  std::ostringstream ss;
  ss << in.rdbuf();
  TN_CHECK(!in.bad(), IoError, path << ": read error");
  return ss.str();
}

void WriteFileAtomic(const std::string& path, const std::string& bytes) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path target(path);
  const std::string tmp =
      path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter.fetch_add(1));
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    TN_CHECK(out.good(), IoError,
             path << ": cannot open for writing (" << std::strerror(errno) << ")");
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out.good()) {
      out.close();
      std::remove(tmp.c_str());
      TN_THROW(IoError, path << ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::remove(tmp.c_str());
    TN_THROW(IoError, path << ": cannot rename temporary file into place (" << ec.message() << ")");
  }
}

Image<uint8_t> ReadGray8(const std::string& path) {
  cv::Mat m = To8Bit(ReadAny(path, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR), path);
  cv::Mat grey;
  if (m.channels() == 1) {
    grey = m;
  } else if (m.channels() == 3) {
    cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, grey, cv::COLOR_BGRA2GRAY);
  } else {
    TN_THROW(IoError, path << ": " << m.channels() << " channels; expected 1, 3 or 4");
  }
  return CopyMat<uint8_t>(grey);
}

Image<uint8_t> ReadImage8(const std::string& path) {
  cv::Mat m = To8Bit(ReadAny(path, cv::IMREAD_UNCHANGED), path);
  return CopyMat<uint8_t>(m);
}

void WriteImage(const std::string& path, ImageView<const uint8_t> image) {
  TN_CHECK(!image.empty(), InvalidArgument, path << ": refusing to write an empty image");
  TN_CHECK(image.channels() == 1 || image.channels() == 3 || image.channels() == 4, InvalidArgument,
           path << ": " << image.channels() << " channels; expected 1, 3 or 4");
  WriteFileAtomic(path, Encode(path, ToCvMat(image)));
}

Image<float> ReadPfm(const std::string& path) {
  const std::string bytes = ReadFileToString(path);
  std::istringstream in(bytes);
  std::string magic;
  in >> magic;
  TN_CHECK(magic == "Pf" || magic == "PF", IoError,
           path << ": not a PFM file (magic '" << magic.substr(0, 8) << "', expected Pf or PF)");
  const int channels = magic == "PF" ? 3 : 1;
  long long width = 0, height = 0;
  double scale = 0;
  in >> width >> height >> scale;
  TN_CHECK(in.good() && width > 0 && height > 0 && width < (1 << 20) && height < (1 << 20), IoError,
           path << ": bad PFM header size " << width << "x" << height);
  TN_CHECK(std::isfinite(scale) && scale != 0, IoError, path << ": bad PFM scale " << scale);
  in.get();  // the single whitespace byte after the scale
  const size_t offset = static_cast<size_t>(in.tellg());
  const size_t n = static_cast<size_t>(width) * height * channels;
  TN_CHECK(
      bytes.size() >= offset + n * 4, IoError,
      path << ": truncated PFM (" << bytes.size() - offset << " data bytes, need " << n * 4 << ")");
  const bool little = scale < 0;
  Image<float> img(static_cast<int>(width), static_cast<int>(height), channels);
  const unsigned char* p = reinterpret_cast<const unsigned char*>(bytes.data()) + offset;
  for (int row = 0; row < height; ++row) {
    float* dst = img.row(static_cast<int>(height) - 1 - row);  // PFM rows run bottom to top
    for (long long i = 0; i < width * channels; ++i, p += 4) {
      uint32_t u =
          little
              ? (uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24)
              : (uint32_t(p[3]) | uint32_t(p[2]) << 8 | uint32_t(p[1]) << 16 |
                 uint32_t(p[0]) << 24);
      std::memcpy(&dst[i], &u, 4);
    }
  }
  return img;
}

void WritePfm(const std::string& path, ImageView<const float> image) {
  TN_CHECK(!image.empty(), InvalidArgument, path << ": refusing to write an empty PFM");
  TN_CHECK(image.channels() == 1 || image.channels() == 3, InvalidArgument,
           path << ": PFM holds 1 or 3 channels, not " << image.channels());
  std::string out = (image.channels() == 3 ? "PF\n" : "Pf\n") + std::to_string(image.width()) +
                    " " + std::to_string(image.height()) + "\n-1\n";
  const size_t row_bytes = static_cast<size_t>(image.width()) * image.channels() * 4;
  out.reserve(out.size() + row_bytes * image.height());
  for (int row = image.height() - 1; row >= 0; --row) {
    const float* src = image.row(row);
    for (size_t i = 0; i < static_cast<size_t>(image.width()) * image.channels(); ++i) {
      uint32_t u;
      std::memcpy(&u, &src[i], 4);
      const char b[4] = {char(u & 0xff), char((u >> 8) & 0xff), char((u >> 16) & 0xff),
                         char(u >> 24)};
      out.append(b, 4);
    }
  }
  WriteFileAtomic(path, out);
}

Image<float> ReadFloatTiff(const std::string& path) {
  cv::Mat m = ReadAny(path, cv::IMREAD_UNCHANGED);
  TN_CHECK(m.channels() == 1, IoError, path << ": " << m.channels() << " bands; expected 1");
  TN_CHECK(m.depth() == CV_32F, IoError,
           path << ": sample type " << m.depth() << " is not float32");
  return CopyMat<float>(m);
}

void WriteFloatTiff(const std::string& path, ImageView<const float> image) {
  TN_CHECK(!image.empty(), InvalidArgument, path << ": refusing to write an empty TIFF");
  TN_CHECK(image.channels() == 1, InvalidArgument,
           path << ": float TIFF holds 1 band, not " << image.channels());
  const std::string ext = Extension(path);
  TN_CHECK(ext == ".tif" || ext == ".tiff", IoError,
           path << ": float TIFF needs a .tif or .tiff extension");
  WriteFileAtomic(path, Encode(path, ToCvMat(image)));
}

}  // namespace terranav
