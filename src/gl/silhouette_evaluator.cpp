#include "gl/silhouette_evaluator.h"

#include <algorithm>
#include <chrono>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <glm/common.hpp>

#include "geom/error.h"
#include "gl/objects.h"
#include "gl/render_target.h"
#include "gl/shaders.h"

namespace fish::gl {

PixelBox maskBounds(const Mask& mask) {
  PixelBox box{mask.width, mask.height, 0, 0};
  for (int y = 0; y < mask.height; ++y) {
    const std::uint8_t* row = mask.data.data() + static_cast<std::size_t>(y) * mask.width;
    for (int x = 0; x < mask.width; ++x) {
      if (row[x] == 0) continue;
      box.x0 = std::min(box.x0, x);
      box.x1 = std::max(box.x1, x + 1);
      box.y0 = std::min(box.y0, y);
      box.y1 = std::max(box.y1, y + 1);
    }
  }
  return box.empty() ? PixelBox{} : box;
}

Placement fitToBox(glm::dvec2 modelMin, glm::dvec2 modelMax, const PixelBox& target, bool modelYUp, bool mirrorX) {
  Placement p;
  const glm::dvec2 lo(target.x0, target.y0), hi(target.x1, target.y1);
  for (int a = 0; a < 2; ++a) {
    const double extent = modelMax[a] - modelMin[a];
    const bool flip = a == 1 ? modelYUp : mirrorX;
    if (!(extent > 0.0)) {
      p.scale[a] = 0.0;
      p.offset[a] = 0.5 * (lo[a] + hi[a]);
      continue;
    }
    const double s = (hi[a] - lo[a]) / extent;
    p.scale[a] = flip ? -s : s;
    p.offset[a] = flip ? hi[a] + s * modelMin[a] : lo[a] - s * modelMin[a];
  }
  return p;
}

std::string_view countPathName(CountPath path) {
  switch (path) {
    case CountPath::Readback: return "readback";
    case CountPath::OcclusionQuery: return "occlusion";
    case CountPath::Compute: return "compute";
  }
  return "?";
}

namespace {

void deleteQuery(GLuint id) { glDeleteQueries(1, &id); }
using Query = detail::UniqueName<&deleteQuery>;

// Saves what an evaluation changes and restores it (an evaluation may run between UI draws in the editor).
class EvalStateScope {
 public:
  EvalStateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i) m_enabled[i] = glIsEnabled(k_caps[i]);
    for (GLenum cap : k_caps) glDisable(cap);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &m_drawFramebuffer);
    glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &m_readFramebuffer);
    glGetIntegerv(GL_VIEWPORT, m_viewport);
    glGetIntegerv(GL_SCISSOR_BOX, m_scissor);
    glGetIntegerv(GL_CURRENT_PROGRAM, &m_program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &m_vertexArray);
    glGetBooleanv(GL_COLOR_WRITEMASK, m_colorMask);
    glGetFloatv(GL_COLOR_CLEAR_VALUE, m_clearColor);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &m_activeTexture);
    for (int u = 0; u < 2; ++u) {
      glActiveTexture(GL_TEXTURE0 + u);
      glGetIntegerv(GL_TEXTURE_BINDING_2D, &m_textures[u]);
      glGetIntegerv(GL_SAMPLER_BINDING, &m_samplers[u]);
      glBindSampler(u, 0);  // a sampler object would override the textures' own (nearest) filters
    }
    glActiveTexture(static_cast<GLenum>(m_activeTexture));
    glGetIntegeri_v(GL_SHADER_STORAGE_BUFFER_BINDING, 0, &m_ssbo);
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glEnable(GL_SCISSOR_TEST);
  }
  ~EvalStateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i) (m_enabled[i] ? glEnable : glDisable)(k_caps[i]);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(m_drawFramebuffer));
    glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(m_readFramebuffer));
    glViewport(m_viewport[0], m_viewport[1], m_viewport[2], m_viewport[3]);
    glScissor(m_scissor[0], m_scissor[1], m_scissor[2], m_scissor[3]);
    glUseProgram(static_cast<GLuint>(m_program));
    glBindVertexArray(static_cast<GLuint>(m_vertexArray));
    glColorMask(m_colorMask[0], m_colorMask[1], m_colorMask[2], m_colorMask[3]);
    glClearColor(m_clearColor[0], m_clearColor[1], m_clearColor[2], m_clearColor[3]);
    for (int u = 0; u < 2; ++u) {
      glBindTextureUnit(u, static_cast<GLuint>(m_textures[u]));
      glBindSampler(u, static_cast<GLuint>(m_samplers[u]));
    }
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, static_cast<GLuint>(m_ssbo));
  }
  EvalStateScope(const EvalStateScope&) = delete;
  EvalStateScope& operator=(const EvalStateScope&) = delete;

 private:
  static constexpr std::array<GLenum, 7> k_caps = {GL_DEPTH_TEST, GL_STENCIL_TEST, GL_BLEND,         GL_CULL_FACE,
                                                   GL_SCISSOR_TEST, GL_RASTERIZER_DISCARD, GL_COLOR_LOGIC_OP};
  std::array<GLboolean, k_caps.size()> m_enabled{};
  GLint m_drawFramebuffer = 0, m_readFramebuffer = 0, m_viewport[4] = {}, m_scissor[4] = {};
  GLint m_program = 0, m_vertexArray = 0, m_activeTexture = 0, m_textures[2] = {}, m_samplers[2] = {}, m_ssbo = 0;
  GLboolean m_colorMask[4] = {};
  GLfloat m_clearColor[4] = {};
};

}  // namespace

