#include "gl/silhouette_evaluator.h"

#include <algorithm>
#include <chrono>
#include <array>
#include <bit>
#include <cstddef>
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
    glGetIntegerv(GL_LOGIC_OP_MODE, &m_logicOp);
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
    glLogicOp(static_cast<GLenum>(m_logicOp));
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
  GLint m_logicOp = GL_COPY;
  GLboolean m_colorMask[4] = {};
  GLfloat m_clearColor[4] = {};
};

}  // namespace

// What is drawn and counted lives in a frame: a window `box` of the target (target pixels) with its own silhouette
// framebuffer and copy of the target. Two of them: the whole target, and its bounding box. A silhouette near the
// target stays inside the box, so most evaluations use the box frame: a smaller framebuffer has fewer llvmpipe
// tiles to set up and clear (fit_bench: 176 vs 227 us per evaluation at 341x213 on the paper's setting).
struct EvalFrame {
  PixelBox box;             // target pixels covered; frame pixel (0, 0) = target pixel (box.x0, box.y0)
  RenderTarget silhouette;  // R8, box size
  RenderTarget bits;        // R32UI, box size, for batches (made on first use)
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

// One vertex of a batch: position (target pixels) and the silhouette's bit.
struct BitVertex {
  glm::vec2 position;
  std::uint32_t bit;
};

struct SilhouetteEvaluator::Impl {
  EvalFrame frames[2];  // 0: the whole target, 1: its bounding box
  Program drawProgram, xorProgram, computeProgram, bitsProgram;
  VertexArray triangles, noAttributes, bitTriangles;
  Buffer vertices, indices, counter, bitVertices;
  std::size_t vertexCapacity = 0, indexCapacity = 0, bitVertexCapacity = 0;
  std::vector<std::uint32_t> uploadedIndices;  // skip the index upload when the topology is unchanged
  Query query;
  std::vector<std::uint8_t> readback;
  std::vector<std::uint32_t> bitReadback;
  std::vector<BitVertex> batch;
};

SilhouetteEvaluator::SilhouetteEvaluator(const Mask& target, CountPath path)
    : m_impl(std::make_unique<Impl>()), m_target(target), m_path(path) {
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
  g.bitsProgram = Program::fromSources(shaderSource("silhouette_bits.vert"), "silhouette_bits.vert",
                                       shaderSource("silhouette_bits.frag"), "silhouette_bits.frag");

  g.vertices = Buffer::create();
  g.indices = Buffer::create();
  g.counter = Buffer::create();
  g.bitVertices = Buffer::create();
  const GLuint zero = 0;
  g.counter.setData(&zero, sizeof zero, GL_DYNAMIC_READ);
  g.triangles = VertexArray::create();
  g.noAttributes = VertexArray::create();
  g.triangles.setAttribute(0, 0, 2, GL_FLOAT, 0);
  g.bitTriangles = VertexArray::create();
  g.bitTriangles.setAttribute(0, 0, 2, GL_FLOAT, offsetof(BitVertex, position));
  glEnableVertexArrayAttrib(g.bitTriangles.id(), 1);
  glVertexArrayAttribIFormat(g.bitTriangles.id(), 1, 1, GL_UNSIGNED_INT, offsetof(BitVertex, bit));
  glVertexArrayAttribBinding(g.bitTriangles.id(), 1, 0);
  GLuint q = 0;
  glCreateQueries(GL_SAMPLES_PASSED, 1, &q);
  g.query = Query(q);
}

SilhouetteEvaluator::~SilhouetteEvaluator() = default;

namespace {

void checkPoints(std::span<const glm::vec2> positions) {
  for (const glm::vec2& p : positions)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw Error(ExitCode::DataErr, "silhouette: non-finite vertex");
}

void checkTriangles(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  if (indices.size() % 3 != 0)
    throw Error(ExitCode::DataErr, "silhouette: index count " + std::to_string(indices.size()) +
                                       " is not a multiple of 3");
  for (std::uint32_t i : indices)
    if (i >= positions.size())
      throw Error(ExitCode::DataErr, "silhouette: index " + std::to_string(i) + " out of range (" +
                                         std::to_string(positions.size()) + " vertices)");
  checkPoints(positions);
}

// Grows `r` (target pixels) by the pixels points can cover, rounded outward, clipped to the image.
template <class Points>
void growRegion(PixelBox& r, const Points& points, int width, int height) {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  bool any = false;
  for (const glm::vec2& p : points) {
    x0 = std::min(x0, double(p.x)), x1 = std::max(x1, double(p.x));
    y0 = std::min(y0, double(p.y)), y1 = std::max(y1, double(p.y));
    any = true;
  }
  if (!any) return;
  auto clampi = [](double v, int hi) { return static_cast<int>(std::clamp(v, 0.0, double(hi))); };
  // Pixel c can be covered only when its centre c + 0.5 is in [lo, hi]; the 0.01 px margin is wider than the
  // driver's vertex snapping (1/256 px on llvmpipe) and float rounding.
  r.x0 = std::min(r.x0, clampi(std::ceil(x0 - 0.51), width));
  r.y0 = std::min(r.y0, clampi(std::ceil(y0 - 0.51), height));
  r.x1 = std::max(r.x1, clampi(std::floor(x1 - 0.49) + 1, width));
  r.y1 = std::max(r.y1, clampi(std::floor(y1 - 0.49) + 1, height));
}

// Whether the even-odd interior of the quad (a, b, c, d) may hold a pixel centre (c + 0.5, r + 0.5): per centre row
// it crosses, the spans between its edge crossings, widened by kCentreMargin px each way (more than the driver's
// vertex snapping of 1/256 px and float rounding) so that only quads that certainly cover no centre are left out.
constexpr double kCentreMargin = 1.0 / 64.0;
bool mayCoverPixelCentre(const std::array<glm::vec2, 4>& quad) {
  double y0 = quad[0].y, y1 = y0;
  for (const glm::vec2& v : quad) y0 = std::min(y0, double(v.y)), y1 = std::max(y1, double(v.y));
  const double firstRow = std::ceil(y0 - kCentreMargin - 0.5), lastRow = std::floor(y1 + kCentreMargin - 0.5);
  for (double r = firstRow; r <= lastRow; ++r) {
    // The row's centre line, moved within the margin to where the quad is widest: check the line at yc and at
    // yc -+ margin (a sliver thinner than the margin is caught at one of them or is a few vertices' snapping).
    for (const double yc : {r + 0.5, r + 0.5 - kCentreMargin, r + 0.5 + kCentreMargin}) {
      double xs[4];
      int m = 0;
      for (int e = 0; e < 4; ++e) {
        const glm::dvec2 p(quad[e]), q(quad[(e + 1) % 4]);
        if ((p.y <= yc) != (q.y <= yc)) xs[m++] = p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y);
      }
      std::sort(xs, xs + m);
      for (int i = 0; i + 1 < m; i += 2)
        if (std::ceil(xs[i] - kCentreMargin - 0.5) <= std::floor(xs[i + 1] + kCentreMargin - 0.5)) return true;
    }
  }
  return false;
}

// The indexed vertices of a triangle list.
struct IndexedPoints {
  std::span<const glm::vec2> positions;
  std::span<const std::uint32_t> indices;
  struct It {
    const IndexedPoints* p;
    std::size_t i;
    const glm::vec2& operator*() const { return p->positions[p->indices[i]]; }
    It& operator++() { return ++i, *this; }
    bool operator!=(const It& o) const { return i != o.i; }
  };
  It begin() const { return {this, 0}; }
  It end() const { return {this, indices.size()}; }
};

}  // namespace

