#include "gl/model_renderer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include <glm/geometric.hpp>
#include <glm/mat3x3.hpp>

#include "geom/error.h"
#include "geom/texture_fill.h"
#include "gl/objects.h"
#include "gl/shaders.h"

namespace fish::gl {

namespace {

[[noreturn]] void fail(ExitCode code, const std::string& message) {
  throw Error(code, "ModelRenderer: " + message);
}

// Every capability the passes set explicitly; saved, switched off on entry and restored on exit.
constexpr std::array<GLenum, 13> k_caps = {
    GL_BLEND,          GL_DEPTH_TEST,          GL_SCISSOR_TEST,       GL_CULL_FACE,
    GL_STENCIL_TEST,   GL_POLYGON_OFFSET_FILL, GL_POLYGON_OFFSET_LINE, GL_FRAMEBUFFER_SRGB,
    GL_SAMPLE_ALPHA_TO_COVERAGE, GL_DITHER,    GL_COLOR_LOGIC_OP,     GL_DEPTH_CLAMP,
    GL_RASTERIZER_DISCARD};

// Saves the pipeline state the model passes change and restores it, so a render can run between UI draws (ImGui's
// backend sets its own blend, scissor and program and expects them kept). Bindings of the draw framebuffer and the
// viewport are TargetBinding's.
class StateScope {
 public:
  StateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i) {
      m_enabled[i] = glIsEnabled(k_caps[i]);
      glDisable(k_caps[i]);
    }
    glGetIntegerv(GL_CURRENT_PROGRAM, &m_program);
    glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &m_vertexArray);
    glGetIntegerv(GL_DEPTH_FUNC, &m_depthFunc);
    glGetBooleanv(GL_DEPTH_WRITEMASK, &m_depthMask);
    glGetBooleanv(GL_COLOR_WRITEMASK, m_colorMask);
    glGetIntegerv(GL_POLYGON_MODE, m_polygonMode);  // core: front and back are always equal
    glGetFloatv(GL_POLYGON_OFFSET_FACTOR, &m_offsetFactor);
    glGetFloatv(GL_POLYGON_OFFSET_UNITS, &m_offsetUnits);
    glGetIntegerv(GL_FRONT_FACE, &m_frontFace);
    glGetIntegerv(GL_CULL_FACE_MODE, &m_cullFace);
    glGetIntegerv(GL_CLIP_ORIGIN, &m_clipOrigin);
    glGetIntegerv(GL_CLIP_DEPTH_MODE, &m_clipDepth);
    glGetFloatv(GL_LINE_WIDTH, &m_lineWidth);
    glGetIntegerv(GL_ACTIVE_TEXTURE, &m_activeTexture);
    glActiveTexture(GL_TEXTURE0);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &m_texture0);
    glGetIntegerv(GL_SAMPLER_BINDING, &m_sampler0);
    glActiveTexture(static_cast<GLenum>(m_activeTexture));
    glBindSampler(0, 0);  // a sampler object on unit 0 would override the textures' own filters
    glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
    glDepthMask(GL_TRUE);
    glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    glLineWidth(1.0f);
  }
  ~StateScope() {
    for (std::size_t i = 0; i < k_caps.size(); ++i) {
      if (m_enabled[i]) glEnable(k_caps[i]);
      else glDisable(k_caps[i]);
    }
    glUseProgram(static_cast<GLuint>(m_program));
    glBindVertexArray(static_cast<GLuint>(m_vertexArray));
    glDepthFunc(static_cast<GLenum>(m_depthFunc));
    glDepthMask(m_depthMask);
    glColorMask(m_colorMask[0], m_colorMask[1], m_colorMask[2], m_colorMask[3]);
    glPolygonMode(GL_FRONT_AND_BACK, static_cast<GLenum>(m_polygonMode[0]));
    glPolygonOffset(m_offsetFactor, m_offsetUnits);
    glFrontFace(static_cast<GLenum>(m_frontFace));
    glCullFace(static_cast<GLenum>(m_cullFace));
    glClipControl(static_cast<GLenum>(m_clipOrigin), static_cast<GLenum>(m_clipDepth));
    glLineWidth(m_lineWidth);
    glBindTextureUnit(0, static_cast<GLuint>(m_texture0));
    glBindSampler(0, static_cast<GLuint>(m_sampler0));
  }
  StateScope(const StateScope&) = delete;
  StateScope& operator=(const StateScope&) = delete;

 private:
  std::array<GLboolean, k_caps.size()> m_enabled{};
  GLint m_program = 0, m_vertexArray = 0, m_depthFunc = GL_LESS;
  GLboolean m_depthMask = GL_TRUE;
  GLboolean m_colorMask[4] = {GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE};
  GLint m_polygonMode[2] = {GL_FILL, GL_FILL};
  GLfloat m_offsetFactor = 0.0f, m_offsetUnits = 0.0f;
  GLint m_frontFace = GL_CCW, m_cullFace = GL_BACK;
  GLint m_clipOrigin = GL_LOWER_LEFT, m_clipDepth = GL_NEGATIVE_ONE_TO_ONE;
  GLfloat m_lineWidth = 1.0f;
  GLint m_activeTexture = GL_TEXTURE0, m_texture0 = 0, m_sampler0 = 0;
};

