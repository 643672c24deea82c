#include "gl/canvas_renderer.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "geom/error.h"
#include "gl/objects.h"
#include "gl/render_target.h"
#include "gl/shaders.h"

namespace fish::gl {

namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ExitCode::Software, "CanvasRenderer: " + message); }

float clamp01(float v) { return std::clamp(v, 0.0f, 1.0f); }

// The same expression as blend() in canvas.frag (which is `precise`, so neither side fuses it into an fma).
float blend(float x, float y, float a) { return x + (y - x) * a; }

// 8-bit unorm to float as llvmpipe's texel fetch does it: times 1/255 (the spec's c / 255 may differ in the last
// bit, which is enough to move a value sitting on n + 0.5 across the rounding boundary).
float fromUnorm8(std::uint8_t v) { return static_cast<float>(v) * (1.0f / 255.0f); }

// Float to 8-bit unorm on store: round to nearest, ties to even (measured on llvmpipe: 10.5 -> 10, 11.5 -> 12;
// the spec only asks for "nearest"). nearbyint uses the default rounding mode, which is ties-to-even.
std::uint8_t toUnorm8(float v) { return static_cast<std::uint8_t>(std::nearbyint(clamp01(v) * 255.0f)); }

// Saves the capabilities the canvas pass needs off (blend, depth, scissor, cull), the program and the vertex
// array, and restores them, so the pass can run between UI draws without disturbing the caller's pipeline state.
class PipelineStateScope {
 public:
  PipelineStateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i) {
      m_enabled[i] = glIsEnabled(k_caps[i]);
      glDisable(k_caps[i]);
    }
    glGetIntegerv(GL_CURRENT_PROGRAM, &m_program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &m_vertexArray);
  }
  ~PipelineStateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i)
      if (m_enabled[i]) glEnable(k_caps[i]);
    glUseProgram(static_cast<GLuint>(m_program));
    glBindVertexArray(static_cast<GLuint>(m_vertexArray));
  }
  PipelineStateScope(const PipelineStateScope&) = delete;
  PipelineStateScope& operator=(const PipelineStateScope&) = delete;

 private:
  static constexpr std::array<GLenum, 4> k_caps = {GL_BLEND, GL_DEPTH_TEST, GL_SCISSOR_TEST, GL_CULL_FACE};
  std::array<GLboolean, 4> m_enabled{};
  GLint m_program = 0;
  GLint m_vertexArray = 0;
};

}  // namespace

struct CanvasRenderer::Impl {
  Program program;
  VertexArray emptyVertexArray;  // the full-screen triangle comes from gl_VertexID
  Texture2D photo;               // GL_RGB8
  Texture2D owners;              // GL_R8UI
  Texture2D labels;              // GL_R8UI
  glm::ivec2 photoSize{0, 0};
  RenderTarget target;           // GL_RGBA8, no depth; canvas row y = texture row y (top row first)

  // Overlays must cover the photo exactly: one byte per photo pixel.
  void requireOverlaySize(std::size_t count, const std::string& what) const {
    if (photo.empty()) fail(what + " set before a photo");
    const std::size_t pixels = static_cast<std::size_t>(photoSize.x) * static_cast<std::size_t>(photoSize.y);
    if (count != pixels)
      fail(what + " has " + std::to_string(count) + " values, the " + std::to_string(photoSize.x) + "x" +
           std::to_string(photoSize.y) + " photo " + std::to_string(pixels) + " pixels");
  }
};

CanvasRenderer::CanvasRenderer() : m_impl(std::make_unique<Impl>()) {
  m_impl->program =
      Program::fromSources(shaderSource("canvas.vert"), "canvas.vert", shaderSource("canvas.frag"), "canvas.frag");
  m_impl->emptyVertexArray = VertexArray::create();
  std::array<glm::vec3, kPartCount> colors{};
  for (Part p : kAllParts) {
    const auto c = partColor(p);
    colors[static_cast<std::size_t>(partIndex(p))] = glm::vec3(c[0], c[1], c[2]) / 255.0f;
  }
  m_impl->program.setUniform("u_partColors", std::span<const glm::vec3>(colors));
}

CanvasRenderer::~CanvasRenderer() = default;