std::uint64_t SilhouetteEvaluator::error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  checkTriangles(positions, indices);
  ++m_evaluations;
  Impl& g = *m_impl;
  PixelBox region = m_targetBox;
  growRegion(region, IndexedPoints{positions, indices}, m_target.width, m_target.height);
  EvalStateScope scope;
  const int frameIndex = g.frames[1].holds(region) ? 1 : 0;
  const EvalFrame& frame = g.frames[frameIndex];
  drawSilhouette(positions, indices, region, frameIndex);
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

void SilhouetteEvaluator::polygonErrors(std::span<const std::span<const glm::vec2>> polygons,
                                        std::span<std::uint64_t> out) {
  if (out.size() != polygons.size())
    throw Error(ExitCode::Usage, "silhouette: " + std::to_string(out.size()) + " results for " +
                                     std::to_string(polygons.size()) + " polygons");
  for (const std::span<const glm::vec2>& p : polygons) {
    if (p.size() < 3 || p.size() != polygons.front().size())
      throw Error(ExitCode::DataErr, "silhouette: a batch needs polygons of one size >= 3, got " +
                                         std::to_string(p.size()) + " and " +
                                         std::to_string(polygons.front().size()) + " vertices");
    checkPoints(p);
  }
  for (std::size_t i = 0; i < polygons.size(); i += kBatchBits) {
    const std::size_t n = std::min(kBatchBits, polygons.size() - i);
    polygonErrorsGroup(polygons.subspan(i, n), out.subspan(i, n));
  }
}