void checkMesh(const MeshData& m, const std::string& what) {
  const std::size_t n = m.positions.size();
  if (m.normals.size() != n || m.uvs.size() != n)
    fail(ExitCode::DataErr, what + " has " + std::to_string(n) + " positions but " + std::to_string(m.normals.size()) +
                                " normals and " + std::to_string(m.uvs.size()) + " uvs");
  if (m.indices.size() % 3 != 0)
    fail(ExitCode::DataErr, what + " has " + std::to_string(m.indices.size()) + " indices, not a multiple of 3");
  for (std::uint32_t i : m.indices)
    if (i >= n)
      fail(ExitCode::DataErr, what + " has index " + std::to_string(i) + " >= " + std::to_string(n) + " vertices");
  if (n > 0x0FFFFFFFu) fail(ExitCode::DataErr, what + " has too many vertices");
}

int mipLevels(int w, int h) {
  int levels = 1;
  for (int s = std::max(w, h); s > 1; s /= 2) ++levels;
  return levels;
}

bool hasDepthAttachment(const RenderTarget& target) {
  GLint type = GL_NONE;
  glGetNamedFramebufferAttachmentParameteriv(target.framebuffer().id(), GL_DEPTH_ATTACHMENT,
                                             GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
  return type != GL_NONE;
}

}  // namespace

// Unique undirected edges of a triangle list, as GL_LINES indices (the wireframe: each edge drawn once, where
// glPolygonMode(GL_LINE) draws shared edges twice and, on llvmpipe, took twice as long as the whole shaded frame).
std::vector<std::uint32_t> uniqueEdges(std::span<const std::uint32_t> triangles) {
  std::vector<std::uint64_t> keys;
  keys.reserve(triangles.size());
  for (std::size_t t = 0; t + 2 < triangles.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = triangles[t + std::size_t(k)], b = triangles[t + std::size_t((k + 1) % 3)];
      keys.push_back((std::uint64_t(std::min(a, b)) << 32) | std::max(a, b));
    }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  std::vector<std::uint32_t> lines;
  lines.reserve(keys.size() * 2);
  for (std::uint64_t k : keys) {
    lines.push_back(std::uint32_t(k >> 32));
    lines.push_back(std::uint32_t(k & 0xFFFFFFFFu));
  }
  return lines;
}

// One vertex buffer laid out as [positions | normals | uvs] (three tightly packed blocks, so a MeshData's arrays go
// to GL without repacking) plus an index buffer, and the vertex array reading them; and the wireframe's edge list
// with a vertex array of its own (positions only) over the same vertex buffer.
struct GeometryBuffers {
  Buffer vertices;
  Buffer indices;
  VertexArray vertexArray;
  Buffer edgeIndices;
  VertexArray edgeArray;
  std::size_t edgeIndexCount = 0;
  std::size_t vertexCount = 0;
  std::size_t indexCount = 0;
  std::vector<std::uint32_t> lastIndices;  // to skip re-sending unchanged topology
  std::size_t reallocations = 0;

