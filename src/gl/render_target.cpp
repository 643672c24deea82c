#include "gl/render_target.h"

#include <algorithm>

namespace fish::gl {

RenderTarget RenderTarget::create(glm::ivec2 size, GLenum colorFormat, GLenum depthFormat) {
  RenderTarget t;
  t.m_color = Texture2D::create(size.x, size.y, colorFormat);
  t.m_framebuffer = Framebuffer::create();
  t.m_framebuffer.attachColor(t.m_color);
  if (depthFormat != 0) {
    t.m_depth = Renderbuffer::create(size.x, size.y, depthFormat);
    t.m_framebuffer.attachDepth(t.m_depth, depthFormat == GL_DEPTH24_STENCIL8 || depthFormat == GL_DEPTH32F_STENCIL8
                                               ? GL_DEPTH_STENCIL_ATTACHMENT
                                               : GL_DEPTH_ATTACHMENT);
  }
  t.m_framebuffer.checkComplete();
  t.m_size = size;
  return t;
}

Image RenderTarget::readRgba(bool flipY) const {
  Image image(m_size.x, m_size.y, 4);
  if (image.pixels.empty()) return image;
  m_color.download(GL_RGBA, GL_UNSIGNED_BYTE, image.pixels.data(), image.pixels.size());
  if (flipY) {
    const std::size_t row = static_cast<std::size_t>(m_size.x) * 4;
    for (int y = 0; y < m_size.y / 2; ++y)
      std::swap_ranges(image.at(0, y), image.at(0, y) + row, image.at(0, m_size.y - 1 - y));
  }
  return image;
}

TargetBinding::TargetBinding(const RenderTarget& target) {
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &m_previousFramebuffer);
  glGetIntegerv(GL_VIEWPORT, m_previousViewport);
  target.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
  glViewport(0, 0, target.size().x, target.size().y);
}

TargetBinding::~TargetBinding() {
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(m_previousFramebuffer));
  glViewport(m_previousViewport[0], m_previousViewport[1], m_previousViewport[2], m_previousViewport[3]);
}

}  // namespace fish::gl
