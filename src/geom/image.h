#pragma once
// Plain 8-bit raster types shared by every layer. No codec here: decoding and encoding live in src/seg.
// All images are row-major, origin top-left, x to the right, y down, tightly packed (stride = width * channels).
#include <cstdint>
#include <vector>

namespace fish {

// Interleaved 8-bit image. channels is 3 (R, G, B) for photos and 4 (R, G, B, A) for cut-out textures.
struct Image {
  int width = 0;
  int height = 0;
  int channels = 0;
  std::vector<std::uint8_t> pixels;  // size width * height * channels

  Image() = default;
  Image(int w, int h, int c, std::uint8_t fill = 0)
      : width(w), height(h), channels(c), pixels(static_cast<std::size_t>(w) * h * c, fill) {}
  bool empty() const { return width <= 0 || height <= 0 || pixels.empty(); }
  std::uint8_t* at(int x, int y) { return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels; }
  const std::uint8_t* at(int x, int y) const {
    return pixels.data() + (static_cast<std::size_t>(y) * width + x) * channels;
  }
  bool operator==(const Image&) const = default;
};

// Binary mask: 0 outside, 255 inside. Photo size unless stated otherwise.
struct Mask {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // size width * height, each 0 or 255

  Mask() = default;
  Mask(int w, int h, std::uint8_t fill = 0) : width(w), height(h), data(static_cast<std::size_t>(w) * h, fill) {}
  bool empty() const { return width <= 0 || height <= 0; }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width && y < height; }
  bool at(int x, int y) const { return data[static_cast<std::size_t>(y) * width + x] != 0; }
  void set(int x, int y, bool v) { data[static_cast<std::size_t>(y) * width + x] = v ? 255 : 0; }
  std::size_t area() const;  // number of inside pixels
  bool operator==(const Mask&) const = default;
};

// Intersection over union of two masks of the same size (1 when both are empty).
double iou(const Mask& a, const Mask& b);

// `in` resampled to width x height (each >= 0) by 4 x 4 point samples per output pixel, inside when at least half of
// them are (a box filter with a majority vote; the fit's --size). Same size: a copy; an empty input: all outside.
Mask resampleMask(const Mask& in, int width, int height);

}  // namespace fish