  // Reallocates (new buffers and vertex array) when the vertex or index count changes, else overwrites in place.
  void upload(std::span<const glm::vec3> positions, std::span<const glm::vec3> normals, std::span<const glm::vec2> uvs,
              std::span<const std::uint32_t> idx) {
    const std::size_t n = positions.size();
    const std::size_t posBytes = n * sizeof(glm::vec3), uvBytes = n * sizeof(glm::vec2);
    if (vertices.empty() || n != vertexCount || idx.size() != indexCount) {
      ++reallocations;
      vertices = Buffer::create();
      indices = Buffer::create();
      vertexArray = VertexArray::create();
      vertices.setData(nullptr, std::max<std::size_t>(2 * posBytes + uvBytes, 1), GL_DYNAMIC_DRAW);
      indices.setData(nullptr, std::max<std::size_t>(idx.size_bytes(), 1), GL_DYNAMIC_DRAW);
      vertexArray.setVertexBuffer(0, vertices, 0, sizeof(glm::vec3));
      vertexArray.setVertexBuffer(1, vertices, posBytes, sizeof(glm::vec3));
      vertexArray.setVertexBuffer(2, vertices, 2 * posBytes, sizeof(glm::vec2));
      vertexArray.setAttribute(0, 0, 3, GL_FLOAT, 0);
      vertexArray.setAttribute(1, 1, 3, GL_FLOAT, 0);
      vertexArray.setAttribute(2, 2, 2, GL_FLOAT, 0);
      vertexArray.setElementBuffer(indices);
      edgeArray = VertexArray::create();
      edgeArray.setVertexBuffer(0, vertices, 0, sizeof(glm::vec3));
      edgeArray.setAttribute(0, 0, 3, GL_FLOAT, 0);
      edgeIndexCount = 0;
      vertexCount = n;
      indexCount = idx.size();
      lastIndices.clear();
    }
    if (n > 0) {
      vertices.setSubData(0, positions.data(), posBytes);
      vertices.setSubData(posBytes, normals.data(), posBytes);
      vertices.setSubData(2 * posBytes, uvs.data(), uvBytes);
    }
    if (!idx.empty() && !std::equal(idx.begin(), idx.end(), lastIndices.begin(), lastIndices.end())) {
      indices.setSubData(0, idx.data(), idx.size_bytes());
      lastIndices.assign(idx.begin(), idx.end());
      const std::vector<std::uint32_t> edges = uniqueEdges(idx);
      edgeIndices = Buffer::create();
      edgeIndices.setData(std::span<const std::uint32_t>(edges));
      edgeArray.setElementBuffer(edgeIndices);
      edgeIndexCount = edges.size();
    }
  }

  void drawEdges() const {
    if (edgeIndexCount == 0) return;
    edgeArray.bind();
    glDrawElements(GL_LINES, static_cast<GLsizei>(edgeIndexCount), GL_UNSIGNED_INT, nullptr);
  }

  void draw(std::size_t firstIndex, std::size_t count) const {
    if (count == 0) return;
    vertexArray.bind();
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(count), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(firstIndex * sizeof(std::uint32_t)));
  }
};

// What a texture was last made from, to skip unchanged re-uploads: the size and a 64-bit hash of the pixels
// rather than a copy of them (a model's textures are photo-size, up to io::kMaxModelTextureBytes in all, and a
// copy of each doubled what rendering a model holds).
struct PixelsKey {
  int width = 0, height = 0, channels = 0;
  std::size_t hash = 0;
  static PixelsKey of(const Image& image) {
    const std::string_view bytes(reinterpret_cast<const char*>(image.pixels.data()), image.pixels.size());
    return {image.width, image.height, image.channels, std::hash<std::string_view>{}(bytes)};
  }
  bool operator==(const PixelsKey&) const = default;
};

// A texture and what it was last given.
struct TextureSlot {
  PixelsKey source;
  Texture2D texture;
  bool present() const { return !texture.empty(); }
};