// What is drawn and counted lives in a frame: a window `box` of the target (target pixels) with its own silhouette
// framebuffer and copy of the target. Two of them: the whole target, and its bounding box. The default placement
// never leaves the box, so evaluations use the box frame: a smaller framebuffer has fewer llvmpipe tiles to set up
// and clear (fit_bench: 176 vs 227 us per evaluation at 341x213 on the paper's setting).
struct EvalFrame {
  PixelBox box;             // target pixels covered; frame pixel (0, 0) = target pixel (box.x0, box.y0)
  RenderTarget silhouette;  // R8, box size
  Texture2D targetTexture;  // R8, the target mask inside the box
  Framebuffer empty;        // no attachments: the occlusion pass samples the silhouette texture without a loop

  static EvalFrame create(const Mask& target, const PixelBox& box) {
    EvalFrame f;
    f.box = box;
    const glm::ivec2 size(box.width(), box.height());
    f.silhouette = RenderTarget::create(size, GL_R8, 0);
    f.targetTexture = Texture2D::create(size.x, size.y, GL_R8);
    std::vector<std::uint8_t> crop(static_cast<std::size_t>(size.x) * size.y);
    for (int y = 0; y < size.y; ++y)
      std::memcpy(crop.data() + static_cast<std::size_t>(y) * size.x,
                  target.data.data() + static_cast<std::size_t>(box.y0 + y) * target.width + box.x0, size.x);
    f.targetTexture.upload(GL_RED, GL_UNSIGNED_BYTE, crop.data());  // mask row r -> GL row r
    f.empty = Framebuffer::create();
    glNamedFramebufferParameteri(f.empty.id(), GL_FRAMEBUFFER_DEFAULT_WIDTH, size.x);
    glNamedFramebufferParameteri(f.empty.id(), GL_FRAMEBUFFER_DEFAULT_HEIGHT, size.y);
    return f;
  }
  bool holds(const PixelBox& r) const { return r.x0 >= box.x0 && r.y0 >= box.y0 && r.x1 <= box.x1 && r.y1 <= box.y1; }
};

