#include "gl/objects.h"

#include <algorithm>
#include <string>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "geom/error.h"

namespace fish::gl {

namespace detail {
void deleteBuffer(GLuint id) { glDeleteBuffers(1, &id); }
void deleteVertexArray(GLuint id) { glDeleteVertexArrays(1, &id); }
void deleteTexture(GLuint id) { glDeleteTextures(1, &id); }
void deleteRenderbuffer(GLuint id) { glDeleteRenderbuffers(1, &id); }
void deleteFramebuffer(GLuint id) { glDeleteFramebuffers(1, &id); }
void deleteShader(GLuint id) { glDeleteShader(id); }
void deleteProgram(GLuint id) { glDeleteProgram(id); }
}  // namespace detail

namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ExitCode::Software, "GL: " + message); }

// Sets the pixel pack or unpack state so that client memory is read/written tightly packed (alignment 1, no row
// length, no skips, no pixel buffer bound) and restores the caller's state afterwards. GL's default alignment
// of 4 would otherwise skew every RGB or single-channel row whose byte width is not a multiple of 4.
class PixelStoreScope {
 public:
  explicit PixelStoreScope(bool pack)
      : m_names(pack ? k_pack : k_unpack), m_bufferTarget(pack ? GL_PIXEL_PACK_BUFFER : GL_PIXEL_UNPACK_BUFFER) {
    for (int i = 0; i < 4; ++i) glGetIntegerv(m_names[i], &m_saved[i]);
    glGetIntegerv(pack ? GL_PIXEL_PACK_BUFFER_BINDING : GL_PIXEL_UNPACK_BUFFER_BINDING, &m_savedBuffer);
    glPixelStorei(m_names[0], 1);
    for (int i = 1; i < 4; ++i) glPixelStorei(m_names[i], 0);
    if (m_savedBuffer != 0) glBindBuffer(m_bufferTarget, 0);
  }
  ~PixelStoreScope() {
    for (int i = 0; i < 4; ++i) glPixelStorei(m_names[i], m_saved[i]);
    if (m_savedBuffer != 0) glBindBuffer(m_bufferTarget, static_cast<GLuint>(m_savedBuffer));
  }
  PixelStoreScope(const PixelStoreScope&) = delete;
  PixelStoreScope& operator=(const PixelStoreScope&) = delete;

 private:
  static constexpr GLenum k_pack[4] = {GL_PACK_ALIGNMENT, GL_PACK_ROW_LENGTH, GL_PACK_SKIP_PIXELS,
                                       GL_PACK_SKIP_ROWS};
  static constexpr GLenum k_unpack[4] = {GL_UNPACK_ALIGNMENT, GL_UNPACK_ROW_LENGTH, GL_UNPACK_SKIP_PIXELS,
                                         GL_UNPACK_SKIP_ROWS};
  const GLenum* m_names;
  GLenum m_bufferTarget;
  GLint m_saved[4] = {};
  GLint m_savedBuffer = 0;
};

// Info logs are multi-line; fish::Error messages are one line, so lines are joined with " | ".
std::string oneLine(std::string log) {
  while (!log.empty() && (log.back() == '\n' || log.back() == '\r' || log.back() == ' ' || log.back() == '\0'))
    log.pop_back();
  std::string out;
  out.reserve(log.size());
  for (char c : log) {
    if (c == '\n')
      out += " | ";
    else if (c != '\r')
      out += c;
  }
  return out;
}

std::string shaderInfoLog(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(length > 0 ? length : 0), '\0');
  if (length > 0) glGetShaderInfoLog(shader, length, nullptr, log.data());
  return oneLine(std::move(log));
}

std::string programInfoLog(GLuint program) {
  GLint length = 0;
  glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(length > 0 ? length : 0), '\0');
  if (length > 0) glGetProgramInfoLog(program, length, nullptr, log.data());
  return oneLine(std::move(log));
}

std::string stageName(GLenum stage) {
  switch (stage) {
    case GL_VERTEX_SHADER: return "vertex";
    case GL_FRAGMENT_SHADER: return "fragment";
    case GL_GEOMETRY_SHADER: return "geometry";
    case GL_TESS_CONTROL_SHADER: return "tessellation control";
    case GL_TESS_EVALUATION_SHADER: return "tessellation evaluation";
    case GL_COMPUTE_SHADER: return "compute";
    default: return glEnumName(stage);
  }
}