void SilhouetteEvaluator::polygonErrorsGroup(std::span<const std::span<const glm::vec2>> polys,
                                             std::span<std::uint64_t> out) {
  Impl& g = *m_impl;
  m_evaluations += polys.size();
  PixelBox region = m_targetBox;
  for (const std::span<const glm::vec2>& p : polys) growRegion(region, p, m_target.width, m_target.height);
  // Bit 31: polygon 0 as a fan; bit k: the quads between polygon k's edges and polygon 0's.
  constexpr std::uint32_t kBaseBit = 31;
  g.batch.clear();
  const std::span<const glm::vec2> base = polys[0];
  const std::size_t n = base.size();
  for (std::size_t i = 1; i + 1 < n; ++i)
    for (const glm::vec2& v : {base[0], base[i], base[i + 1]}) g.batch.push_back({v, kBaseBit});
  for (std::size_t k = 1; k < polys.size(); ++k) {
    const std::span<const glm::vec2> q = polys[k];
    const std::uint32_t bit = static_cast<std::uint32_t>(k - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      // A quad that covers no pixel centre toggles nothing: most of an iteration's probes move the outline by a
      // small fraction of a pixel, and llvmpipe's time goes into setting up triangles.
      if (!mayCoverPixelCentre({base[i], base[j], q[j], q[i]})) continue;
      for (const glm::vec2& v : {base[i], base[j], q[j], base[i], q[j], q[i]}) g.batch.push_back({v, bit});
    }
  }
  EvalStateScope scope;
  const int frameIndex = g.frames[1].holds(region) ? 1 : 0;
  EvalFrame& frame = g.frames[frameIndex];
  if (frame.bits.empty()) frame.bits = RenderTarget::create(frame.silhouette.size(), GL_R32UI, 0);
  frame.bits.framebuffer().bind(GL_FRAMEBUFFER);
  const glm::ivec2 size = frame.bits.size();
  const int fx = region.x0 - frame.box.x0, fy = region.y0 - frame.box.y0, w = region.width(), h = region.height();
  glViewport(0, 0, size.x, size.y);
  glScissor(fx, fy, w, h);
  const GLuint zero[4] = {0, 0, 0, 0};
  glClearBufferuiv(GL_COLOR, 0, zero);
  const std::size_t bytes = g.batch.size() * sizeof(BitVertex);
  if (bytes > g.bitVertexCapacity) {
    g.bitVertexCapacity = std::max(bytes, 2 * g.bitVertexCapacity);
    g.bitVertices.setData(nullptr, g.bitVertexCapacity, GL_STREAM_DRAW);
    g.bitTriangles.setVertexBuffer(0, g.bitVertices, 0, sizeof(BitVertex));
  }
  g.bitVertices.setSubData(0, g.batch.data(), bytes);
  g.bitsProgram.use();
  g.bitsProgram.setUniform("u_origin", glm::vec2(frame.box.x0, frame.box.y0));
  g.bitsProgram.setUniform("u_size", glm::vec2(size));
  g.bitTriangles.bind();
  glEnable(GL_COLOR_LOGIC_OP);
  glLogicOp(GL_XOR);
  glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(g.batch.size()));
  g.bitReadback.resize(static_cast<std::size_t>(w) * h);
  frame.bits.framebuffer().read(fx, fy, w, h, GL_RED_INTEGER, GL_UNSIGNED_INT, g.bitReadback.data(),
                                g.bitReadback.size() * sizeof(std::uint32_t));
  // Per pixel: m = polygon 0's mismatch with the target (bit 31 ^ target); a set bit k flips polygon k + 1's
  // coverage relative to polygon 0, so it counts 1 - 2 m on top of polygon 0's count.
  std::uint64_t base0 = 0;
  std::array<std::int64_t, kBatchBits> delta{};
  for (int y = 0; y < h; ++y) {
    const std::uint32_t* a = g.bitReadback.data() + static_cast<std::size_t>(y) * w;
    const std::uint8_t* t = m_target.data.data() + static_cast<std::size_t>(region.y0 + y) * m_target.width + region.x0;
    for (int x = 0; x < w; ++x) {
      const std::uint32_t v = a[x];
      const bool m = ((v >> kBaseBit) != 0) != (t[x] != 0);
      base0 += m;
      std::uint32_t d = v & ~(1u << kBaseBit);
      if (d == 0) continue;
      const int s = m ? -1 : 1;
      for (; d != 0; d &= d - 1) delta[static_cast<std::size_t>(std::countr_zero(d))] += s;
    }
  }
  out[0] = base0;
  for (std::size_t k = 1; k < polys.size(); ++k)
    out[k] = static_cast<std::uint64_t>(static_cast<std::int64_t>(base0) + delta[k - 1]);
}

