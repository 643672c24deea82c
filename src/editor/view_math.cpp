#include "editor/view_math.h"

#include <algorithm>
#include <cmath>

#include <glm/common.hpp>

namespace fish::editor {

gl::CanvasView fitView(glm::ivec2 photoSize, glm::vec2 canvasSize, float margin) {
  gl::CanvasView v;
  if (photoSize.x <= 0 || photoSize.y <= 0 || canvasSize.x <= 0.0f || canvasSize.y <= 0.0f) return v;
  const glm::vec2 avail = glm::max(canvasSize - 2.0f * margin, glm::vec2(1.0f));
  v.zoom = std::clamp(std::min(avail.x / static_cast<float>(photoSize.x), avail.y / static_cast<float>(photoSize.y)),
                      kMinZoom, kMaxZoom);
  // Whole canvas pixels for the offset, so a zoom of 1 maps photo pixels exactly onto screen pixels.
  const glm::vec2 extent = glm::vec2(photoSize) * v.zoom;
  v.offset = glm::floor((canvasSize - extent) * 0.5f);
  return v;
}

gl::CanvasView zoomAround(const gl::CanvasView& v, glm::vec2 anchor, float factor) {
  gl::CanvasView out = v;
  out.zoom = std::clamp(v.zoom * factor, kMinZoom, kMaxZoom);
  const glm::vec2 photo = canvasToPhoto(v, anchor);
  out.offset = anchor - photo * out.zoom;
  return out;
}

}  // namespace fish::editor