void checkSize(int width, int height, GLenum limit, const char* what) {
  GLint maxSize = 0;
  glGetIntegerv(limit, &maxSize);
  if (width <= 0 || height <= 0 || width > maxSize || height > maxSize)
    fail(std::string(what) + " size " + std::to_string(width) + "x" + std::to_string(height) +
         " is outside 1.." + std::to_string(maxSize));
}

}  // namespace

// ---- Buffer ----

Buffer Buffer::create() {
  Buffer b;
  GLuint id = 0;
  glCreateBuffers(1, &id);
  if (id == 0) fail("glCreateBuffers failed");
  b.m_name = detail::UniqueName<&detail::deleteBuffer>(id);
  return b;
}

void Buffer::setData(const void* data, std::size_t bytes, GLenum usage) {
  glNamedBufferData(id(), static_cast<GLsizeiptr>(bytes), data, usage);
  m_size = bytes;
}

void Buffer::setSubData(std::size_t offset, const void* data, std::size_t bytes) {
  if (offset + bytes > m_size)
    fail("buffer sub-data [" + std::to_string(offset) + ", " + std::to_string(offset + bytes) +
         ") exceeds the buffer's " + std::to_string(m_size) + " bytes");
  glNamedBufferSubData(id(), static_cast<GLintptr>(offset), static_cast<GLsizeiptr>(bytes), data);
}

// ---- VertexArray ----

VertexArray VertexArray::create() {
  VertexArray v;
  GLuint id = 0;
  glCreateVertexArrays(1, &id);
  if (id == 0) fail("glCreateVertexArrays failed");
  v.m_name = detail::UniqueName<&detail::deleteVertexArray>(id);
  return v;
}

void VertexArray::bind() const { glBindVertexArray(id()); }

void VertexArray::setVertexBuffer(GLuint binding, const Buffer& buffer, std::size_t offset, GLsizei stride) {
  glVertexArrayVertexBuffer(id(), binding, buffer.id(), static_cast<GLintptr>(offset), stride);
}

void VertexArray::setElementBuffer(const Buffer& buffer) { glVertexArrayElementBuffer(id(), buffer.id()); }

void VertexArray::setAttribute(GLuint location, GLuint binding, GLint components, GLenum type,
                               GLuint relativeOffset, bool normalized) {
  glEnableVertexArrayAttrib(id(), location);
  glVertexArrayAttribFormat(id(), location, components, type, normalized ? GL_TRUE : GL_FALSE, relativeOffset);
  glVertexArrayAttribBinding(id(), location, binding);
}

// ---- Texture2D ----

Texture2D Texture2D::create(int width, int height, GLenum internalFormat, int levels) {
  checkSize(width, height, GL_MAX_TEXTURE_SIZE, "texture");
  Texture2D t;
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D, 1, &id);
  if (id == 0) fail("glCreateTextures failed");
  t.m_name = detail::UniqueName<&detail::deleteTexture>(id);
  glTextureStorage2D(id, levels, internalFormat, width, height);
  t.m_width = width;
  t.m_height = height;
  t.m_internalFormat = internalFormat;
  t.setFilters(GL_NEAREST, GL_NEAREST);
  t.setWrap(GL_CLAMP_TO_EDGE);
  return t;
}

void Texture2D::upload(int x, int y, int w, int h, GLenum format, GLenum type, const void* pixels, int level) {
  PixelStoreScope scope(false);
  glTextureSubImage2D(id(), level, x, y, w, h, format, type, pixels);
}

void Texture2D::download(GLenum format, GLenum type, void* out, std::size_t outBytes, int level) const {
  PixelStoreScope scope(true);
  glGetTextureImage(id(), level, format, type, static_cast<GLsizei>(outBytes), out);
}

void Texture2D::setMinFilter(GLenum filter) { glTextureParameteri(id(), GL_TEXTURE_MIN_FILTER, GLint(filter)); }
void Texture2D::setMagFilter(GLenum filter) { glTextureParameteri(id(), GL_TEXTURE_MAG_FILTER, GLint(filter)); }
void Texture2D::setWrap(GLenum wrap) {
  glTextureParameteri(id(), GL_TEXTURE_WRAP_S, GLint(wrap));
  glTextureParameteri(id(), GL_TEXTURE_WRAP_T, GLint(wrap));
}
void Texture2D::generateMipmaps() { glGenerateTextureMipmap(id()); }
void Texture2D::bind(GLuint unit) const { glBindTextureUnit(unit, id()); }

// ---- Renderbuffer ----