struct FinDraw {
  std::size_t fin = 0;  // texture slot: FinMesh::fin
  std::size_t firstIndex = 0, indexCount = 0;
};

struct ModelRenderer::Impl {
  Program shade, silhouette, lines;
  GeometryBuffers body, fins, eyes;
  Bounds3 bodyBounds, finBounds;
  std::vector<FinDraw> finDraws;
  TextureSlot bodyTexture;
  std::vector<TextureSlot> finTextures;  // by FinMesh::fin
  Texture2D white;  // 1x1 opaque white: bound where a part has no texture
  std::size_t textureUploads = 0;

  Buffer curveBuffer;
  VertexArray curveArray;
  std::vector<GLint> curveFirsts;
  std::vector<GLsizei> curveCounts;

  void setTexture(TextureSlot& slot, const Image& image, const std::string& what) {
    const PixelsKey key = PixelsKey::of(image);
    if (key == slot.source && (slot.present() || image.empty())) return;
    if (image.empty()) {
      slot.source = key;
      slot.texture = Texture2D();
      return;
    }
    if (image.channels != 3 && image.channels != 4)
      fail(ExitCode::DataErr, what + " has " + std::to_string(image.channels) + " channels, expected 4 (RGBA) or 3");
    if (image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
      fail(ExitCode::DataErr,
           what + " has " + std::to_string(image.pixels.size()) + " bytes, not width * height * channels");
    // Refused as bad data before anything is allocated: a model's textures have its photo's size, which the model
    // loader keeps within seg::kMaxImageSide, the smallest limit OpenGL 4.5 allows; a driver could still offer less.
    GLint maxSize = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &maxSize);
    if (image.width > maxSize || image.height > maxSize)
      fail(ExitCode::DataErr, what + " is " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                                  ", larger than this OpenGL's texture limit of " + std::to_string(maxSize) +
                                  " pixels per side");
    Image rgba;
    if (image.channels == 3) {
      Image opaque(image.width, image.height, 4, 255);
      for (std::size_t i = 0; i < static_cast<std::size_t>(image.width) * image.height; ++i)
        for (std::size_t c = 0; c < 3; ++c) opaque.pixels[i * 4 + c] = image.pixels[i * 3 + c];
      rgba = std::move(opaque);
    } else {
      rgba = image;
    }
    // Colours under the transparent texels, so bilinear filtering and mipmaps at a cut-out's edge do not blend in
    // the black that seg::cutoutTexture leaves outside the mask (built models already have them: idempotent).
    fillTransparentColors(rgba);
    if (slot.texture.empty() || slot.texture.size() != glm::ivec2(image.width, image.height)) {
      slot.texture = Texture2D::create(image.width, image.height, GL_RGBA8, mipLevels(image.width, image.height));
      slot.texture.setFilters(GL_LINEAR_MIPMAP_LINEAR, GL_LINEAR);
      slot.texture.setWrap(GL_CLAMP_TO_EDGE);
    }
    slot.texture.upload(GL_RGBA, GL_UNSIGNED_BYTE, rgba.pixels.data());
    slot.texture.generateMipmaps();
    slot.source = key;
    ++textureUploads;
  }

  const Texture2D& textureOf(const TextureSlot& slot) const { return slot.present() ? slot.texture : white; }
};

ModelRenderer::ModelRenderer() : m_impl(std::make_unique<Impl>()) {
  Impl& d = *m_impl;
  const Shader vert = Shader::compile(GL_VERTEX_SHADER, shaderSource("model.vert"), "model.vert");
  const Shader shadeFrag = Shader::compile(GL_FRAGMENT_SHADER, shaderSource("model.frag"), "model.frag");
  const Shader silFrag = Shader::compile(GL_FRAGMENT_SHADER, shaderSource("silhouette.frag"), "silhouette.frag");
  const Shader lineFrag = Shader::compile(GL_FRAGMENT_SHADER, shaderSource("lines.frag"), "lines.frag");
  d.shade = Program::link({&vert, &shadeFrag}, "model");
  d.silhouette = Program::link({&vert, &silFrag}, "silhouette");
  d.lines = Program::link({&vert, &lineFrag}, "lines");
  d.white = Texture2D::create(1, 1, GL_RGBA8);
  const std::uint8_t white[4] = {255, 255, 255, 255};
  d.white.upload(GL_RGBA, GL_UNSIGNED_BYTE, white);
  d.curveArray = VertexArray::create();
}