struct SilhouetteEvaluator::Impl {
  EvalFrame frames[2];  // 0: the whole target, 1: its bounding box
  Program drawProgram, xorProgram, computeProgram;
  VertexArray triangles, noAttributes;
  Buffer vertices, indices, counter;
  std::size_t vertexCapacity = 0, indexCapacity = 0;
  std::vector<std::uint32_t> uploadedIndices;  // skip the index upload when the topology is unchanged
  Query query;
  std::vector<std::uint8_t> readback;
};

SilhouetteEvaluator::SilhouetteEvaluator(const Mask& target, bool modelYUp, CountPath path)
    : m_impl(std::make_unique<Impl>()), m_target(target), m_modelYUp(modelYUp), m_path(path) {
  if (target.empty() || target.data.size() != static_cast<std::size_t>(target.width) * target.height)
    throw Error(ExitCode::DataErr, "silhouette target mask is empty");
  for (std::uint8_t& v : m_target.data) v = v != 0 ? 255 : 0;
  m_targetArea = m_target.area();
  m_targetBox = maskBounds(m_target);
  if (m_targetArea == 0) throw Error(ExitCode::DataErr, "silhouette target mask has no inside pixels");

  Impl& g = *m_impl;
  g.frames[0] = EvalFrame::create(m_target, PixelBox{0, 0, m_target.width, m_target.height});
  g.frames[1] = EvalFrame::create(m_target, m_targetBox);

  g.drawProgram = Program::fromSources(shaderSource("silhouette2d.vert"), "silhouette2d.vert",
                                       shaderSource("silhouette2d.frag"), "silhouette2d.frag");
  g.xorProgram = Program::fromSources(shaderSource("xor_count.vert"), "xor_count.vert", shaderSource("xor_count.frag"),
                                      "xor_count.frag");
  const Shader cs = Shader::compile(GL_COMPUTE_SHADER, shaderSource("xor_count.comp"), "xor_count.comp");
  g.computeProgram = Program::link({&cs}, "xor_count.comp");

  g.vertices = Buffer::create();
  g.indices = Buffer::create();
  g.counter = Buffer::create();
  const GLuint zero = 0;
  g.counter.setData(&zero, sizeof zero, GL_DYNAMIC_READ);
  g.triangles = VertexArray::create();
  g.noAttributes = VertexArray::create();
  g.triangles.setAttribute(0, 0, 2, GL_FLOAT, 0);
  GLuint q = 0;
  glCreateQueries(GL_SAMPLES_PASSED, 1, &q);
  g.query = Query(q);
}

SilhouetteEvaluator::~SilhouetteEvaluator() = default;

namespace {

void checkTriangles(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  if (indices.size() % 3 != 0)
    throw Error(ExitCode::DataErr, "silhouette: index count " + std::to_string(indices.size()) +
                                       " is not a multiple of 3");
  for (std::uint32_t i : indices)
    if (i >= positions.size())
      throw Error(ExitCode::DataErr, "silhouette: index " + std::to_string(i) + " out of range (" +
                                         std::to_string(positions.size()) + " vertices)");
  for (const glm::vec2& p : positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw Error(ExitCode::DataErr, "silhouette: non-finite vertex");
}

// Region to clear and count: the target's box, grown by the placed model's box (rounded outward), in the image.
PixelBox countRegion(const PixelBox& targetBox, const Placement& pl, std::span<const glm::vec2> positions,
                     std::span<const std::uint32_t> indices, int width, int height) {
  PixelBox r = targetBox;
  if (indices.empty()) return r;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (std::uint32_t i : indices) {
    const glm::dvec2 p = pl.apply(glm::dvec2(positions[i]));
    x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
  }
  auto clampi = [](double v, int hi) { return static_cast<int>(std::clamp(v, 0.0, double(hi))); };
  // Pixel c can be covered only when its centre c + 0.5 is in [lo, hi]; the 0.01 px margin is wider than the
  // driver's vertex snapping (1/256 px on llvmpipe) and float rounding. The default placement maps the model's box
  // exactly onto the target's, so the region is then the target's box.
  r.x0 = std::min(r.x0, clampi(std::ceil(x0 - 0.51), width));
  r.y0 = std::min(r.y0, clampi(std::ceil(y0 - 0.51), height));
  r.x1 = std::max(r.x1, clampi(std::floor(x1 - 0.49) + 1, width));
  r.y1 = std::max(r.y1, clampi(std::floor(y1 - 0.49) + 1, height));
  return r;
}

}  // namespace

Placement SilhouetteEvaluator::placementFor(std::span<const glm::vec2> positions,
                                            std::span<const std::uint32_t> indices) const {
  glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (std::uint32_t i : indices) {
    if (i >= positions.size()) continue;  // checked by the callers that draw
    lo = glm::min(lo, glm::dvec2(positions[i]));
    hi = glm::max(hi, glm::dvec2(positions[i]));
  }
  if (indices.empty()) lo = hi = glm::dvec2(0.0);
  return fitToBox(lo, hi, m_targetBox, m_modelYUp, m_mirrorX);
}

std::uint64_t SilhouetteEvaluator::error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  checkTriangles(positions, indices);
  return error(positions, indices, placementFor(positions, indices));
}

