#pragma once
// Offscreen render target: a colour texture plus an optional depth renderbuffer in one framebuffer. The 3D
// viewport and the canvas each render into their own target; the editor shows target.color() with ImGui::Image
// and tests read it back. Sizes in pixels.
#include <glm/vec2.hpp>

#include "geom/image.h"
#include "gl/objects.h"

namespace fish::gl {

class RenderTarget {
 public:
  RenderTarget() = default;  // empty
  // depthFormat 0 means no depth attachment. Throws fish::Error when the framebuffer is incomplete.
  static RenderTarget create(glm::ivec2 size, GLenum colorFormat = GL_RGBA8, GLenum depthFormat = GL_DEPTH_COMPONENT24);

  bool empty() const { return m_framebuffer.empty(); }
  glm::ivec2 size() const { return m_size; }
  const Texture2D& color() const { return m_color; }
  const Framebuffer& framebuffer() const { return m_framebuffer; }

  // RGBA8 copy of the colour texture. Image row r is texture row r (GL row 0) unless flipY, which reverses the
  // rows: a render with GL's usual y-up clip space stores the picture's bottom row in GL row 0, so pass
  // flipY = true there to get the top row first.
  Image readRgba(bool flipY = false) const;

 private:
  Texture2D m_color;
  Renderbuffer m_depth;
  Framebuffer m_framebuffer;
  glm::ivec2 m_size{0, 0};
};

// Binds a target as the draw framebuffer with a viewport covering it; restores the previously bound draw
// framebuffer and viewport when destroyed, so rendering offscreen in the middle of a UI frame leaves it intact.
class TargetBinding {
 public:
  explicit TargetBinding(const RenderTarget& target);
  ~TargetBinding();
  TargetBinding(const TargetBinding&) = delete;
  TargetBinding& operator=(const TargetBinding&) = delete;

 private:
  GLint m_previousFramebuffer = 0;
  GLint m_previousViewport[4] = {};
};

}  // namespace fish::gl
