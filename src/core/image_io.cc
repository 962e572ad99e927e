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

// OpenCV's messages span lines; an error is one line.
std::string OneLine(std::string s) {
  for (char& c : s) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// Header text in a message: control bytes shown as '?'.
std::string Printable(std::string s) {
  for (char& c : s) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return s;
}

std::string Extension(const std::string& path) {
  return Lower(std::filesystem::path(path).extension().string());
}

// What an image file's header says, read before OpenCV decodes it, so that a header claiming
// a huge size or a file that breaks off is refused before anything is allocated.
struct ImageHeader {
  const char* format = "";
  long long width = 0, height = 0;
  int channels = 1, bytes_per_sample = 1;
  size_t data_offset = 0;  // PFM/PNM: where the samples start
  double pfm_scale = 0;    // PFM: the scale (its sign is the byte order)
};

// The stated limits (image_io.h), checked as soon as a header's size is known.
void CheckLimits(const ImageHeader& h, const std::string& source) {
  TN_CHECK(
      h.width >= 1 && h.height >= 1 && h.width <= kMaxImageSidePx && h.height <= kMaxImageSidePx,
      IoError,
      source << ": " << h.format << " header size " << h.width << "x" << h.height
             << " px: each side must be in [1, " << kMaxImageSidePx << "]");
  TN_CHECK(h.channels >= 1 && h.channels <= 4, IoError,
           source << ": " << h.format << " with " << h.channels << " channels; expected 1 to 4");
  const double decoded = double(h.width) * double(h.height) * h.channels * h.bytes_per_sample;
  TN_CHECK(decoded <= double(kMaxImageBytes), IoError,
           source << ": " << h.format << " of " << h.width << "x" << h.height << " px x "
                  << h.channels << " channels would decode to " << decoded / (1 << 20)
                  << " MiB, more than the limit of " << (kMaxImageBytes >> 20) << " MiB");
}

uint32_t Be16(const unsigned char* p) { return uint32_t(p[0]) << 8 | p[1]; }
uint32_t Be32(const unsigned char* p) { return Be16(p) << 16 | Be16(p + 2); }

// PNG: the IHDR chunk, then every chunk up to IEND must be within the file (a PNG that breaks
// off is refused), and the decoded rows cannot exceed what the IDAT bytes can hold: deflate
// expands at most 1032:1 (RFC 1951: a 258-byte match costs at least 2 bits).
ImageHeader PngHeader(const std::string& bytes, const std::string& source) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  TN_CHECK(n >= 33 && std::memcmp(b + 12, "IHDR", 4) == 0, IoError,
           source << ": truncated PNG (no IHDR chunk)");
  ImageHeader h;
  h.format = "PNG";
  h.width = Be32(b + 16);
  h.height = Be32(b + 20);
  const int depth = b[24], colour = b[25];
  // As OpenCV decodes them: palette to BGR, grey + alpha to BGRA.
  h.channels = colour == 2 || colour == 3 ? 3 : colour == 4 || colour == 6 ? 4 : 1;
  h.bytes_per_sample = depth == 16 ? 2 : 1;
  CheckLimits(h, source);
  size_t p = 8, idat = 0;
  bool end = false;
  while (!end) {
    TN_CHECK(p + 12 <= n, IoError,
             source << ": truncated PNG (" << n << " bytes; ends inside a chunk, before IEND)");
    const size_t len = Be32(b + p);
    TN_CHECK(len <= n - p - 12, IoError,
             source << ": truncated PNG (a " << len << "-byte chunk at byte " << p << " of " << n
                    << " runs past the end)");
    if (std::memcmp(b + p + 4, "IDAT", 4) == 0) idat += len;
    end = std::memcmp(b + p + 4, "IEND", 4) == 0;
    p += 12 + len;
  }
  const double row_bytes = std::ceil(double(h.width) * h.channels * std::max(depth, 1) / 8.0) + 1;
  TN_CHECK(row_bytes * double(h.height) <= 1032.0 * double(idat) + 1024, IoError,
           source << ": PNG of " << h.width << "x" << h.height << " px holds only " << idat
                  << " bytes of image data (truncated or corrupt)");
  return h;
}

