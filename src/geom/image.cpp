#include "image.h"

#include <algorithm>
#include <stdexcept>

namespace fish {

std::size_t Mask::area() const {
  return static_cast<std::size_t>(std::count_if(data.begin(), data.end(), [](std::uint8_t v) { return v != 0; }));
}

double iou(const Mask& a, const Mask& b) {
  if (a.width != b.width || a.height != b.height) throw std::invalid_argument("iou: masks of different sizes");
  std::size_t inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    inter += (x && y);
    uni += (x || y);
  }
  return uni == 0 ? 1.0 : static_cast<double>(inter) / static_cast<double>(uni);
}

Mask resampleMask(const Mask& in, int width, int height) {
  if (width == in.width && height == in.height) return in;
  Mask out(std::max(0, width), std::max(0, height));
  if (in.empty()) return out;
  constexpr int kSub = 4;  // sample points per axis
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      int inside = 0;
      for (int j = 0; j < kSub; ++j) {
        const int sy = std::min(in.height - 1, static_cast<int>((y + (j + 0.5) / kSub) * in.height / out.height));
        for (int i = 0; i < kSub; ++i) {
          const int sx = std::min(in.width - 1, static_cast<int>((x + (i + 0.5) / kSub) * in.width / out.width));
          inside += in.at(sx, sy) ? 1 : 0;
        }
      }
      out.set(x, y, 2 * inside >= kSub * kSub);
    }
  return out;
}

}  // namespace fish