std::uint64_t SilhouetteEvaluator::error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                                         const Placement& placement) {
  checkTriangles(positions, indices);
  ++m_evaluations;
  Impl& g = *m_impl;
  const PixelBox region = countRegion(m_targetBox, placement, positions, indices, m_target.width, m_target.height);
  EvalStateScope scope;
  const int frameIndex = g.frames[1].holds(region) ? 1 : 0;
  const EvalFrame& frame = g.frames[frameIndex];
  drawSilhouette(positions, indices, placement, region, frameIndex);
  const int w = region.width(), h = region.height();
  const int fx = region.x0 - frame.box.x0, fy = region.y0 - frame.box.y0;  // region in frame pixels
  switch (m_path) {
    case CountPath::Readback: {
      g.readback.resize(static_cast<std::size_t>(w) * h);
      frame.silhouette.framebuffer().read(fx, fy, w, h, GL_RED, GL_UNSIGNED_BYTE, g.readback.data(),
                                          g.readback.size());
      std::uint64_t count = 0;
      for (int y = 0; y < h; ++y) {
        const std::uint8_t* a = g.readback.data() + static_cast<std::size_t>(y) * w;
        const std::uint8_t* b = m_target.data.data() + static_cast<std::size_t>(region.y0 + y) * m_target.width + region.x0;
        unsigned rowCount = 0;  // values are 0 or 255: a != b is the XOR (the loop vectorises)
        for (int x = 0; x < w; ++x) rowCount += a[x] != b[x];
        count += rowCount;
      }
      return count;
    }
    case CountPath::OcclusionQuery: {
      frame.empty.bind(GL_DRAW_FRAMEBUFFER);
      g.xorProgram.use();
      g.noAttributes.bind();
      frame.targetTexture.bind(0);
      frame.silhouette.color().bind(1);
      glBeginQuery(GL_SAMPLES_PASSED, g.query.id());
      glDrawArrays(GL_TRIANGLES, 0, 3);
      glEndQuery(GL_SAMPLES_PASSED);
      GLuint64 count = 0;
      glGetQueryObjectui64v(g.query.id(), GL_QUERY_RESULT, &count);
      return count;
    }
    case CountPath::Compute: {
      const GLuint zero = 0;
      g.counter.setSubData(0, &zero, sizeof zero);
      g.computeProgram.use();
      glProgramUniform4i(g.computeProgram.id(), g.computeProgram.uniformLocation("u_region"), fx, fy, fx + w, fy + h);
      frame.targetTexture.bind(0);
      frame.silhouette.color().bind(1);
      glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, g.counter.id());
      glDispatchCompute(static_cast<GLuint>((w + 63) / 64), static_cast<GLuint>((h + 15) / 16), 1);
      glMemoryBarrier(GL_BUFFER_UPDATE_BARRIER_BIT);
      GLuint count = 0;
      glGetNamedBufferSubData(g.counter.id(), 0, sizeof count, &count);
      return count;
    }
  }
  return 0;
}

