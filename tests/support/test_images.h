#pragma once
// Test images the suites build themselves (header-only; include it from a test linked with opencv_core,
// opencv_imgproc and opencv_imgcodecs): JPEGs from OpenCV's encoder with an EXIF orientation spliced in by hand,
// the displayed image an EXIF orientation stands for (written from the EXIF definition, pixel by pixel, as the
// oracle the decoder's rotations are checked against), OS/2 BMPs, and headers claiming any size.
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "geom/image.h"

namespace fish::test {

// Every pixel distinct enough that any flip or rotation of it is another image: x, y and x*y in the channels.
inline Image asymmetricPicture(int w, int h) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = img.at(x, y);
      p[0] = static_cast<std::uint8_t>(x * 255 / std::max(w - 1, 1));
      p[1] = static_cast<std::uint8_t>(y * 255 / std::max(h - 1, 1));
      p[2] = static_cast<std::uint8_t>((x * 7 + y * 13) % 256);
    }
  return img;
}

// Baseline JPEG of an RGB image (OpenCV's encoder, 4:2:0 by default). An `options` list adds encoder flags, e.g.
// {cv::IMWRITE_JPEG_PROGRESSIVE, 1} or {cv::IMWRITE_JPEG_RST_INTERVAL, 2}.
inline std::string encodeJpeg(const Image& rgb, int quality = 95, std::vector<int> options = {}) {
  const cv::Mat src(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.pixels.data()));
  cv::Mat bgr;
  cv::cvtColor(src, bgr, cv::COLOR_RGB2BGR);
  std::vector<int> params = {cv::IMWRITE_JPEG_QUALITY, quality};
  params.insert(params.end(), options.begin(), options.end());
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".jpg", bgr, out, params)) throw std::runtime_error("JPEG encoding failed");
  return std::string(out.begin(), out.end());
}

// `jpeg` with an APP1 "Exif" segment right after SOI whose IFD0 holds one entry, Orientation = `orientation`
// (a SHORT, as the EXIF standard has it), in little-endian ("II") or big-endian ("MM") byte order.
inline std::string withExifOrientation(const std::string& jpeg, int orientation, bool bigEndian = false) {
  std::string tiff = bigEndian ? std::string("MM\0\x2a\0\0\0\x08", 8) : std::string("II\x2a\0\x08\0\0\0", 8);
  auto u16 = [&](std::uint16_t v) {
    tiff += static_cast<char>(bigEndian ? v >> 8 : v & 0xff);
    tiff += static_cast<char>(bigEndian ? v & 0xff : v >> 8);
  };
  u16(1);       // one IFD entry
  u16(0x0112);  // Orientation
  u16(3);       // SHORT
  u16(bigEndian ? 0 : 1);  // count 1 as a 32-bit value: two 16-bit halves in the file's order
  u16(bigEndian ? 1 : 0);
  u16(static_cast<std::uint16_t>(orientation));  // the value, left-justified in the 4-byte field
  u16(0);
  tiff += std::string(4, '\0');  // no next IFD
  const std::string payload = std::string("Exif\0\0", 6) + tiff;
  const std::size_t len = payload.size() + 2;
  std::string app1 = "\xff\xe1";
  app1 += static_cast<char>(len >> 8);
  app1 += static_cast<char>(len & 0xff);
  return jpeg.substr(0, 2) + app1 + payload + jpeg.substr(2);
}

// What a viewer shows for a stored image with EXIF orientation `o` (1 = as stored). From the EXIF definition of
// where the stored 0th row and 0th column go: 2 mirrored left-right, 3 rotated 180, 4 mirrored top-bottom, 5 the
// transpose, 6 rotated 90 degrees clockwise, 7 the transverse, 8 rotated 90 degrees counter-clockwise.
inline Image displayedImage(const Image& stored, int o) {
  const int W = stored.width, H = stored.height;
  const bool swap = o >= 5 && o <= 8;
  Image out(swap ? H : W, swap ? W : H, stored.channels);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      int sx = x, sy = y;  // the stored pixel shown at (x, y)
      switch (o) {
        case 2: sx = W - 1 - x; break;
        case 3: sx = W - 1 - x; sy = H - 1 - y; break;
        case 4: sy = H - 1 - y; break;
        case 5: sx = y; sy = x; break;
        case 6: sx = y; sy = H - 1 - x; break;
        case 7: sx = W - 1 - y; sy = H - 1 - x; break;
        case 8: sx = W - 1 - y; sy = x; break;
        default: break;
      }
      for (int c = 0; c < stored.channels; ++c) out.at(x, y)[c] = stored.at(sx, sy)[c];
    }
  return out;
}

