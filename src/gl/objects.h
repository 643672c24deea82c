#pragma once
// Move-only owners of GL object names (GL 4.5 direct state access, glCreate*). Modelled on Magnum's GL::Buffer:
// - a default-constructed object is empty (id() == 0) and touches no GL state, so members can be declared before
//   a context exists; the static create() functions make the GL object and need a current context;
// - moving transfers the name and leaves the source empty;
// - release() returns the name and forgets it (the caller then owns it); the destructor deletes what is owned.
// All objects must be destroyed (or released) while their context is current. Errors are thrown as
// fish::Error(ExitCode::Software) with GL's own message (info log, framebuffer status) included.
#include <cstddef>
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>
#include <utility>

#include <glm/mat3x3.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "gl/gl.h"

namespace fish::gl {

namespace detail {

// Owns one GL name; Delete(name) frees it. The single place that implements the move/release semantics.
template <void (*Delete)(GLuint)>
class UniqueName {
 public:
  UniqueName() = default;
  explicit UniqueName(GLuint id) : m_id(id) {}
  UniqueName(UniqueName&& other) noexcept : m_id(std::exchange(other.m_id, 0)) {}
  UniqueName& operator=(UniqueName&& other) noexcept {
    if (this != &other) {
      reset();
      m_id = std::exchange(other.m_id, 0);
    }
    return *this;
  }
  UniqueName(const UniqueName&) = delete;
  UniqueName& operator=(const UniqueName&) = delete;
  ~UniqueName() { reset(); }

  GLuint id() const { return m_id; }
  GLuint release() { return std::exchange(m_id, 0); }
  void reset() {
    if (m_id != 0) Delete(std::exchange(m_id, 0));
  }

 private:
  GLuint m_id = 0;
};

void deleteBuffer(GLuint id);
void deleteVertexArray(GLuint id);
void deleteTexture(GLuint id);
void deleteRenderbuffer(GLuint id);
void deleteFramebuffer(GLuint id);
void deleteShader(GLuint id);
void deleteProgram(GLuint id);

}  // namespace detail

// Buffer object (vertex, index, uniform or storage data); sizes in bytes.
class Buffer {
 public:
  Buffer() = default;  // empty
  static Buffer create();

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }

  // Reallocates to `bytes` bytes (glNamedBufferData); data may be null (contents undefined).
  void setData(const void* data, std::size_t bytes, GLenum usage = GL_STATIC_DRAW);
  template <class T>
  void setData(std::span<const T> data, GLenum usage = GL_STATIC_DRAW) {
    setData(data.data(), data.size_bytes(), usage);
  }
  // Overwrites [offset, offset + bytes) of the current storage.
  void setSubData(std::size_t offset, const void* data, std::size_t bytes);
  std::size_t size() const { return m_size; }  // bytes allocated by the last setData

 private:
  detail::UniqueName<&detail::deleteBuffer> m_name;
  std::size_t m_size = 0;
};

// Vertex array object. Core profile needs one bound for every draw, even an attribute-less one.
class VertexArray {
 public:
  VertexArray() = default;  // empty
  static VertexArray create();

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }

  void bind() const;
  // Binding point `binding` reads `buffer` from `offset` with `stride` bytes per vertex.
  void setVertexBuffer(GLuint binding, const Buffer& buffer, std::size_t offset, GLsizei stride);
  void setElementBuffer(const Buffer& buffer);
  // Enables attribute `location`: `components` values of `type` at `relativeOffset` bytes in each vertex of
  // binding point `binding`. Integer types with normalized == false are converted to float.
  void setAttribute(GLuint location, GLuint binding, GLint components, GLenum type, GLuint relativeOffset,
                    bool normalized = false);

 private:
  detail::UniqueName<&detail::deleteVertexArray> m_name;
};

// Immutable-storage 2D texture (glTextureStorage2D), one mip level unless asked. Sizes in texels.
// Filters default to GL_NEAREST and wrapping to GL_CLAMP_TO_EDGE.
class Texture2D {
 public:
  Texture2D() = default;  // empty
  // internalFormat is a sized format: GL_RGBA8, GL_RGB8, GL_R8, GL_R8UI, GL_R32F, ...
  static Texture2D create(int width, int height, GLenum internalFormat, int levels = 1);

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }
  int width() const { return m_width; }
  int height() const { return m_height; }
  glm::ivec2 size() const { return {m_width, m_height}; }
  GLenum internalFormat() const { return m_internalFormat; }

  // Uploads a w x h block at texel (x, y) of `level`. `pixels` rows are tightly packed (any width, any channel
  // count: GL_UNPACK_ALIGNMENT is set to 1 for the call and restored). Row 0 of `pixels` goes to texture row y.
  // format/type as for glTextureSubImage2D, e.g. GL_RGB + GL_UNSIGNED_BYTE, GL_RED_INTEGER + GL_UNSIGNED_BYTE.
  void upload(int x, int y, int w, int h, GLenum format, GLenum type, const void* pixels, int level = 0);
  // Whole level 0.
  void upload(GLenum format, GLenum type, const void* pixels) {
    upload(0, 0, m_width, m_height, format, type, pixels);
  }
  // Reads level `level` into `out` (tightly packed rows, row 0 first; GL_PACK_ALIGNMENT 1 for the call).
  void download(GLenum format, GLenum type, void* out, std::size_t outBytes, int level = 0) const;

  void setMinFilter(GLenum filter);
  void setMagFilter(GLenum filter);
  void setFilters(GLenum minFilter, GLenum magFilter) {
    setMinFilter(minFilter);
    setMagFilter(magFilter);
  }
  void setWrap(GLenum wrap);  // both S and T
  void generateMipmaps();
  void bind(GLuint unit) const;  // glBindTextureUnit

 private:
  detail::UniqueName<&detail::deleteTexture> m_name;
  int m_width = 0;
  int m_height = 0;
  GLenum m_internalFormat = 0;
};