Mask SilhouetteEvaluator::render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  checkTriangles(positions, indices);
  return render(positions, indices, placementFor(positions, indices));
}

Mask SilhouetteEvaluator::render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                                 const Placement& placement) {
  checkTriangles(positions, indices);
  Mask out(m_target.width, m_target.height);
  {
    EvalStateScope scope;
    drawSilhouette(positions, indices, placement, PixelBox{0, 0, m_target.width, m_target.height}, 0);
    m_impl->frames[0].silhouette.framebuffer().read(0, 0, out.width, out.height, GL_RED, GL_UNSIGNED_BYTE, out.data.data(),
                                          out.data.size());
  }
  for (std::uint8_t& v : out.data) v = v >= 128 ? 255 : 0;
  return out;
}

void SilhouetteEvaluator::drawSilhouette(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                                         const Placement& pl, const PixelBox& region, int frameIndex) {
  Impl& g = *m_impl;
  const EvalFrame& frame = g.frames[frameIndex];
  frame.silhouette.framebuffer().bind(GL_FRAMEBUFFER);
  const glm::ivec2 size = frame.silhouette.size();
  glViewport(0, 0, size.x, size.y);
  // GL row r = frame row r (see the shader).
  glScissor(region.x0 - frame.box.x0, region.y0 - frame.box.y0, region.width(), region.height());
  glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  if (indices.empty()) return;

  // Vertex and index storage grows geometrically and is overwritten in place (no reallocation per evaluation).
  const std::size_t vbytes = positions.size_bytes(), ibytes = indices.size_bytes();
  if (vbytes > g.vertexCapacity) {
    g.vertexCapacity = std::max(vbytes, 2 * g.vertexCapacity);
    g.vertices.setData(nullptr, g.vertexCapacity, GL_STREAM_DRAW);
    g.triangles.setVertexBuffer(0, g.vertices, 0, sizeof(glm::vec2));
  }
  g.vertices.setSubData(0, positions.data(), vbytes);
  const bool sameIndices = g.uploadedIndices.size() == indices.size() &&
                           std::memcmp(g.uploadedIndices.data(), indices.data(), ibytes) == 0;
  if (!sameIndices) {
    if (ibytes > g.indexCapacity) {
      g.indexCapacity = std::max(ibytes, 2 * g.indexCapacity);
      g.indices.setData(nullptr, g.indexCapacity, GL_STATIC_DRAW);
      g.triangles.setElementBuffer(g.indices);
    }
    g.indices.setSubData(0, indices.data(), ibytes);
    g.uploadedIndices.assign(indices.begin(), indices.end());
  }
  g.drawProgram.use();
  // Target pixels -> frame pixels: shift by the frame's origin.
  g.drawProgram.setUniform("u_map", glm::vec4(pl.scale.x, pl.scale.y, pl.offset.x - frame.box.x0,
                                              pl.offset.y - frame.box.y0));
  g.drawProgram.setUniform("u_size", glm::vec2(size));
  g.triangles.bind();
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(indices.size()), GL_UNSIGNED_INT, nullptr);
}

// ---- BodyBlendObjective / fitBodyBlend ----

namespace {

BodyBlendBasis checkedBasis(const std::vector<const CanonicalModel*>& models) {
  if (models.empty()) throw Error(ExitCode::Usage, "body fit: no models to blend");
  return makeBodyBlendBasis(models);
}

}  // namespace

BodyBlendObjective::BodyBlendObjective(const std::vector<const CanonicalModel*>& models, const Mask& target,
                                       CountPath path)
    : m_basis(checkedBasis(models)), m_evaluator(target, /*modelYUp=*/true, path) {
  const PixelBox& b = m_evaluator.targetBox();
  m_box = RasterBox{double(b.x0), double(b.y0), double(b.x1), double(b.y1)};
}

