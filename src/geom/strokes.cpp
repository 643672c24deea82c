#include "strokes.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

namespace fish {

std::size_t LabelMap::count(Label l) const {
  const auto v = static_cast<std::uint8_t>(l);
  return static_cast<std::size_t>(std::count(data.begin(), data.end(), v));
}

namespace {

// Squared distance from p to segment ab.
float distSq(glm::vec2 p, glm::vec2 a, glm::vec2 b) {
  const glm::vec2 ab = b - a;
  const float len2 = glm::dot(ab, ab);
  const float t = len2 > 0.0f ? std::clamp(glm::dot(p - a, ab) / len2, 0.0f, 1.0f) : 0.0f;
  const glm::vec2 d = p - (a + t * ab);
  return glm::dot(d, d);
}

}  // namespace

void paintStroke(LabelMap& labels, const Stroke& stroke) {
  if (stroke.points.empty() || labels.empty() || !(stroke.radius > 0.0f)) return;
  const Label value = stroke.kind == StrokeKind::Foreground   ? Label::Foreground
                      : stroke.kind == StrokeKind::Background ? Label::Background
                                                              : Label::Unmarked;
  const float r = stroke.radius;
  const float r2 = r * r;
  const std::size_t n = stroke.points.size();
  // Each segment (or the single dot) paints the pixels whose centres lie within r of it.
  for (std::size_t i = 0; i < std::max<std::size_t>(n - 1, 1); ++i) {
    const glm::vec2 a = stroke.points[i];
    const glm::vec2 b = stroke.points[std::min(i + 1, n - 1)];
    if (!std::isfinite(a.x) || !std::isfinite(a.y) || !std::isfinite(b.x) || !std::isfinite(b.y)) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min(a.x, b.x) - r)));
    const int x1 = std::min(labels.width - 1, static_cast<int>(std::ceil(std::max(a.x, b.x) + r)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min(a.y, b.y) - r)));
    const int y1 = std::min(labels.height - 1, static_cast<int>(std::ceil(std::max(a.y, b.y) + r)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x)
        if (distSq({x + 0.5f, y + 0.5f}, a, b) <= r2) labels.set(x, y, value);
  }
}

LabelMap rasterizeStrokes(int width, int height, const LabelMap& base, const std::vector<Stroke>& strokes) {
  LabelMap out = (base.width == width && base.height == height) ? base : LabelMap(width, height);
  for (const Stroke& s : strokes) paintStroke(out, s);
  return out;
}

}  // namespace fish
