#include "texture_fill.h"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <deque>
#include <vector>

namespace fish {

namespace {

// One pyramid level: colour (normalised, not premultiplied) and coverage weight in [0, 1].
struct Level {
  int w = 0, h = 0;
  std::vector<std::array<float, 3>> color;
  std::vector<float> weight;
  Level(int ww, int hh) : w(ww), h(hh), color(static_cast<std::size_t>(ww) * hh), weight(color.size(), 0.0f) {}
  std::size_t at(int x, int y) const { return static_cast<std::size_t>(y) * w + x; }
};

// Bilinear sample of a level's colour at continuous texel coordinates (texel centres at integers), clamped.
std::array<float, 3> bilinear(const Level& l, float x, float y) {
  x = std::clamp(x, 0.0f, static_cast<float>(l.w - 1));
  y = std::clamp(y, 0.0f, static_cast<float>(l.h - 1));
  const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
  const int x1 = std::min(x0 + 1, l.w - 1), y1 = std::min(y0 + 1, l.h - 1);
  const float fx = x - static_cast<float>(x0), fy = y - static_cast<float>(y0);
  std::array<float, 3> out{};
  for (int c = 0; c < 3; ++c) {
    const float top = l.color[l.at(x0, y0)][c] * (1 - fx) + l.color[l.at(x1, y0)][c] * fx;
    const float bottom = l.color[l.at(x0, y1)][c] * (1 - fx) + l.color[l.at(x1, y1)][c] * fx;
    out[c] = top * (1 - fy) + bottom * fy;
  }
  return out;
}

}  // namespace

void fillTransparentColors(Image& img, const TextureFillOptions& opt) {
  if (img.channels != 4 || img.empty() || img.pixels.size() != static_cast<std::size_t>(img.width) * img.height * 4)
    return;
  const int W = img.width, H = img.height;
  std::vector<char> opaque(static_cast<std::size_t>(W) * H, 0);
  int bx0 = INT_MAX, by0 = INT_MAX, bx1 = INT_MIN, by1 = INT_MIN;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (img.at(x, y)[3] >= opt.opaqueAlpha) {
        opaque[static_cast<std::size_t>(y) * W + x] = 1;
        bx0 = std::min(bx0, x);
        by0 = std::min(by0, y);
        bx1 = std::max(bx1, x);
        by1 = std::max(by1, y);
      }
  if (bx0 > bx1) return;
  // Sources: opaque texels more than erodeTexels steps from any non-opaque texel (a breadth-first distance from the
  // non-opaque ones; the image border is not a non-opaque texel).
  std::vector<char> source(opaque);
  if (opt.erodeTexels > 0) {
    std::vector<int> dist(opaque.size(), INT_MAX);
    std::deque<int> queue;
    for (int i = 0; i < W * H; ++i)
      if (!opaque[static_cast<std::size_t>(i)]) {
        dist[static_cast<std::size_t>(i)] = 0;
        queue.push_back(i);
      }
    while (!queue.empty()) {
      const int i = queue.front();
      queue.pop_front();
      const int d = dist[static_cast<std::size_t>(i)];
      if (d >= opt.erodeTexels) continue;
      const int x = i % W, y = i / W;
      const int next[4][2] = {{x - 1, y}, {x + 1, y}, {x, y - 1}, {x, y + 1}};
      for (const auto& q : next) {
        if (q[0] < 0 || q[1] < 0 || q[0] >= W || q[1] >= H) continue;
        const int j = q[1] * W + q[0];
        if (dist[static_cast<std::size_t>(j)] <= d + 1) continue;
        dist[static_cast<std::size_t>(j)] = d + 1;
        source[static_cast<std::size_t>(j)] = 0;
        queue.push_back(j);
      }
    }
    // A mask thinner than the erosion everywhere has no interior: keep its texels as they are.
    if (std::find(source.begin(), source.end(), 1) == source.end()) source = opaque;
  }

  // The region written: the opaque bounding box plus the margin.
  const int m = std::max(opt.margin, 0);
  const int x0 = std::max(bx0 - m, 0), y0 = std::max(by0 - m, 0);
  const int x1 = std::min(bx1 + m, W - 1), y1 = std::min(by1 + m, H - 1);
  const int rw = x1 - x0 + 1, rh = y1 - y0 + 1;

  // Push: level 0 is the region; each next level halves it, averaging the children's colours by weight.
  std::vector<Level> levels;
  levels.emplace_back(rw, rh);
  {
    Level& l = levels.back();
    for (int y = 0; y < rh; ++y)
      for (int x = 0; x < rw; ++x) {
        if (!source[static_cast<std::size_t>(y + y0) * W + (x + x0)]) continue;
        const std::uint8_t* p = img.at(x + x0, y + y0);
        l.color[l.at(x, y)] = {static_cast<float>(p[0]), static_cast<float>(p[1]), static_cast<float>(p[2])};
        l.weight[l.at(x, y)] = 1.0f;
      }
  }
  while (levels.back().w > 1 || levels.back().h > 1) {
    const Level& f = levels.back();
    Level c((f.w + 1) / 2, (f.h + 1) / 2);
    for (int y = 0; y < c.h; ++y)
      for (int x = 0; x < c.w; ++x) {
        float sw = 0.0f;
        std::array<float, 3> sc{};
        for (int dy = 0; dy < 2; ++dy)
          for (int dx = 0; dx < 2; ++dx) {
            const int fx = 2 * x + dx, fy = 2 * y + dy;
            if (fx >= f.w || fy >= f.h) continue;
            const float w = f.weight[f.at(fx, fy)];
            sw += w;
            for (int k = 0; k < 3; ++k) sc[k] += w * f.color[f.at(fx, fy)][k];
          }
        if (sw > 0.0f) {
          for (int k = 0; k < 3; ++k) c.color[c.at(x, y)][k] = sc[k] / sw;
          c.weight[c.at(x, y)] = std::min(sw, 1.0f);
        }
      }
    levels.push_back(std::move(c));
  }
  // Pull: from the coarsest level down, each texel blends its own colour with the coarser level's by its weight.
  for (std::size_t li = levels.size() - 1; li-- > 0;) {
    Level& f = levels[li];
    const Level& c = levels[li + 1];
    for (int y = 0; y < f.h; ++y)
      for (int x = 0; x < f.w; ++x) {
        const std::size_t i = f.at(x, y);
        const float w = f.weight[i];
        if (w >= 1.0f) continue;
        const std::array<float, 3> up = bilinear(c, (static_cast<float>(x) + 0.5f) * 0.5f - 0.5f,
                                                 (static_cast<float>(y) + 0.5f) * 0.5f - 0.5f);
        for (int k = 0; k < 3; ++k) f.color[i][k] = w * f.color[i][k] + (1.0f - w) * up[k];
        f.weight[i] = 1.0f;
      }
  }
  const Level& l = levels.front();
  for (int y = 0; y < rh; ++y)
    for (int x = 0; x < rw; ++x) {
      if (source[static_cast<std::size_t>(y + y0) * W + (x + x0)]) continue;
      std::uint8_t* p = img.at(x + x0, y + y0);
      for (int k = 0; k < 3; ++k)
        p[k] = static_cast<std::uint8_t>(std::clamp(std::lround(l.color[l.at(x, y)][k]), 0L, 255L));
    }
}

}  // namespace fish
