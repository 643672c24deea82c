#pragma once
// Checked image decoding and encoding (OpenCV inside the .cpp only). Every failure throws fish::Error with a
// one-line message naming the file: NoInput for a missing or unreadable file, DataErr for bad content,
// CantCreate/IoErr for outputs.
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "geom/image.h"
#include "geom/strokes.h"

namespace fish::seg {

inline constexpr std::uint64_t kMaxPhotoPixels = 50'000'000;  // 50 megapixels

// Width and height read from a PNG, JPEG, BMP, TIFF or WebP header without decoding; used to refuse huge images
// before any allocation. Throws DataErr when the header is not one of these or is malformed.
struct ImageHeader {
  int width = 0;
  int height = 0;
  std::string format;  // "png", "jpeg", "bmp", "tiff", "webp", ...
};
ImageHeader readImageHeader(std::span<const std::uint8_t> bytes, const std::string& what);

// Reads a whole file (NoInput if missing, not a regular file or unreadable; DataErr if empty or over maxBytes).
std::vector<std::uint8_t> readFileBytes(const std::filesystem::path& path, std::uint64_t maxBytes = 1ull << 31);

// Photo: any format OpenCV reads, converted to 8-bit RGB. Header checked first (<= kMaxPhotoPixels).
Image loadPhoto(const std::filesystem::path& path);
Image decodePhoto(std::span<const std::uint8_t> bytes, const std::string& what);

// Scribble PNG (see README): red (R>=200, G<=80, B<=80) = Foreground, blue (B>=200, R<=80, G<=80) = Background,
// alpha 0 or any other colour = Unmarked. Must be expectWidth x expectHeight (DataErr otherwise).
LabelMap loadScribble(const std::filesystem::path& path, int expectWidth, int expectHeight);
LabelMap decodeScribble(std::span<const std::uint8_t> bytes, const std::string& what, int expectWidth,
                        int expectHeight);
// Scribble PNG of a label map in the same format (foreground red, background blue, unmarked transparent).
std::vector<std::uint8_t> encodeScribble(const LabelMap& labels);

// PNG encoding of an RGB/RGBA image or a mask, and decoding back (decodeMask: any 8-bit image, > 127 = inside).
std::vector<std::uint8_t> encodePng(const Image& image);
std::vector<std::uint8_t> encodePng(const Mask& mask);
Image decodePng(std::span<const std::uint8_t> bytes, const std::string& what);  // RGB or RGBA as stored
Mask decodeMask(std::span<const std::uint8_t> bytes, const std::string& what);
Mask loadMask(const std::filesystem::path& path);

}  // namespace fish::seg