// An OS/2 1.x bitmap (BITMAPCOREHEADER: 12 bytes, 16-bit width and height), bottom-up rows padded to 4 bytes:
// 24-bit BGR when `palette` is false, else 8-bit indices into a 256-entry palette of 3-byte BGR triples, entry
// i = (i, 255 - i, i / 2) as (B, G, R), each pixel's index (x * 10 + y) % 256.
inline std::string os2Bmp(const Image& rgb, bool palette = false) {
  const int w = rgb.width, h = rgb.height;
  const int bpp = palette ? 8 : 24;
  const int row = ((w * bpp / 8) + 3) / 4 * 4;
  const int paletteBytes = palette ? 256 * 3 : 0;
  std::string b = "BM";
  auto u32 = [&](std::uint32_t v) {
    for (int k = 0; k < 4; ++k) b += static_cast<char>((v >> (8 * k)) & 0xff);
  };
  auto u16 = [&](std::uint16_t v) {
    b += static_cast<char>(v & 0xff);
    b += static_cast<char>(v >> 8);
  };
  u32(static_cast<std::uint32_t>(14 + 12 + paletteBytes + row * h));
  u32(0);
  u32(static_cast<std::uint32_t>(14 + 12 + paletteBytes));
  u32(12);
  u16(static_cast<std::uint16_t>(w));
  u16(static_cast<std::uint16_t>(h));
  u16(1);
  u16(static_cast<std::uint16_t>(bpp));
  for (int i = 0; palette && i < 256; ++i) {
    b += static_cast<char>(i);
    b += static_cast<char>(255 - i);
    b += static_cast<char>(i / 2);
  }
  for (int y = h - 1; y >= 0; --y) {
    std::string r;
    for (int x = 0; x < w; ++x) {
      if (palette) {
        r += static_cast<char>((x * 10 + y) % 256);
      } else {
        const std::uint8_t* p = rgb.at(x, y);
        r += static_cast<char>(p[2]);
        r += static_cast<char>(p[1]);
        r += static_cast<char>(p[0]);
      }
    }
    r.resize(static_cast<std::size_t>(row), '\0');
    b += r;
  }
  return b;
}

// The RGB image os2Bmp(.., true) stores for a w x h picture.
inline Image os2PaletteImage(int w, int h) {
  Image img(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int i = (x * 10 + y) % 256;
      img.at(x, y)[0] = static_cast<std::uint8_t>(i / 2);
      img.at(x, y)[1] = static_cast<std::uint8_t>(255 - i);
      img.at(x, y)[2] = static_cast<std::uint8_t>(i);
    }
  return img;
}

// Headers alone, claiming w x h (for refusals that must come before decoding).
inline std::string pngHeaderClaiming(std::uint32_t w, std::uint32_t h) {
  std::string s = std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  for (std::uint32_t v : {w, h})
    for (int k = 3; k >= 0; --k) s += static_cast<char>((v >> (8 * k)) & 0xff);
  return s + std::string("\x08\x02\0\0\0\0\0\0\0", 9);
}
inline std::string bmpHeaderClaiming(std::int32_t w, std::int32_t h) {
  std::string b = "BM";
  for (std::uint32_t v : {1000u, 0u, 54u, 40u, static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h)})
    for (int k = 0; k < 4; ++k) b += static_cast<char>((v >> (8 * k)) & 0xff);
  return b + std::string("\x01\0\x18\0", 4) + std::string(24, '\0');
}
// Little-endian TIFF, one IFD with ImageWidth and ImageLength as LONGs.
inline std::string tiffHeaderClaiming(std::uint32_t w, std::uint32_t h) {
  std::string b("II\x2a\0\x08\0\0\0", 8);
  auto u16 = [&](std::uint16_t v) {
    b += static_cast<char>(v & 0xff);
    b += static_cast<char>(v >> 8);
  };
  auto u32 = [&](std::uint32_t v) {
    for (int k = 0; k < 4; ++k) b += static_cast<char>((v >> (8 * k)) & 0xff);
  };
  u16(2);
  for (auto [tag, v] : {std::pair<std::uint16_t, std::uint32_t>{256, w}, {257, h}}) {
    u16(tag);
    u16(4);
    u32(1);
    u32(v);
  }
  u32(0);
  return b;
}

}  // namespace fish::test