Mask SilhouetteEvaluator::render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) {
  checkTriangles(positions, indices);
  Mask out(m_target.width, m_target.height);
  {
    EvalStateScope scope;
    drawSilhouette(positions, indices, PixelBox{0, 0, m_target.width, m_target.height}, 0);
    m_impl->frames[0].silhouette.framebuffer().read(0, 0, out.width, out.height, GL_RED, GL_UNSIGNED_BYTE,
                                                    out.data.data(), out.data.size());
  }
  for (std::uint8_t& v : out.data) v = v >= 128 ? 255 : 0;
  return out;
}

void SilhouetteEvaluator::drawSilhouette(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                                         const PixelBox& region, int frameIndex) {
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
  g.drawProgram.setUniform("u_map", glm::vec4(1.0f, 1.0f, -float(frame.box.x0), -float(frame.box.y0)));
  g.drawProgram.setUniform("u_size", glm::vec2(size));
  g.triangles.bind();
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(indices.size()), GL_UNSIGNED_INT, nullptr);
}

// ---- GpuSilhouetteObjective ----

GpuSilhouetteObjective::GpuSilhouetteObjective(const Mask& target, CountPath path) : m_evaluator(target, path) {}

void GpuSilhouetteObjective::triangles(const std::vector<glm::dvec2>& outline, std::vector<glm::vec2>& out) {
  out.clear();
  if (outline.size() < 6) return;
  outlineTriangles(outline, m_tris);
  out.resize(m_tris.size());
  for (std::size_t i = 0; i < m_tris.size(); ++i) out[i] = glm::vec2(m_tris[i]);
}

void GpuSilhouetteObjective::errors(std::span<const std::vector<glm::dvec2>> outlines, std::span<double> out) {
  if (out.size() != outlines.size()) throw Error(ExitCode::Software, "silhouette objective: result size mismatch");
  if (m_soups.size() < outlines.size()) m_soups.resize(outlines.size());
  if (!m_batched) {
    for (std::size_t i = 0; i < outlines.size(); ++i) {
      triangles(outlines[i], m_soups[i]);
      if (m_indices.size() != m_soups[i].size()) {
        m_indices.resize(m_soups[i].size());
        for (std::size_t k = 0; k < m_indices.size(); ++k) m_indices[k] = static_cast<std::uint32_t>(k);
      }
      out[i] = static_cast<double>(m_evaluator.error(m_soups[i], m_indices));
    }
    return;
  }
  // Outlines without a silhouette count the target's area; the rest go in batches of one size (an outline of
  // another size than the first, which placed body outlines never are, on its own).
  m_spans.clear();
  m_batchIndex.clear();
  for (std::size_t i = 0; i < outlines.size(); ++i) {
    if (outlines[i].size() < 6) {
      out[i] = static_cast<double>(m_evaluator.targetArea());
      continue;
    }
    std::vector<glm::vec2>& f = m_soups[i];
    f.resize(outlines[i].size());
    for (std::size_t k = 0; k < f.size(); ++k) f[k] = glm::vec2(outlines[i][k]);
    if (!m_spans.empty() && f.size() != m_spans.front().size()) {
      std::uint64_t e = 0;
      const std::span<const glm::vec2> one(f);
      m_evaluator.polygonErrors(std::span<const std::span<const glm::vec2>>(&one, 1), std::span<std::uint64_t>(&e, 1));
      out[i] = static_cast<double>(e);
      continue;
    }
    m_spans.push_back(f);
    m_batchIndex.push_back(i);
  }
  if (m_spans.empty()) return;
  m_counts.resize(m_spans.size());
  m_evaluator.polygonErrors(m_spans, m_counts);
  for (std::size_t k = 0; k < m_spans.size(); ++k) out[m_batchIndex[k]] = static_cast<double>(m_counts[k]);
}

Mask GpuSilhouetteObjective::render(const std::vector<glm::dvec2>& outline) {
  std::vector<glm::vec2> soup;
  triangles(outline, soup);
  std::vector<std::uint32_t> idx(soup.size());
  for (std::size_t k = 0; k < idx.size(); ++k) idx[k] = static_cast<std::uint32_t>(k);
  return m_evaluator.render(soup, idx);
}

}  // namespace fish::gl