// Renderbuffer, typically the depth attachment of an offscreen framebuffer.
class Renderbuffer {
 public:
  Renderbuffer() = default;  // empty
  // internalFormat e.g. GL_DEPTH_COMPONENT24, GL_DEPTH24_STENCIL8.
  static Renderbuffer create(int width, int height, GLenum internalFormat);

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }
  glm::ivec2 size() const { return {m_width, m_height}; }

 private:
  detail::UniqueName<&detail::deleteRenderbuffer> m_name;
  int m_width = 0;
  int m_height = 0;
};

// Framebuffer object. Attachments are referenced, not owned: keep them alive as long as the framebuffer is used.
class Framebuffer {
 public:
  Framebuffer() = default;  // empty
  static Framebuffer create();

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }

  // Attaches level 0 of `texture` to GL_COLOR_ATTACHMENT0 + index and makes it a draw buffer.
  void attachColor(const Texture2D& texture, int index = 0);
  // attachment: GL_DEPTH_ATTACHMENT, GL_STENCIL_ATTACHMENT or GL_DEPTH_STENCIL_ATTACHMENT.
  void attachDepth(const Renderbuffer& renderbuffer, GLenum attachment = GL_DEPTH_ATTACHMENT);
  void attachDepth(const Texture2D& texture, GLenum attachment = GL_DEPTH_ATTACHMENT);

  GLenum status() const;  // glCheckNamedFramebufferStatus for GL_DRAW_FRAMEBUFFER
  // Throws fish::Error naming the status (e.g. GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT) unless complete.
  void checkComplete() const;

  void bind(GLenum target = GL_FRAMEBUFFER) const;
  // Reads a w x h block at (x, y) of colour attachment `index`, GL's bottom-up coordinates: row 0 of `out` is
  // framebuffer row y. Tightly packed (GL_PACK_ALIGNMENT 1 for the call).
  void read(int x, int y, int w, int h, GLenum format, GLenum type, void* out, std::size_t outBytes,
            int index = 0) const;

 private:
  detail::UniqueName<&detail::deleteFramebuffer> m_name;
};

// One compiled shader stage.
class Shader {
 public:
  Shader() = default;  // empty
  // stage: GL_VERTEX_SHADER, GL_FRAGMENT_SHADER, GL_COMPUTE_SHADER, ... `label` names the source in errors
  // (e.g. the file name). Throws fish::Error with the driver's info log when compilation fails.
  static Shader compile(GLenum stage, std::string_view source, std::string_view label);

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }
  GLenum stage() const { return m_stage; }
  const std::string& label() const { return m_label; }

 private:
  detail::UniqueName<&detail::deleteShader> m_name;
  GLenum m_stage = 0;
  std::string m_label;
};

// Linked program. Uniform setters use glProgramUniform* (no need to bind first) and silently ignore names the
// linker removed as unused (location -1), as GL does, so a shader edited live may drop a uniform.
class Program {
 public:
  Program() = default;  // empty
  // Links the stages; throws fish::Error with the info log when linking fails. The shaders may be destroyed after.
  static Program link(std::initializer_list<const Shader*> shaders, std::string_view label);
  // Compiles a vertex and a fragment stage and links them; labels are used in error messages.
  static Program fromSources(std::string_view vertexSource, std::string_view vertexLabel,
                             std::string_view fragmentSource, std::string_view fragmentLabel);

  GLuint id() const { return m_name.id(); }
  GLuint release() { return m_name.release(); }
  bool empty() const { return id() == 0; }
  const std::string& label() const { return m_label; }

  void use() const;
  GLint uniformLocation(const std::string& name) const;  // -1 when absent
  void setUniform(const std::string& name, int v) const;
  void setUniform(const std::string& name, bool v) const { setUniform(name, v ? 1 : 0); }
  void setUniform(const std::string& name, float v) const;
  void setUniform(const std::string& name, const glm::vec2& v) const;
  void setUniform(const std::string& name, const glm::vec3& v) const;
  void setUniform(const std::string& name, const glm::vec4& v) const;
  void setUniform(const std::string& name, const glm::ivec2& v) const;
  void setUniform(const std::string& name, const glm::mat3& v) const;
  void setUniform(const std::string& name, const glm::mat4& v) const;
  // Arrays: `name` is the array's name (e.g. "u_colors"); writes values[0..n) from element 0.
  void setUniform(const std::string& name, std::span<const glm::vec3> values) const;

 private:
  detail::UniqueName<&detail::deleteProgram> m_name;
  std::string m_label;
};

// Name of a GL enum for messages (GL_INVALID_OPERATION, GL_FRAMEBUFFER_UNSUPPORTED, ...); hex when unknown.
std::string glEnumName(GLenum value);

}  // namespace fish::gl