Renderbuffer Renderbuffer::create(int width, int height, GLenum internalFormat) {
  checkSize(width, height, GL_MAX_RENDERBUFFER_SIZE, "renderbuffer");
  Renderbuffer r;
  GLuint id = 0;
  glCreateRenderbuffers(1, &id);
  if (id == 0) fail("glCreateRenderbuffers failed");
  r.m_name = detail::UniqueName<&detail::deleteRenderbuffer>(id);
  glNamedRenderbufferStorage(id, internalFormat, width, height);
  r.m_width = width;
  r.m_height = height;
  return r;
}

// ---- Framebuffer ----

Framebuffer Framebuffer::create() {
  Framebuffer f;
  GLuint id = 0;
  glCreateFramebuffers(1, &id);
  if (id == 0) fail("glCreateFramebuffers failed");
  f.m_name = detail::UniqueName<&detail::deleteFramebuffer>(id);
  return f;
}

void Framebuffer::attachColor(const Texture2D& texture, int index) {
  const GLenum attachment = GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(index);
  glNamedFramebufferTexture(id(), attachment, texture.id(), 0);
  // Fragment output i goes to draw buffer i: make draw buffer i every attached colour slot i, so that outputs keep
  // their attachment whatever order the colours are attached in.
  GLint maxDrawBuffers = 1, maxColorAttachments = 1;
  glGetIntegerv(GL_MAX_DRAW_BUFFERS, &maxDrawBuffers);
  glGetIntegerv(GL_MAX_COLOR_ATTACHMENTS, &maxColorAttachments);
  std::vector<GLenum> buffers;
  for (int i = 0; i < std::min(maxDrawBuffers, maxColorAttachments); ++i) {
    GLint type = GL_NONE;
    glGetNamedFramebufferAttachmentParameteriv(id(), GL_COLOR_ATTACHMENT0 + GLenum(i),
                                               GL_FRAMEBUFFER_ATTACHMENT_OBJECT_TYPE, &type);
    buffers.push_back(type == GL_NONE ? GL_NONE : GL_COLOR_ATTACHMENT0 + GLenum(i));
  }
  while (buffers.size() > 1 && buffers.back() == GL_NONE) buffers.pop_back();
  glNamedFramebufferDrawBuffers(id(), GLsizei(buffers.size()), buffers.data());
  if (index == 0) glNamedFramebufferReadBuffer(id(), GL_COLOR_ATTACHMENT0);
}

void Framebuffer::attachDepth(const Renderbuffer& renderbuffer, GLenum attachment) {
  glNamedFramebufferRenderbuffer(id(), attachment, GL_RENDERBUFFER, renderbuffer.id());
}

void Framebuffer::attachDepth(const Texture2D& texture, GLenum attachment) {
  glNamedFramebufferTexture(id(), attachment, texture.id(), 0);
}

GLenum Framebuffer::status() const { return glCheckNamedFramebufferStatus(id(), GL_DRAW_FRAMEBUFFER); }

void Framebuffer::checkComplete() const {
  const GLenum s = status();
  if (s != GL_FRAMEBUFFER_COMPLETE) fail("framebuffer " + std::to_string(id()) + " is incomplete: " + glEnumName(s));
}

void Framebuffer::bind(GLenum target) const { glBindFramebuffer(target, id()); }

void Framebuffer::read(int x, int y, int w, int h, GLenum format, GLenum type, void* out, std::size_t outBytes,
                       int index) const {
  GLint previous = 0;
  glGetIntegerv(GL_READ_FRAMEBUFFER_BINDING, &previous);
  glNamedFramebufferReadBuffer(id(), GL_COLOR_ATTACHMENT0 + static_cast<GLenum>(index));
  glBindFramebuffer(GL_READ_FRAMEBUFFER, id());
  {
    PixelStoreScope scope(true);
    glReadnPixels(x, y, w, h, format, type, static_cast<GLsizei>(outBytes), out);
  }
  glBindFramebuffer(GL_READ_FRAMEBUFFER, static_cast<GLuint>(previous));
}

// ---- Shader / Program ----

Shader Shader::compile(GLenum stage, std::string_view source, std::string_view label) {
  Shader s;
  const GLuint id = glCreateShader(stage);
  if (id == 0) fail("glCreateShader(" + stageName(stage) + ") failed for " + std::string(label));
  s.m_name = detail::UniqueName<&detail::deleteShader>(id);
  s.m_stage = stage;
  s.m_label = std::string(label);
  const GLchar* text = source.data();
  const GLint length = static_cast<GLint>(source.size());
  glShaderSource(id, 1, &text, &length);
  glCompileShader(id);
  GLint ok = GL_FALSE;
  glGetShaderiv(id, GL_COMPILE_STATUS, &ok);
  if (ok != GL_TRUE)
    fail("compiling " + stageName(stage) + " shader " + s.m_label + " failed: " + shaderInfoLog(id));
  return s;
}