void BodyBlendObjective::triangles(std::span<const double> w) {
  if (w.size() != models())
    throw Error(ExitCode::Usage, "body fit: " + std::to_string(w.size()) + " weights for " +
                                     std::to_string(models()) + " models");
  blendBodyOutline(m_basis, w, /*normalise=*/true, m_outline);
  m_triangles.clear();
  if (m_tilt != 0.0 && !m_outline.empty()) {
    placeInBox(m_outline, m_box, headRight(), m_tilt, m_placed);  // raster frame: drawn with an identity placement
    if (!m_placed.empty()) outlineTriangles(m_placed, m_triangles);
  } else if (!m_outline.empty()) {
    outlineTriangles(m_outline, m_triangles);
  }
  m_positions.resize(m_triangles.size());
  for (std::size_t i = 0; i < m_triangles.size(); ++i) m_positions[i] = glm::vec2(m_triangles[i]);
  if (m_indices.size() != m_positions.size()) {
    m_indices.resize(m_positions.size());
    for (std::size_t i = 0; i < m_indices.size(); ++i) m_indices[i] = static_cast<std::uint32_t>(i);
  }
}

double BodyBlendObjective::operator()(std::span<const double> w) {
  triangles(w);
  // A weight sum of 0 (only the paper's unconstrained descent can get there) has no outline: E = target area.
  if (m_tilt != 0.0) return static_cast<double>(m_evaluator.error(m_positions, m_indices, Placement{}));
  return static_cast<double>(m_evaluator.error(m_positions, m_indices));
}

Mask BodyBlendObjective::render(std::span<const double> w) {
  triangles(w);
  if (m_tilt != 0.0) return m_evaluator.render(m_positions, m_indices, Placement{});
  return m_evaluator.render(m_positions, m_indices);
}