void CanvasRenderer::setPhoto(const Image& rgb) {
  Impl& d = *m_impl;
  if (rgb.empty()) {  // no photo: render() then draws only the background
    d.photo = Texture2D();
    d.owners = Texture2D();
    d.labels = Texture2D();
    d.photoSize = {0, 0};
    return;
  }
  if (rgb.channels != 3 && rgb.channels != 4)
    fail("photo has " + std::to_string(rgb.channels) + " channels, expected 3 (RGB) or 4 (RGBA, alpha ignored)");
  if (rgb.pixels.size() != static_cast<std::size_t>(rgb.width) * rgb.height * rgb.channels)
    fail("photo has " + std::to_string(rgb.pixels.size()) + " bytes, not width * height * channels");
  if (d.photoSize != glm::ivec2(rgb.width, rgb.height) || d.photo.empty()) {
    d.photo = Texture2D::create(rgb.width, rgb.height, GL_RGB8);
    d.owners = Texture2D::create(rgb.width, rgb.height, GL_R8UI);
    d.labels = Texture2D::create(rgb.width, rgb.height, GL_R8UI);
    d.photoSize = {rgb.width, rgb.height};
  }
  d.photo.upload(rgb.channels == 3 ? GL_RGB : GL_RGBA, GL_UNSIGNED_BYTE, rgb.pixels.data());
  const std::vector<std::uint8_t> zeros(static_cast<std::size_t>(rgb.width) * rgb.height, 0);
  d.owners.upload(GL_RED_INTEGER, GL_UNSIGNED_BYTE, zeros.data());
  d.labels.upload(GL_RED_INTEGER, GL_UNSIGNED_BYTE, zeros.data());
}

void CanvasRenderer::setPartMap(const std::vector<std::uint8_t>& owners) {
  m_impl->requireOverlaySize(owners.size(), "part map");
  m_impl->owners.upload(GL_RED_INTEGER, GL_UNSIGNED_BYTE, owners.data());
}

void CanvasRenderer::setLabels(const LabelMap& labels) {
  if (!m_impl->photo.empty() && (labels.width != m_impl->photoSize.x || labels.height != m_impl->photoSize.y))
    fail("label map is " + std::to_string(labels.width) + "x" + std::to_string(labels.height) + ", the photo " +
         std::to_string(m_impl->photoSize.x) + "x" + std::to_string(m_impl->photoSize.y));
  m_impl->requireOverlaySize(labels.data.size(), "label map");
  m_impl->labels.upload(GL_RED_INTEGER, GL_UNSIGNED_BYTE, labels.data.data());
}

unsigned CanvasRenderer::render(glm::ivec2 size, const CanvasView& view, const CanvasStyle& style) {
  Impl& d = *m_impl;
  if (size.x <= 0 || size.y <= 0) {
    d.target = RenderTarget();
    return 0;
  }
  if (!(view.zoom > 0.0f) || !std::isfinite(view.zoom))
    fail("zoom must be positive and finite, got " + std::to_string(view.zoom));
  if (d.target.size() != size) d.target = RenderTarget::create(size, GL_RGBA8, 0);

  const Program& p = d.program;
  p.setUniform("u_photoSize", d.photo.empty() ? glm::ivec2(0, 0) : d.photoSize);
  p.setUniform("u_offset", view.offset);
  p.setUniform("u_zoom", view.zoom);
  p.setUniform("u_background", glm::vec3(style.background[0], style.background[1], style.background[2]));
  p.setUniform("u_showMasks", style.showMasks);
  p.setUniform("u_showStrokes", style.showStrokes);
  p.setUniform("u_maskOpacity", clamp01(style.maskOpacity));
  p.setUniform("u_strokeOpacity", clamp01(style.strokeOpacity));

  {
    PipelineStateScope state;
    TargetBinding binding(d.target);
    d.photo.bind(0);  // binding 0 etc. in canvas.frag; an empty texture unbinds the unit
    d.owners.bind(1);
    d.labels.bind(2);
    p.use();
    d.emptyVertexArray.bind();
    glDrawArrays(GL_TRIANGLES, 0, 3);
  }
  return d.target.color().id();
}

Image CanvasRenderer::readPixels() const {
  if (m_impl->target.empty()) return Image();
  return m_impl->target.readRgba(false);  // already top row first: see Impl::target
}

std::array<std::uint8_t, 3> canvasBlend(const std::array<std::uint8_t, 3>& photo, std::uint8_t owner, Label label,
                                        const CanvasStyle& style) {
  float c[3] = {fromUnorm8(photo[0]), fromUnorm8(photo[1]), fromUnorm8(photo[2])};
  if (style.showMasks && owner > 0 && owner <= kPartCount) {
    const auto part = partColor(static_cast<Part>(owner - 1));
    const float a = clamp01(style.maskOpacity);
    for (int i = 0; i < 3; ++i) c[i] = blend(c[i], part[std::size_t(i)] / 255.0f, a);
  }
  if (style.showStrokes && (label == Label::Foreground || label == Label::Background)) {
    const float target[3] = {label == Label::Foreground ? 1.0f : 0.0f, 0.0f, label == Label::Background ? 1.0f : 0.0f};
    const float a = clamp01(style.strokeOpacity);
    for (int i = 0; i < 3; ++i) c[i] = blend(c[i], target[i], a);
  }
  return {toUnorm8(c[0]), toUnorm8(c[1]), toUnorm8(c[2])};
}

}  // namespace fish::gl