ModelRenderer::~ModelRenderer() = default;

void ModelRenderer::setPhotoFrame(glm::ivec2 size) { m_photoFrame = size; }

void ModelRenderer::setBodyMesh(const MeshData& mesh) {
  checkMesh(mesh, "body mesh");
  Impl& d = *m_impl;
  d.body.upload(mesh.positions, mesh.normals, mesh.uvs, mesh.indices);
  d.bodyBounds = Bounds3();
  for (const glm::vec3& p : mesh.positions) d.bodyBounds.add(p);
}

void ModelRenderer::setFinMeshes(std::span<const FinMesh> fins) {
  Impl& d = *m_impl;
  std::size_t vertices = 0, indices = 0;
  for (const FinMesh& f : fins) {
    checkMesh(f.mesh, std::string(partName(f.kind)) + (f.twin ? " twin" : "") + " fin mesh");
    vertices += f.mesh.positions.size();
    indices += f.mesh.indices.size();
  }
  if (vertices > 0x0FFFFFFFu) fail(ExitCode::DataErr, "fin meshes have too many vertices");
  std::vector<glm::vec3> positions, normals;
  std::vector<glm::vec2> uvs;
  std::vector<std::uint32_t> idx;
  positions.reserve(vertices);
  normals.reserve(vertices);
  uvs.reserve(vertices);
  idx.reserve(indices);
  d.finDraws.clear();
  d.finBounds = Bounds3();
  for (const FinMesh& f : fins) {
    const auto base = static_cast<std::uint32_t>(positions.size());
    if (f.fin < 0) fail(ExitCode::DataErr, "fin mesh with a negative fin index");
    d.finDraws.push_back({std::size_t(f.fin), idx.size(), f.mesh.indices.size()});
    positions.insert(positions.end(), f.mesh.positions.begin(), f.mesh.positions.end());
    normals.insert(normals.end(), f.mesh.normals.begin(), f.mesh.normals.end());
    uvs.insert(uvs.end(), f.mesh.uvs.begin(), f.mesh.uvs.end());
    for (std::uint32_t i : f.mesh.indices) idx.push_back(base + i);
    for (const glm::vec3& p : f.mesh.positions) d.finBounds.add(p);
  }
  d.fins.upload(positions, normals, uvs, idx);
}

void ModelRenderer::setEyeMeshes(std::span<const MeshData> eyes) {
  std::vector<glm::vec3> positions, normals;
  std::vector<glm::vec2> uvs;
  std::vector<std::uint32_t> idx;
  for (const MeshData& e : eyes) {
    checkMesh(e, "eye mesh");
    const auto base = static_cast<std::uint32_t>(positions.size());
    positions.insert(positions.end(), e.positions.begin(), e.positions.end());
    normals.insert(normals.end(), e.normals.begin(), e.normals.end());
    uvs.insert(uvs.end(), e.uvs.begin(), e.uvs.end());
    for (std::uint32_t i : e.indices) idx.push_back(base + i);
  }
  m_impl->eyes.upload(positions, normals, uvs, idx);
}

void ModelRenderer::setBodyTexture(const Image& rgba) { m_impl->setTexture(m_impl->bodyTexture, rgba, "body texture"); }

void ModelRenderer::setFinTexture(std::size_t fin, const Image& rgba) {
  if (fin >= m_impl->finTextures.size()) m_impl->finTextures.resize(fin + 1);
  m_impl->setTexture(m_impl->finTextures[fin], rgba, "texture of fin " + std::to_string(fin));
}

void ModelRenderer::setFinTextureCount(std::size_t count) {
  if (count < m_impl->finTextures.size()) m_impl->finTextures.resize(count);
}

