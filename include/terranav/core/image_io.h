// Image files: PNG/JPEG/TIFF through OpenCV, PFM as Middlebury defines it (little-endian,
// negative scale, rows stored bottom to top), float32 TIFF. Writers write to a temporary name
// and rename, so no half-written file is ever left at the destination.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "terranav/core/image.h"

namespace terranav {

// Any 8/16-bit grey, colour or alpha image -> 8-bit grey (16-bit scaled by 1/257, colour by
// OpenCV's BGR2GRAY weights). Throws IoError naming the path when unreadable or empty.
Image<uint8_t> ReadGray8(const std::string& path);
// 8-bit with the file's channels (1 grey, 3 BGR, 4 BGRA); 16-bit scaled to 8-bit.
Image<uint8_t> ReadImage8(const std::string& path);
// 1, 3 or 4 channels (BGR order); format from the extension (.png .jpg .jpeg .tif .tiff .pgm).
void WriteImage(const std::string& path, ImageView<const uint8_t> image);
// The extensions WriteImage encodes, lower case with the dot (for checks before any work).
const std::vector<std::string>& ImageWriteExtensions();

Image<float> ReadPfm(const std::string& path);                         // 1 or 3 channels
void WritePfm(const std::string& path, ImageView<const float> image);  // 1 or 3 channels
Image<float> ReadFloatTiff(const std::string& path);                   // single band float32
void WriteFloatTiff(const std::string& path, ImageView<const float> image);

// Writes bytes to path atomically (temporary file in the same folder, then rename).
void WriteFileAtomic(const std::string& path, const std::string& bytes);
std::string ReadFileToString(const std::string& path);

}  // namespace terranav