BodyFitResult fitBodyBlend(const std::vector<const CanonicalModel*>& models, const Mask& target,
                           const BodyFitOptions& options) {
  const bool paper = options.method == kPaperMethod;
  if (!paper && options.method != kSimplexMethod)
    throw Error(ExitCode::Usage, "unknown fit method '" + options.method + "' (use " + std::string(kPaperMethod) +
                                     " or " + std::string(kSimplexMethod) + ")");
  if (!(options.eps > 0.0) || !std::isfinite(options.eps))
    throw Error(ExitCode::Usage, "eps must be a positive number");
  if (!(options.step > 0.0) || !std::isfinite(options.step))
    throw Error(ExitCode::Usage, "step must be a positive number");
  if (options.iterations < -1) throw Error(ExitCode::Usage, "iterations must be >= 0");

  BodyBlendObjective objective(models, target, options.path);
  std::vector<double> uniform(models.size(), 1.0 / static_cast<double>(models.size()));
  if (!options.start.empty()) {
    if (options.start.size() != models.size())
      throw Error(ExitCode::Usage, "body fit: " + std::to_string(options.start.size()) + " start weights for " +
                                       std::to_string(models.size()) + " models");
    double sum = 0.0;
    for (double w : options.start) {
      if (!std::isfinite(w) || w < 0.0)
        throw Error(ExitCode::DataErr, "start weights must be finite and >= 0, got " + std::to_string(w));
      sum += w;
    }
    if (!(sum > 0.0)) throw Error(ExitCode::DataErr, "start weights sum to 0");
    uniform = options.start;
  }
  BodyFitResult r;
  r.method = options.method;
  const auto t0 = std::chrono::steady_clock::now();
  // Facing: the target mask does not say which end is the head; the lower E of both at the start decides.
  objective.setHeadRight(false);
  const double eLeft = objective(uniform);
  objective.setHeadRight(true);
  const double eRight = objective(uniform);
  r.headRight = eRight <= eLeft;
  objective.setHeadRight(r.headRight);
  std::int64_t evaluations = 2;

  const Objective f = [&objective, &evaluations](std::span<const double> w) {
    ++evaluations;
    return objective(w);
  };
  // Every phase reports through one callback with one running iteration number; errors and evaluationsAt grow with it.
  int iteration = 0;
  bool cancelled = false;
  auto record = [&](double e, std::span<const double> w) {
    r.errors.push_back(e);
    r.evaluationsAt.push_back(evaluations);
    ++iteration;
    if (options.callback && !options.callback(iteration, e, w)) cancelled = true;
    return !cancelled;
  };
  const IterationCallback phaseCallback = [&](int, double e, std::span<const double> w) { return record(e, w); };
  const std::int64_t startEvaluations = evaluations + 1;  // the facing test and E(w0)
  if (options.iterations == 0) {
    r.weights = uniform;
    r.errors = {std::min(eLeft, eRight)};
    r.evaluationsAt = {evaluations};
  } else if (paper) {
    r.evaluationsAt = {startEvaluations};
    OptimizeResult o = paperGradientDescent(f, uniform, options.eps, options.step,
                                            options.iterations < 0 ? 315 : options.iterations,
                                            [&](int it, double e, std::span<const double> w) {
                                              r.evaluationsAt.push_back(evaluations);
                                              return !options.callback || options.callback(it, e, w);
                                            });
    r.weights = std::move(o.weights);
    r.errors = std::move(o.errors);
    r.iterations = o.iterations;
    r.cancelled = o.cancelled;
  } else {
    SimplexDescentOptions so;
    if (options.iterations > 0) so.iterations = options.iterations;
    std::vector<double> w;
    double e = 0.0;
    auto weightsPhase = [&](const SimplexDescentOptions& opt, bool first) {
      OptimizeResult o = simplexDescent(f, first ? uniform : w, opt, phaseCallback);
      if (first) {  // E(w0) opens the error list
        r.errors.insert(r.errors.begin(), o.errors.front());
        r.evaluationsAt.insert(r.evaluationsAt.begin(), startEvaluations);
      }
      if (!o.errors.empty() && (first || o.errors.back() < e)) {
        w = std::move(o.weights);
        e = o.errors.back();
      }
    };
    // Tilt pattern search with the weights held: +-step from the current tilt, kept while it improves, then half the
    // step. One iteration per step size.
    auto tiltPhase = [&](double firstStep, double lastStep) {
      for (double step = firstStep; step >= lastStep && !cancelled; step *= 0.5) {
        for (bool moved = true; moved;) {
          moved = false;
          for (const double dir : {1.0, -1.0}) {
            const double t = objective.tiltDegrees() + dir * step;
            if (std::abs(t) > kMaxFitTilt) continue;
            const double keep = objective.tiltDegrees();
            objective.setTiltDegrees(t);
            const double et = f(w);
            if (et < e) {
              e = et;
              moved = true;
              break;
            }
            objective.setTiltDegrees(keep);
          }
        }
        record(e, w);
      }
    };
    weightsPhase(so, true);
    if (options.jointTilt && !cancelled) {
      // Alternate: tilt with the weights held, then the weights from there with a fine probe, while a round gains.
      SimplexDescentOptions fine = so;
      fine.tryVertices = false;
      fine.initialProbe = 0.02;
      fine.minProbe = std::min(fine.minProbe, fine.initialProbe);
      double step = 2.0;
      for (int round = 0; round < 4 && !cancelled; ++round) {
        const double before = e;
        tiltPhase(step, 1.0 / 64.0);
        if (!cancelled) weightsPhase(fine, false);
        step = 0.5;
        if (!(e < before)) break;
      }
    }
    r.weights = std::move(w);
    r.iterations = iteration;
    r.cancelled = cancelled;
    r.tiltDegrees = objective.tiltDegrees();
  }
  r.evaluations = evaluations;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.silhouette = objective.render(r.weights);
  r.iou = iou(r.silhouette, objective.evaluator().target());
  return r;
}

}  // namespace fish::gl
