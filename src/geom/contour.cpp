#include "contour.h"

#include <array>
#include <cstdint>

namespace fish {

namespace {

// Moore neighbourhood, clockwise as seen on screen (y down): E, SE, S, SW, W, NW, N, NE.
constexpr std::array<glm::ivec2, 8> k_dirs = {{{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}}};

int dirIndex(glm::ivec2 d) {
  for (int i = 0; i < 8; ++i)
    if (k_dirs[i] == d) return i;
  return -1;
}

// Keeps only the largest 8-connected component of `mask`; returns the scan-order first pixel of it, or (-1, -1).
glm::ivec2 largestComponent(const Mask& mask, std::vector<std::uint8_t>& keep) {
  const int w = mask.width, h = mask.height;
  std::vector<int> label(static_cast<std::size_t>(w) * h, 0);
  std::vector<int> stack;
  int best = 0;
  std::size_t bestSize = 0;
  glm::ivec2 bestStart{-1, -1};
  int next = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      if (!mask.data[i] || label[i]) continue;
      ++next;
      std::size_t size = 0;
      stack.assign(1, static_cast<int>(i));
      label[i] = next;
      while (!stack.empty()) {
        const int j = stack.back();
        stack.pop_back();
        ++size;
        const int jx = j % w, jy = j / w;
        for (const glm::ivec2 d : k_dirs) {
          const int nx = jx + d.x, ny = jy + d.y;
          if (nx < 0 || ny < 0 || nx >= w || ny >= h) continue;
          const std::size_t k = static_cast<std::size_t>(ny) * w + nx;
          if (mask.data[k] && !label[k]) {
            label[k] = next;
            stack.push_back(static_cast<int>(k));
          }
        }
      }
      if (size > bestSize) {
        bestSize = size;
        best = next;
        bestStart = {x, y};
      }
    }
  }
  keep.assign(label.size(), 0);
  for (std::size_t i = 0; i < label.size(); ++i) keep[i] = (best != 0 && label[i] == best);
  return bestStart;
}

}  // namespace

Contour traceOuterContour(const Mask& mask) {
  std::vector<std::uint8_t> in;
  const glm::ivec2 s = largestComponent(mask, in);
  if (s.x < 0) return {};
  const int w = mask.width, h = mask.height;
  auto inside = [&](glm::ivec2 p) {
    return p.x >= 0 && p.y >= 0 && p.x < w && p.y < h && in[static_cast<std::size_t>(p.y) * w + p.x];
  };

  // Moore-neighbour tracing. `s` is the top-most, then left-most pixel, so its west neighbour is outside; the
  // search around the current pixel starts just after the last outside neighbour and turns clockwise.
  Contour out{s};
  glm::ivec2 p = s;
  int back = 4;  // index of a known-outside neighbour of p (west)
  int firstMove = -1;
  // Each boundary pixel is visited at most 4 times (once per side it borders), so this bound is never reached on
  // valid input; it only guards against an infinite loop.
  const std::size_t limit = 4 * static_cast<std::size_t>(w) * h + 8;
  while (out.size() < limit) {
    int d = -1;
    for (int k = 1; k <= 8; ++k) {
      const int c = (back + k) % 8;
      if (inside(p + k_dirs[c])) {
        d = c;
        break;
      }
    }
    if (d < 0) break;  // isolated pixel
    if (firstMove >= 0 && p == s) {
      // Back at the start: closed when the next move repeats the first one (Jacob's stopping criterion);
      // otherwise the start is a pinch point that the boundary passes again.
      if (d == firstMove) break;
      out.push_back(s);
    }
    if (firstMove < 0) firstMove = d;
    const glm::ivec2 q = p + k_dirs[d];
    const glm::ivec2 outsideN = p + k_dirs[(d + 7) % 8];  // the neighbour checked just before q, outside
    back = dirIndex(outsideN - q);
    p = q;
    if (p != s) out.push_back(p);
  }
  return out;
}

double signedArea(const Contour& c) {
  double a = 0.0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const glm::ivec2 p = c[i], q = c[(i + 1) % c.size()];
    a += static_cast<double>(p.x) * q.y - static_cast<double>(q.x) * p.y;
  }
  return 0.5 * a;
}

}  // namespace fish