Program Program::link(std::initializer_list<const Shader*> shaders, std::string_view label) {
  Program p;
  const GLuint id = glCreateProgram();
  if (id == 0) fail("glCreateProgram failed for " + std::string(label));
  p.m_name = detail::UniqueName<&detail::deleteProgram>(id);
  p.m_label = std::string(label);
  for (const Shader* s : shaders) glAttachShader(id, s->id());
  glLinkProgram(id);
  // Detach so that deleting the Shader objects frees them now rather than when the program goes.
  for (const Shader* s : shaders) glDetachShader(id, s->id());
  GLint ok = GL_FALSE;
  glGetProgramiv(id, GL_LINK_STATUS, &ok);
  if (ok != GL_TRUE) fail("linking program " + p.m_label + " failed: " + programInfoLog(id));
  return p;
}

Program Program::fromSources(std::string_view vertexSource, std::string_view vertexLabel,
                             std::string_view fragmentSource, std::string_view fragmentLabel) {
  const Shader vs = Shader::compile(GL_VERTEX_SHADER, vertexSource, vertexLabel);
  const Shader fs = Shader::compile(GL_FRAGMENT_SHADER, fragmentSource, fragmentLabel);
  return link({&vs, &fs}, std::string(vertexLabel) + " + " + std::string(fragmentLabel));
}

void Program::use() const { glUseProgram(id()); }

GLint Program::uniformLocation(const std::string& name) const { return glGetUniformLocation(id(), name.c_str()); }

void Program::setUniform(const std::string& name, int v) const { glProgramUniform1i(id(), uniformLocation(name), v); }
void Program::setUniform(const std::string& name, float v) const {
  glProgramUniform1f(id(), uniformLocation(name), v);
}
void Program::setUniform(const std::string& name, const glm::vec2& v) const {
  glProgramUniform2fv(id(), uniformLocation(name), 1, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, const glm::vec3& v) const {
  glProgramUniform3fv(id(), uniformLocation(name), 1, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, const glm::vec4& v) const {
  glProgramUniform4fv(id(), uniformLocation(name), 1, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, const glm::ivec2& v) const {
  glProgramUniform2iv(id(), uniformLocation(name), 1, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, const glm::mat3& v) const {
  glProgramUniformMatrix3fv(id(), uniformLocation(name), 1, GL_FALSE, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, const glm::mat4& v) const {
  glProgramUniformMatrix4fv(id(), uniformLocation(name), 1, GL_FALSE, glm::value_ptr(v));
}
void Program::setUniform(const std::string& name, std::span<const glm::vec3> values) const {
  if (values.empty()) return;
  glProgramUniform3fv(id(), uniformLocation(name), static_cast<GLsizei>(values.size()),
                      glm::value_ptr(values.front()));
}

std::string glEnumName(GLenum value) {
  switch (value) {
    case GL_NO_ERROR: return "GL_NO_ERROR";
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    case GL_FRAMEBUFFER_COMPLETE: return "GL_FRAMEBUFFER_COMPLETE";
    case GL_FRAMEBUFFER_UNDEFINED: return "GL_FRAMEBUFFER_UNDEFINED";
    case GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT: return "GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT";
    case GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_DRAW_BUFFER";
    case GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER: return "GL_FRAMEBUFFER_INCOMPLETE_READ_BUFFER";
    case GL_FRAMEBUFFER_UNSUPPORTED: return "GL_FRAMEBUFFER_UNSUPPORTED";
    case GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE: return "GL_FRAMEBUFFER_INCOMPLETE_MULTISAMPLE";
    case GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS: return "GL_FRAMEBUFFER_INCOMPLETE_LAYER_TARGETS";
    case GL_RGBA8: return "GL_RGBA8";
    case GL_RGB8: return "GL_RGB8";
    case GL_R8: return "GL_R8";
    case GL_R8UI: return "GL_R8UI";
    case GL_DEPTH_COMPONENT24: return "GL_DEPTH_COMPONENT24";
    case GL_DEPTH24_STENCIL8: return "GL_DEPTH24_STENCIL8";
    default: break;
  }
  static constexpr char k_hex[] = "0123456789ABCDEF";
  std::string s = "0x";
  for (int shift = 12; shift >= 0; shift -= 4) s += k_hex[(value >> shift) & 0xF];
  return s;
}

}  // namespace fish::gl