// JPEG: the markers from SOI to EOI (entropy-coded data skipped), so that a file that breaks off
// before EOI is refused (libjpeg only warns and fills the rest with grey); the size from SOFn.
ImageHeader JpegHeader(const std::string& bytes, const std::string& source) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  ImageHeader h;
  h.format = "JPEG";
  bool have_frame = false;
  size_t p = 2;
  for (;;) {
    TN_CHECK(p < n, IoError,
             source << ": truncated JPEG (" << n << " bytes, no end-of-image marker)");
    TN_CHECK(b[p] == 0xFF, IoError,
             source << ": corrupt JPEG (no marker at byte " << p << " of " << n << ")");
    while (p < n && b[p] == 0xFF) ++p;  // fill bytes
    TN_CHECK(p < n, IoError,
             source << ": truncated JPEG (" << n << " bytes, no end-of-image marker)");
    const unsigned marker = b[p++];
    if (marker == 0xD9) break;  // EOI
    if (marker == 0x01 || (marker >= 0xD0 && marker <= 0xD8))
      continue;  // no length: TEM, RSTn, SOI
    TN_CHECK(p + 2 <= n, IoError,
             source << ": truncated JPEG (" << n << " bytes, no end-of-image marker)");
    const size_t len = Be16(b + p);
    TN_CHECK(len >= 2 && len <= n - p, IoError,
             source << ": truncated JPEG (a " << len << "-byte segment at byte " << p << " of " << n
                    << " runs past the end)");
    const bool sof =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (sof && len >= 8) {
      h.height = Be16(b + p + 3);
      h.width = Be16(b + p + 5);
      h.channels = b[p + 7];
      h.bytes_per_sample = b[p + 2] > 8 ? 2 : 1;
      have_frame = true;
    }
    p += len;
    if (marker == 0xDA) {  // SOS: entropy-coded data up to the next marker (not RSTn, not FF00)
      while (p + 1 < n &&
             !(b[p] == 0xFF && b[p + 1] != 0 && !(b[p + 1] >= 0xD0 && b[p + 1] <= 0xD7)))
        ++p;
      TN_CHECK(p + 1 < n, IoError,
               source << ": truncated JPEG (" << n
                      << " bytes, the image data breaks off before the end-of-image marker)");
    }
  }
  TN_CHECK(have_frame, IoError, source << ": corrupt JPEG (no frame header)");
  return h;
}

// TIFF (classic and BigTIFF): ImageWidth, ImageLength, SamplesPerPixel and BitsPerSample of the
// first image file directory; the strips and tiles are libtiff's to check.
ImageHeader TiffHeader(const std::string& bytes, const std::string& source) {
  const auto* b = reinterpret_cast<const unsigned char*>(bytes.data());
  const size_t n = bytes.size();
  const bool le = b[0] == 'I';
  auto u = [&](uint64_t at, int size) -> uint64_t {
    TN_CHECK(at <= n && static_cast<uint64_t>(size) <= n - at, IoError,
             source << ": truncated TIFF (" << n << " bytes; a directory entry at byte " << at
                    << " runs past the end)");
    uint64_t v = 0;
    for (int i = 0; i < size; ++i) v |= uint64_t(b[at + (le ? i : size - 1 - i)]) << (8 * i);
    return v;
  };
  const bool big = u(2, 2) == 43;
  ImageHeader h;
  h.format = "TIFF";
  const uint64_t ifd = big ? u(8, 8) : u(4, 4);
  TN_CHECK(ifd < n, IoError,
           source << ": truncated TIFF (first directory at byte " << ifd << " of " << n << ")");
  const uint64_t count = big ? u(ifd, 8) : u(ifd, 2);
  const size_t entry = big ? 20 : 12, first = ifd + (big ? 8 : 2);
  TN_CHECK(first <= n && count <= (n - first) / entry, IoError,
           source << ": truncated TIFF (" << count << " directory entries at byte " << ifd
                  << " run past the end)");
  int bits = 8;
  for (uint64_t k = 0; k < count; ++k) {
    const size_t e = first + k * entry;
    const uint64_t tag = u(e, 2), type = u(e + 2, 2);
    const size_t value_at = e + (big ? 12 : 8);
    const uint64_t value = type == 3 ? u(value_at, 2) : u(value_at, 4);  // SHORT or LONG
    if (tag == 256) h.width = static_cast<long long>(value);
    if (tag == 257) h.height = static_cast<long long>(value);
    if (tag == 277) h.channels = static_cast<int>(std::min<uint64_t>(value, 1 << 16));
    if (tag == 258 &&
        type == 3) {  // BitsPerSample: SHORTs, inline when they fit, else at an offset
      const uint64_t n_values = u(e + 4, big ? 8 : 4);
      const uint64_t at = n_values <= (big ? 4u : 2u) ? value_at : u(value_at, big ? 8 : 4);
      bits = static_cast<int>(std::min<uint64_t>(u(at, 2), 64));
    }
  }
  h.bytes_per_sample = std::max(1, (bits + 7) / 8);
  return h;
}

