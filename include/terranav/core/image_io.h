// Image files: PNG/JPEG/TIFF through OpenCV, PFM as Middlebury defines it (little-endian,
// negative scale, rows stored bottom to top), float32 TIFF. Writers write to a temporary name
// and rename, so no half-written file is ever left at the destination.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "terranav/core/image.h"

namespace terranav {

// Limits every reader checks against the file's header before decoding (an IoError names the
// file, the size and the limit): OpenCV's own bound on a side, and 1 GiB of decoded samples, the
// default host budget of the tile cache (`horizon render --host-budget-mib 1024`); the largest
// image in the project's data decodes to 8 MiB. Readers also refuse a file whose header promises
// more than it holds: raw PFM/PNM samples past the end, PNG chunks past the end or more rows than
// its compressed data can hold, JPEG without its end-of-image marker.
inline constexpr long long kMaxImageSidePx = 1 << 20;
inline constexpr size_t kMaxImageBytes = size_t(1) << 30;

// Any 8/16-bit grey, colour or alpha image -> 8-bit grey (16-bit scaled by 1/257, colour by
// OpenCV's BGR2GRAY weights). Throws IoError naming the path when unreadable or empty.
Image<uint8_t> ReadGray8(const std::string& path);
// 8-bit with the file's channels (1 grey, 3 BGR, 4 BGRA); 16-bit scaled to 8-bit.
Image<uint8_t> ReadImage8(const std::string& path);
// 1, 3 or 4 channels (BGR order); format from the extension (.png .jpg .jpeg .tif .tiff .pgm).
void WriteImage(const std::string& path, ImageView<const uint8_t> image);
// The extensions WriteImage encodes, lower case with the dot (for checks before any work).
const std::vector<std::string>& ImageWriteExtensions();

// Files are read whole, checked (above) and decoded from memory; the Decode* functions take the
// bytes directly, `source` naming them in messages. Only PNG, JPEG, TIFF, PNM and PFM are read.
Image<uint8_t> DecodeGray8(const std::string& bytes, const std::string& source);
Image<uint8_t> DecodeImage8(const std::string& bytes, const std::string& source);

Image<float> ReadPfm(const std::string& path);  // 1 or 3 channels
Image<float> DecodePfm(const std::string& bytes, const std::string& source);
void WritePfm(const std::string& path, ImageView<const float> image);  // 1 or 3 channels
Image<float> ReadFloatTiff(const std::string& path);                   // single band float32
Image<float> DecodeFloatTiff(const std::string& bytes, const std::string& source);
void WriteFloatTiff(const std::string& path, ImageView<const float> image);

// Writes bytes to path atomically (temporary file in the same folder, then rename).
void WriteFileAtomic(const std::string& path, const std::string& bytes);
std::string ReadFileToString(const std::string& path);

}  // namespace terranav
