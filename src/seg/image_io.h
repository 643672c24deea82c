#pragma once
// Checked image decoding and encoding (OpenCV inside the .cpp only). Every failure throws fish::Error with a
// one-line message naming the file: NoInput for a missing or unreadable file, DataErr for bad content,
// CantCreate/IoErr for outputs.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "geom/image.h"
#include "geom/strokes.h"

namespace fish::seg {

// Limits on every image decoded (photos, scribbles, masks, fit targets, the textures inside project and model
// files), checked on the header before any pixel buffer is allocated (DataErr naming the limit):
inline constexpr std::uint64_t kMaxPhotoPixels = 50'000'000;  // 50 megapixels
// Width and height each at most 16384: every photo becomes a photo-size texture (editor, models, render), and
// 16384 is the smallest GL_MAX_TEXTURE_SIZE an OpenGL 4.5 implementation may have (llvmpipe's value), so any
// context the program can make draws it.
inline constexpr int kMaxImageSide = 16384;
// Image files (photos, scribbles, masks) are refused above this size before they are read.
inline constexpr std::uint64_t kMaxImageFileBytes = std::uint64_t{512} << 20;  // 512 MiB

// Width and height read from a PNG, JPEG, BMP, TIFF or WebP header without decoding; used to refuse huge images
// before any allocation. Throws DataErr when the header is not one of these or is malformed.
// EXIF orientation (JPEG only; the first APP1 "Exif" segment's IFD0 Orientation tag, 1..8, else 1) is honoured
// everywhere an image is decoded: the image is rotated/flipped as image viewers display it, and scribbles and
// masks are in that displayed frame. width/height are the stored (sensor) size; displayWidth/displayHeight the
// displayed one (swapped for orientations 5..8).
struct ImageHeader {
  int width = 0;
  int height = 0;
  std::string format;  // "png", "jpeg", "bmp", "tiff", "webp", ...
  int orientation = 1;  // EXIF orientation 1..8
  bool swapsAxes() const { return orientation >= 5; }
  int displayWidth() const { return swapsAxes() ? height : width; }
  int displayHeight() const { return swapsAxes() ? width : height; }
};
ImageHeader readImageHeader(std::span<const std::uint8_t> bytes, const std::string& what);

// Reads a whole file (NoInput if missing, not a regular file or unreadable; DataErr if empty or over maxBytes).
std::vector<std::uint8_t> readFileBytes(const std::filesystem::path& path, std::uint64_t maxBytes = kMaxImageFileBytes);
// readFileBytes for an image: the first 64 KiB are read and checked first (a signature we decode, and, when the
// header is in them, the size limits), so a large file that is not an acceptable image is refused without being
// read whole.
std::vector<std::uint8_t> readImageFile(const std::filesystem::path& path);
// The header of an image file from its first 64 KiB, or nullopt when it cannot be read from them (a missing file, a
// JPEG whose segments run past them, ...: loading the file reports what is wrong). Lets a caller refuse work that
// an image's size rules out before the image is decoded.
std::optional<ImageHeader> peekImageHeader(const std::filesystem::path& path);

// Photo: any format OpenCV reads, converted to 8-bit RGB, in the displayed frame (EXIF orientation applied).
// Header checked first (<= kMaxPhotoPixels, sides <= kMaxImageSide); a JPEG must be complete (its scan data ends
// in the end-of-image marker: a cut-off file is refused as truncated, not decoded to grey).
Image loadPhoto(const std::filesystem::path& path);
Image decodePhoto(std::span<const std::uint8_t> bytes, const std::string& what);

// Scribble PNG (see README): red (R>=200, G<=80, B<=80) = Foreground, blue (B>=200, R<=80, G<=80) = Background,
// alpha 0 or any other colour = Unmarked. Must be expectWidth x expectHeight (DataErr otherwise), the photo's
// displayed size: a scribble is drawn on the photo as it is shown (EXIF orientation applied).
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