// PNM (P1-P6) and PFM: a text header, then for the binary ones exactly the samples it promises;
// the ASCII ones need at least one byte per sample.
ImageHeader NetpbmHeader(const std::string& bytes, const std::string& source) {
  const char kind = bytes[1];
  const bool pfm = kind == 'f' || kind == 'F';
  size_t p = 2;
  auto token = [&](const char* what) -> std::string {
    for (;;) {
      while (p < bytes.size() && std::isspace(static_cast<unsigned char>(bytes[p]))) ++p;
      if (p < bytes.size() && bytes[p] == '#' && !pfm) {
        while (p < bytes.size() && bytes[p] != '\n') ++p;
        continue;
      }
      break;
    }
    const size_t start = p;
    while (p < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[p])) &&
           p - start < 32)
      ++p;
    TN_CHECK(p > start && p < bytes.size(), IoError,
             source << ": truncated " << (pfm ? "PFM" : "PNM") << " header (no " << what << ")");
    return bytes.substr(start, p - start);
  };
  auto number = [&](const char* what) -> long long {
    const std::string t = token(what);
    char* end = nullptr;
    const long long v = std::strtoll(t.c_str(), &end, 10);
    TN_CHECK(end == t.c_str() + t.size() && v > 0, IoError,
             source << ": bad " << (pfm ? "PFM" : "PNM") << " header " << what << " '"
                    << Printable(t) << "'");
    return v;
  };
  ImageHeader h;
  h.format = pfm ? "PFM" : "PNM";
  h.width = number("width");
  h.height = number("height");
  h.channels = kind == 'F' || kind == '3' || kind == '6' ? 3 : 1;
  long long maxval = 1;
  if (pfm) {
    const std::string t = token("scale");
    char* end = nullptr;
    h.pfm_scale = std::strtod(t.c_str(), &end);
    TN_CHECK(end == t.c_str() + t.size() && std::isfinite(h.pfm_scale) && h.pfm_scale != 0, IoError,
             source << ": bad PFM header scale '" << Printable(t)
                    << "' (must be a finite non-zero number)");
    h.bytes_per_sample = 4;
  } else if (kind != '1' && kind != '4') {
    maxval = number("maximum value");
    h.bytes_per_sample = maxval > 255 ? 2 : 1;
  }
  CheckLimits(h, source);
  ++p;  // the one whitespace byte after the header
  h.data_offset = p;
  const double samples = double(h.width) * double(h.height) * h.channels;
  const double need = kind == '4'            ? std::ceil(double(h.width) / 8) * double(h.height)
                      : (pfm || kind >= '4') ? samples * h.bytes_per_sample
                                             : samples;  // ASCII: at least one digit each
  const double have = double(bytes.size()) - double(std::min(p, bytes.size()));
  TN_CHECK(have >= need, IoError,
           source << ": truncated " << h.format << " (" << h.width << "x" << h.height
                  << " px needs " << need << " bytes of samples, the file holds " << have << ")");
  return h;
}

