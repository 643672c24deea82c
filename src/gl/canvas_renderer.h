#pragma once
// Draws the segmentation canvas: the photo, each part's mask tinted in its own colour, and the current part's
// stroke labels (foreground red, background blue), under a zoom/pan view, into its own framebuffer. The editor shows
// the result with ImGui::Image; tests read it back. Needs a current GL 4.5 context for its whole life.
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "geom/image.h"
#include "geom/part.h"
#include "geom/strokes.h"

namespace fish::gl {

// Screen pixel (relative to the canvas' top-left) = photo pixel * zoom + offset.
struct CanvasView {
  glm::vec2 offset{0.0f, 0.0f};
  float zoom = 1.0f;
};

struct CanvasStyle {
  bool showMasks = true;
  bool showStrokes = true;
  float maskOpacity = 0.45f;    // 0..1
  float strokeOpacity = 0.85f;  // 0..1
  std::array<float, 3> background{0.16f, 0.16f, 0.18f};  // outside the photo
};

class CanvasRenderer {
 public:
  CanvasRenderer();
  ~CanvasRenderer();
  CanvasRenderer(const CanvasRenderer&) = delete;
  CanvasRenderer& operator=(const CanvasRenderer&) = delete;

  // RGB (RGBA accepted, alpha ignored); resets part map and labels to empty. An empty image clears the photo
  // (render() then draws only the background).
  void setPhoto(const Image& rgb);
  // Per-pixel owner, photo size, row-major from the top-left: 0 = no part, 1 + partIndex(p) otherwise (values
  // above kPartCount draw as no part). Throws fish::Error(Software) on a size mismatch or before setPhoto.
  void setPartMap(const std::vector<std::uint8_t>& owners);
  void setLabels(const LabelMap& labels);  // photo size; the current part's marks; throws like setPartMap

  // Renders at `size` pixels; returns the GL name of the RGBA8 colour texture (valid until the next render or
  // destruction), or 0 when size has no area (nothing drawn). Throws fish::Error when view.zoom is not > 0.
  // Each canvas pixel shows the photo texel under its centre (nearest-neighbour at every zoom, via texelFetch).
  // The texture is stored top row first (texture row 0 = canvas top row), so ImGui::Image(id, size) with the
  // default uv0 = (0, 0), uv1 = (1, 1) shows it upright. Changes the texture bindings of units 0-2; other state
  // (framebuffer, viewport, program, vertex array, blend/depth/scissor/cull) is restored.
  unsigned render(glm::ivec2 size, const CanvasView& view, const CanvasStyle& style);
  // RGBA8 read-back of the last render, top row first (empty before the first render).
  Image readPixels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// CPU oracle of one canvas pixel's colour before view mapping (photo pixel x, y) — the same blend the shader does
// (canvas.frag), in float, rounded to nearest on the way to 8 bits; matches the GPU within 1 per channel.
std::array<std::uint8_t, 3> canvasBlend(const std::array<std::uint8_t, 3>& photo, std::uint8_t owner, Label label,
                                        const CanvasStyle& style);

}  // namespace fish::gl