void ModelRenderer::setSectionCurves(const std::vector<std::vector<glm::vec3>>& curves) {
  Impl& d = *m_impl;
  std::vector<glm::vec3> points;
  d.curveFirsts.clear();
  d.curveCounts.clear();
  for (const auto& c : curves) {
    d.curveFirsts.push_back(static_cast<GLint>(points.size()));
    d.curveCounts.push_back(static_cast<GLsizei>(c.size()));
    points.insert(points.end(), c.begin(), c.end());
  }
  const std::size_t bytes = points.size() * sizeof(glm::vec3);
  if (d.curveBuffer.empty() || d.curveBuffer.size() != std::max<std::size_t>(bytes, 1)) {
    d.curveBuffer = Buffer::create();
    d.curveBuffer.setData(nullptr, std::max<std::size_t>(bytes, 1), GL_DYNAMIC_DRAW);
    d.curveArray.setVertexBuffer(0, d.curveBuffer, 0, sizeof(glm::vec3));
    d.curveArray.setAttribute(0, 0, 3, GL_FLOAT, 0);
  }
  if (bytes > 0) d.curveBuffer.setSubData(0, points.data(), bytes);
}

Bounds3 ModelRenderer::bounds(bool bodyOnly) const {
  Bounds3 b = m_impl->bodyBounds;
  if (!bodyOnly) b.add(m_impl->finBounds);
  return b;
}

std::size_t ModelRenderer::bodyVertexCount() const { return m_impl->body.vertexCount; }
std::size_t ModelRenderer::bodyTriangleCount() const { return m_impl->body.indexCount / 3; }
std::size_t ModelRenderer::finCount() const { return m_impl->finDraws.size(); }
std::size_t ModelRenderer::textureUploads() const { return m_impl->textureUploads; }
std::size_t ModelRenderer::bodyReallocations() const { return m_impl->body.reallocations; }

ViewParams ModelRenderer::presetView(ViewPreset preset, glm::ivec2 size, bool perspective) const {
  const float aspect = size.y > 0 ? float(size.x) / float(size.y) : 1.0f;
  return ViewParams::fromOrbit(presetCamera(preset, bounds(), m_snoutDirection, aspect, perspective));
}

