#pragma once
// Zoom and pan of the canvas, as plain math (no ImGui, no GL). Uses gl::CanvasView's convention:
//   canvas pixel (relative to the canvas' top-left, y down) = photo pixel * zoom + offset.
// Photo pixel coordinates are continuous: pixel (i, j) covers [i, i+1) x [j, j+1), its centre is (i + 0.5, j + 0.5).
#include <glm/vec2.hpp>

#include "gl/canvas_renderer.h"

namespace fish::editor {

inline constexpr float kMinZoom = 1.0f / 32.0f;
inline constexpr float kMaxZoom = 64.0f;

inline glm::vec2 photoToCanvas(const gl::CanvasView& v, glm::vec2 photo) { return photo * v.zoom + v.offset; }
inline glm::vec2 canvasToPhoto(const gl::CanvasView& v, glm::vec2 canvas) { return (canvas - v.offset) / v.zoom; }

// The whole photo centred in a canvas of `canvasSize` pixels, with `margin` canvas pixels on the tighter side.
gl::CanvasView fitView(glm::ivec2 photoSize, glm::vec2 canvasSize, float margin = 8.0f);

// Multiplies the zoom by `factor` (clamped to kMinZoom..kMaxZoom) keeping the photo point under `anchor` (canvas
// pixels) where it is.
gl::CanvasView zoomAround(const gl::CanvasView& v, glm::vec2 anchor, float factor);

}  // namespace fish::editor
