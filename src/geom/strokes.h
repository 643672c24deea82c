#pragma once
// Scribbles. A part's marks are a base label map (e.g. an imported scribble PNG) with vector strokes painted
// over it in order. Coordinates are photo pixels, origin top-left; a stroke covers every pixel whose centre is
// within `radius` of its polyline.
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>

namespace fish {

enum class Label : std::uint8_t { Unmarked = 0, Foreground = 1, Background = 2 };

enum class StrokeKind : std::uint8_t { Foreground = 1, Background = 2, Erase = 3 };

struct Stroke {
  StrokeKind kind = StrokeKind::Foreground;
  float radius = 3.0f;             // pixels, > 0
  std::vector<glm::vec2> points;   // polyline in photo pixels; one point = a dot
  bool operator==(const Stroke&) const = default;
};

// Per-pixel labels, photo size. Values are Label.
struct LabelMap {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;

  LabelMap() = default;
  LabelMap(int w, int h) : width(w), height(h), data(static_cast<std::size_t>(w) * h, 0) {}
  bool empty() const { return width <= 0 || height <= 0; }
  Label at(int x, int y) const { return static_cast<Label>(data[static_cast<std::size_t>(y) * width + x]); }
  void set(int x, int y, Label l) { data[static_cast<std::size_t>(y) * width + x] = static_cast<std::uint8_t>(l); }
  std::size_t count(Label l) const;
  bool operator==(const LabelMap&) const = default;
};

// Paints one stroke into `labels` (clipped to its bounds). Erase strokes reset pixels to Unmarked.
void paintStroke(LabelMap& labels, const Stroke& stroke);

// `base` (or an empty map of width x height when base is empty) with `strokes` painted over it in order.
LabelMap rasterizeStrokes(int width, int height, const LabelMap& base, const std::vector<Stroke>& strokes);

}  // namespace fish