ImageHeader SniffImage(const std::string& bytes, const std::string& source) {
  auto starts = [&](const char* magic, size_t len) {
    return bytes.size() >= len && std::memcmp(bytes.data(), magic, len) == 0;
  };
  ImageHeader h;
  if (starts("\x89PNG\r\n\x1a\n", 8)) {
    h = PngHeader(bytes, source);
  } else if (starts("\xff\xd8\xff", 3)) {
    h = JpegHeader(bytes, source);
  } else if (starts("II*\0", 4) || starts("MM\0*", 4) || starts("II+\0", 4) || starts("MM\0+", 4)) {
    h = TiffHeader(bytes, source);
  } else if (bytes.size() >= 3 && bytes[0] == 'P' && std::strchr("123456fF", bytes[1]) != nullptr &&
             bytes[1] != '\0' && std::isspace(static_cast<unsigned char>(bytes[2]))) {
    h = NetpbmHeader(bytes, source);
  } else {
    TN_THROW(IoError, source << ": unreadable image: not a PNG, JPEG, TIFF, PNM or PFM file ("
                             << bytes.size() << " bytes)");
  }
  CheckLimits(h, source);
  return h;
}

cv::Mat Decode(const std::string& bytes, const std::string& source, int flags) {
  TN_CHECK(bytes.size() < (size_t(1) << 31), IoError,
           source << ": " << bytes.size() << " bytes: image files over 2 GiB are not read");
  SniffImage(bytes, source);
  cv::Mat m;
  try {
    const cv::Mat buf(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
    m = cv::imdecode(buf, flags);
  } catch (const cv::Exception& e) {
    TN_THROW(IoError, source << ": unreadable image (" << OneLine(e.what()) << ")");
  }
  TN_CHECK(!m.empty(), IoError, source << ": unreadable or corrupt image (OpenCV decoded nothing)");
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

Image<uint8_t> DecodeGray8(const std::string& bytes, const std::string& source) {
  cv::Mat m = To8Bit(Decode(bytes, source, cv::IMREAD_ANYDEPTH | cv::IMREAD_ANYCOLOR), source);
  cv::Mat grey;
  if (m.channels() == 1) {
    grey = m;
  } else if (m.channels() == 3) {
    cv::cvtColor(m, grey, cv::COLOR_BGR2GRAY);
  } else if (m.channels() == 4) {
    cv::cvtColor(m, grey, cv::COLOR_BGRA2GRAY);
  } else {
    TN_THROW(IoError, source << ": " << m.channels() << " channels; expected 1, 3 or 4");
  }
  return CopyMat<uint8_t>(grey);
}

Image<uint8_t> DecodeImage8(const std::string& bytes, const std::string& source) {
  cv::Mat m = To8Bit(Decode(bytes, source, cv::IMREAD_UNCHANGED), source);
  TN_CHECK(m.channels() == 1 || m.channels() == 3 || m.channels() == 4, IoError,
           source << ": " << m.channels() << " channels; expected 1, 3 or 4");
  return CopyMat<uint8_t>(m);
}

Image<uint8_t> ReadGray8(const std::string& path) {
  return DecodeGray8(ReadFileToString(path), path);
}

Image<uint8_t> ReadImage8(const std::string& path) {
  return DecodeImage8(ReadFileToString(path), path);
}

void WriteImage(const std::string& path, ImageView<const uint8_t> image) {
  TN_CHECK(!image.empty(), InvalidArgument, path << ": refusing to write an empty image");
  TN_CHECK(image.channels() == 1 || image.channels() == 3 || image.channels() == 4, InvalidArgument,
           path << ": " << image.channels() << " channels; expected 1, 3 or 4");
  WriteFileAtomic(path, Encode(path, ToCvMat(image)));
}

Image<float> DecodePfm(const std::string& bytes, const std::string& path) {
  const std::string magic = bytes.substr(0, 2);
  TN_CHECK(bytes.size() >= 3 && (magic == "Pf" || magic == "PF") &&
               std::isspace(static_cast<unsigned char>(bytes[2])),
           IoError,
           path << ": not a PFM file (magic '" << Printable(magic) << "', expected Pf or PF)");
  // Size and length against the file and the limits (kMaxImageBytes) before allocating.
  const ImageHeader header = SniffImage(bytes, path);
  const int channels = header.channels;
  const long long width = header.width, height = header.height;
  const double scale = header.pfm_scale;
  const size_t offset = header.data_offset;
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

Image<float> ReadPfm(const std::string& path) { return DecodePfm(ReadFileToString(path), path); }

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
  return DecodeFloatTiff(ReadFileToString(path), path);
}

Image<float> DecodeFloatTiff(const std::string& bytes, const std::string& path) {
  cv::Mat m = Decode(bytes, path, cv::IMREAD_UNCHANGED);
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