void ModelRenderer::render(RenderTarget& target, const ViewParams& view, const RenderStyle& style) {
  Impl& d = *m_impl;
  if (target.empty() || target.size().x <= 0 || target.size().y <= 0)
    fail(ExitCode::Software, "render into an empty target");
  if (!style.silhouette && !hasDepthAttachment(target))
    fail(ExitCode::Software, "shaded render needs a target with a depth attachment");
  const Bounds3 sceneBounds = bounds(style.bodyOnly);
  const CameraMatrices cam = cameraMatrices(view, target.size(), m_photoFrame, sceneBounds);
  // Clip y negated: framebuffer row 0 (gl_FragCoord.y < 1) receives the picture's top row, so the colour texture is
  // stored top row first like the canvas'. The flip mirrors window-space winding, hence glFrontFace(GL_CW) below.
  glm::mat4 flip(1.0f);
  flip[1][1] = -1.0f;
  const glm::mat4 viewProjection = flip * cam.projection * cam.view;

  StateScope state;
  TargetBinding binding(target);
  glFrontFace(GL_CW);
  glCullFace(GL_BACK);
  // Geometry in front of the near or beyond the far plane is kept (orbiting close to the model in the editor).
  glEnable(GL_DEPTH_CLAMP);
  const GLuint fb = target.framebuffer().id();
  const float one = 1.0f;
  glClearNamedFramebufferfv(fb, GL_DEPTH, 0, &one);

  const auto drawFins = [&](const Program& p) {
    for (const FinDraw& f : d.finDraws) {
      const bool textured = f.fin < d.finTextures.size() && d.finTextures[f.fin].present();
      (textured ? d.finTextures[f.fin].texture : d.white).bind(0);
      p.setUniform("u_alphaTest", textured);
      p.setUniform("u_textured", style.textured && textured);
      d.fins.draw(f.firstIndex, f.indexCount);
    }
  };

  if (style.silhouette) {
    const float zero[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    glClearNamedFramebufferfv(fb, GL_COLOR, 0, zero);
    const Program& p = d.silhouette;
    p.use();
    p.setUniform("u_viewProjection", viewProjection);
    p.setUniform("u_alphaTest", false);
    d.body.draw(0, d.body.indexCount);
    d.eyes.draw(0, d.eyes.indexCount);
    if (!style.bodyOnly) drawFins(p);
    return;
  }

  const float background[4] = {style.background.r, style.background.g, style.background.b, style.background.a};
  glClearNamedFramebufferfv(fb, GL_COLOR, 0, background);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  const bool overlays = style.wireframe || (style.sectionCurves && !d.curveCounts.empty());
  if (overlays) {
    // The filled surfaces are pushed back a little so lines lying on them pass the depth test.
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.0f, 1.0f);
  }
  const glm::mat3 viewRotation(cam.view);
  glm::vec3 light =
      style.lightFollowsCamera ? glm::transpose(viewRotation) * style.lightDirection : style.lightDirection;
  light = glm::length(light) > 1e-12f ? glm::normalize(light) : -cam.forward;

  const Program& p = d.shade;
  p.use();
  p.setUniform("u_viewProjection", viewProjection);
  p.setUniform("u_albedo", style.albedo);
  p.setUniform("u_lightDir", light);
  p.setUniform("u_lightColor", style.lightColor);
  p.setUniform("u_ambient", style.ambient);
  p.setUniform("u_specular", style.specular);
  p.setUniform("u_shininess", std::max(style.shininess, 1.0f));
  p.setUniform("u_toViewer", -cam.forward);

  // Body: closed and outward-facing, so back faces are culled.
  glEnable(GL_CULL_FACE);
  p.setUniform("u_alphaTest", false);
  p.setUniform("u_doubleSided", false);
  p.setUniform("u_textured", style.textured && d.bodyTexture.present());
  d.textureOf(d.bodyTexture).bind(0);
  d.body.draw(0, d.body.indexCount);
  d.eyes.draw(0, d.eyes.indexCount);
  // Fins: closed solids, drawn without culling and lit on the side seen (a fin mesh from a caller may be flat).
  glDisable(GL_CULL_FACE);
  if (!style.bodyOnly) {
    p.setUniform("u_doubleSided", true);
    drawFins(p);
  }

  if (overlays) {
    glDisable(GL_POLYGON_OFFSET_FILL);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_FALSE);
    const Program& l = d.lines;
    l.use();
    l.setUniform("u_viewProjection", viewProjection);
    if (style.wireframe) {
      // Hidden edges fail the depth test against the (offset) surfaces drawn above.
      l.setUniform("u_color", style.wireColor);
      d.body.drawEdges();
      if (!style.bodyOnly) d.fins.drawEdges();
    }
    if (style.sectionCurves && !d.curveCounts.empty()) {
      d.curveArray.bind();
      l.setUniform("u_color", style.sectionColor);
      glMultiDrawArrays(GL_LINE_LOOP, d.curveFirsts.data(), d.curveCounts.data(),
                        static_cast<GLsizei>(d.curveCounts.size()));
      if (style.highlightSection >= 0 && std::size_t(style.highlightSection) < d.curveCounts.size()) {
        l.setUniform("u_color", style.highlightColor);
        glDrawArrays(GL_LINE_LOOP, d.curveFirsts[std::size_t(style.highlightSection)],
                     d.curveCounts[std::size_t(style.highlightSection)]);
      }
    }
  }
}

Mask readSilhouette(const RenderTarget& target) {
  if (target.empty()) return Mask();
  const glm::ivec2 size = target.size();
  Mask m(size.x, size.y);
  // The colour texture is stored top row first (see ModelRenderer::render), which is Mask's row order.
  target.color().download(GL_RED, GL_UNSIGNED_BYTE, m.data.data(), m.data.size());
  for (auto& v : m.data) v = v >= 128 ? 255 : 0;
  return m;
}

}  // namespace fish::gl
