#include <array>
#include <cstdint>
#include <random>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "gl/render_target.h"
#include "gl_test_context.h"

namespace fish::gl::test {
namespace {

constexpr const char* k_vertexSource = R"(#version 450 core
void main() { gl_Position = vec4(0.0, 0.0, 0.0, 1.0); }
)";
constexpr const char* k_fragmentSource = R"(#version 450 core
uniform float u_scale;
uniform vec2 u_offset;
uniform vec3 u_colors[2];
uniform ivec2 u_size;
uniform mat4 u_matrix;
out vec4 o_color;
void main() { o_color = u_matrix * vec4(u_colors[1] * u_scale + vec3(u_offset, float(u_size.x)), 1.0); }
)";

// How to make, test for and free each wrapped kind, for the typed RAII tests.
template <class T>
struct Kind;
template <>
struct Kind<Buffer> {
  static Buffer make() { return Buffer::create(); }
  static bool exists(GLuint id) { return glIsBuffer(id); }
  static void free(GLuint id) { glDeleteBuffers(1, &id); }
};
template <>
struct Kind<VertexArray> {
  static VertexArray make() { return VertexArray::create(); }
  static bool exists(GLuint id) { return glIsVertexArray(id); }
  static void free(GLuint id) { glDeleteVertexArrays(1, &id); }
};
template <>
struct Kind<Texture2D> {
  static Texture2D make() { return Texture2D::create(4, 3, GL_RGBA8); }
  static bool exists(GLuint id) { return glIsTexture(id); }
  static void free(GLuint id) { glDeleteTextures(1, &id); }
};
template <>
struct Kind<Renderbuffer> {
  static Renderbuffer make() { return Renderbuffer::create(4, 3, GL_DEPTH_COMPONENT24); }
  static bool exists(GLuint id) { return glIsRenderbuffer(id); }
  static void free(GLuint id) { glDeleteRenderbuffers(1, &id); }
};
template <>
struct Kind<Framebuffer> {
  static Framebuffer make() { return Framebuffer::create(); }
  static bool exists(GLuint id) { return glIsFramebuffer(id); }
  static void free(GLuint id) { glDeleteFramebuffers(1, &id); }
};
template <>
struct Kind<Shader> {
  static Shader make() { return Shader::compile(GL_VERTEX_SHADER, k_vertexSource, "test.vert"); }
  static bool exists(GLuint id) { return glIsShader(id); }
  static void free(GLuint id) { glDeleteShader(id); }
};
template <>
struct Kind<Program> {
  static Program make() { return Program::fromSources(k_vertexSource, "test.vert", k_fragmentSource, "test.frag"); }
  static bool exists(GLuint id) { return glIsProgram(id); }
  static void free(GLuint id) { glDeleteProgram(id); }
};

template <class T>
class GlObject : public GlTest {};
using ObjectKinds = ::testing::Types<Buffer, VertexArray, Texture2D, Renderbuffer, Framebuffer, Shader, Program>;
TYPED_TEST_SUITE(GlObject, ObjectKinds);

TYPED_TEST(GlObject, DefaultIsEmptyAndTouchesNothing) {
  TypeParam empty;
  EXPECT_EQ(empty.id(), 0u);
  EXPECT_TRUE(empty.empty());
  TypeParam moved = std::move(empty);
  EXPECT_EQ(moved.id(), 0u);
  EXPECT_EQ(moved.release(), 0u);
}

TYPED_TEST(GlObject, CreateMakesAnObjectAndTheDestructorDeletesIt) {
  GLuint id = 0;
  {
    TypeParam object = Kind<TypeParam>::make();
    id = object.id();
    ASSERT_NE(id, 0u);
    EXPECT_TRUE(Kind<TypeParam>::exists(id));
  }
  EXPECT_FALSE(Kind<TypeParam>::exists(id));
}

TYPED_TEST(GlObject, MoveConstructionTransfersTheName) {
  TypeParam a = Kind<TypeParam>::make();
  const GLuint id = a.id();
  TypeParam b(std::move(a));
  EXPECT_EQ(a.id(), 0u);  // NOLINT(bugprone-use-after-move): the empty state is the contract under test
  EXPECT_EQ(b.id(), id);
  EXPECT_TRUE(Kind<TypeParam>::exists(id));
}

TYPED_TEST(GlObject, MoveAssignmentDeletesTheOldNameAndTransfersTheNew) {
  TypeParam a = Kind<TypeParam>::make();
  TypeParam b = Kind<TypeParam>::make();
  const GLuint idA = a.id();
  const GLuint idB = b.id();
  ASSERT_NE(idA, idB);
  b = std::move(a);
  EXPECT_EQ(a.id(), 0u);  // NOLINT(bugprone-use-after-move)
  EXPECT_EQ(b.id(), idA);
  EXPECT_TRUE(Kind<TypeParam>::exists(idA));
  EXPECT_FALSE(Kind<TypeParam>::exists(idB));
  b = TypeParam();  // assigning the empty state deletes too
  EXPECT_FALSE(Kind<TypeParam>::exists(idA));
}

TYPED_TEST(GlObject, ReleaseHandsOverTheNameWithoutDeleting) {
  GLuint id = 0;
  {
    TypeParam object = Kind<TypeParam>::make();
    const GLuint original = object.id();
    id = object.release();
    EXPECT_EQ(id, original);
    EXPECT_EQ(object.id(), 0u);
    EXPECT_EQ(object.release(), 0u);
  }
  EXPECT_TRUE(Kind<TypeParam>::exists(id));
  Kind<TypeParam>::free(id);
  EXPECT_FALSE(Kind<TypeParam>::exists(id));
}

using GlObjects = GlTest;

std::vector<std::string> logLines(const std::string& log) {
  std::vector<std::string> lines;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\0')) line.pop_back();
    if (!line.empty()) lines.push_back(line);
  }
  return lines;
}

TEST_F(GlObjects, ShaderCompileErrorCarriesTheInfoLog) {
  const std::string bad = "#version 450 core\nout vec4 o;\nvoid main() { o = vec4(undeclared_thing); }\n";
  // The driver's own log, straight from GL, to compare the message against.
  const GLuint raw = glCreateShader(GL_FRAGMENT_SHADER);
  const char* text = bad.c_str();
  glShaderSource(raw, 1, &text, nullptr);
  glCompileShader(raw);
  GLint length = 0;
  glGetShaderiv(raw, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(length), '\0');
  glGetShaderInfoLog(raw, length, nullptr, log.data());
  glDeleteShader(raw);
  const auto lines = logLines(log);
  ASSERT_FALSE(lines.empty()) << "the driver gave no info log";

  try {
    Shader::compile(GL_FRAGMENT_SHADER, bad, "bad.frag");
    FAIL() << "expected fish::Error";
  } catch (const fish::Error& e) {
    const std::string message = e.what();
    EXPECT_EQ(e.code(), ExitCode::Software);
    EXPECT_NE(message.find("bad.frag"), std::string::npos) << message;
    EXPECT_NE(message.find("fragment"), std::string::npos) << message;
    EXPECT_NE(message.find("undeclared_thing"), std::string::npos) << message;
    for (const auto& line : lines) EXPECT_NE(message.find(line), std::string::npos) << line << "\nnot in\n" << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "fish::Error messages are one line";
  }
}

TEST_F(GlObjects, ProgramLinkErrorCarriesTheInfoLog) {
  // Compiles, but the function is never defined: only the linker can tell.
  const std::string fragment =
      "#version 450 core\nout vec4 o;\nvec4 neverDefined();\nvoid main() { o = neverDefined(); }\n";
  try {
    Program::fromSources(k_vertexSource, "ok.vert", fragment, "unlinked.frag");
    FAIL() << "expected fish::Error";
  } catch (const fish::Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("linking"), std::string::npos) << message;
    EXPECT_NE(message.find("neverDefined"), std::string::npos) << message;
  }
}

TEST_F(GlObjects, UniformSettersWriteByName) {
  Program p = Program::fromSources(k_vertexSource, "test.vert", k_fragmentSource, "test.frag");
  p.setUniform("u_scale", 2.5f);
  p.setUniform("u_offset", glm::vec2(1.0f, -2.0f));
  const std::array<glm::vec3, 2> colors = {glm::vec3(0.1f, 0.2f, 0.3f), glm::vec3(0.4f, 0.5f, 0.6f)};
  p.setUniform("u_colors", std::span<const glm::vec3>(colors));
  p.setUniform("u_size", glm::ivec2(7, 9));
  glm::mat4 m(1.0f);
  m[3][0] = 5.0f;
  p.setUniform("u_matrix", m);
  p.setUniform("u_not_there", 1.0f);  // ignored, as GL ignores location -1

  float f = 0.0f;
  glGetUniformfv(p.id(), p.uniformLocation("u_scale"), &f);
  EXPECT_EQ(f, 2.5f);
  float v2[2] = {};
  glGetUniformfv(p.id(), p.uniformLocation("u_offset"), v2);
  EXPECT_EQ(v2[1], -2.0f);
  float v3[3] = {};
  glGetUniformfv(p.id(), p.uniformLocation("u_colors[1]"), v3);
  EXPECT_EQ(v3[2], 0.6f);
  int iv[2] = {};
  glGetUniformiv(p.id(), p.uniformLocation("u_size"), iv);
  EXPECT_EQ(iv[1], 9);
  float m16[16] = {};
  glGetUniformfv(p.id(), p.uniformLocation("u_matrix"), m16);
  EXPECT_EQ(m16[12], 5.0f);
  EXPECT_EQ(p.uniformLocation("u_not_there"), -1);
}

// Rows whose byte width is not a multiple of 4 are where GL's default 4-byte alignment skews an upload.
TEST_F(GlObjects, TextureUploadsAndDownloadsTightlyPackedOddRows) {
  glPixelStorei(GL_UNPACK_ALIGNMENT, 8);  // a caller's setting, which the wrappers must restore
  glPixelStorei(GL_PACK_ALIGNMENT, 2);
  std::mt19937 rng(7);
  for (const auto& [format, internalFormat, channels] :
       {std::tuple{GLenum(GL_RGB), GLenum(GL_RGB8), 3}, std::tuple{GLenum(GL_RED), GLenum(GL_R8), 1},
        std::tuple{GLenum(GL_RED_INTEGER), GLenum(GL_R8UI), 1}}) {
    const int w = 5, h = 3;
    std::vector<std::uint8_t> pixels(std::size_t(w * h * channels));
    for (auto& p : pixels) p = static_cast<std::uint8_t>(rng());
    Texture2D t = Texture2D::create(w, h, internalFormat);
    EXPECT_EQ(t.size(), glm::ivec2(w, h));
    EXPECT_EQ(t.internalFormat(), internalFormat);
    t.upload(format, GL_UNSIGNED_BYTE, pixels.data());
    std::vector<std::uint8_t> back(pixels.size(), 0);
    t.download(format, GL_UNSIGNED_BYTE, back.data(), back.size());
    EXPECT_EQ(back, pixels) << glEnumName(internalFormat);

    // A one-texel sub-image lands at its texel offset (1, 2), leaving its neighbours alone.
    const std::array<std::uint8_t, 3> patch = {1, 2, 3};
    const std::size_t at = std::size_t((2 * w + 1) * channels);
    for (int c = 0; c < channels; ++c) pixels[at + std::size_t(c)] = patch[std::size_t(c)];
    t.upload(1, 2, 1, 1, format, GL_UNSIGNED_BYTE, patch.data());
    t.download(format, GL_UNSIGNED_BYTE, back.data(), back.size());
    EXPECT_EQ(back, pixels) << glEnumName(internalFormat);
  }
  GLint unpack = 0, pack = 0;
  glGetIntegerv(GL_UNPACK_ALIGNMENT, &unpack);
  glGetIntegerv(GL_PACK_ALIGNMENT, &pack);
  EXPECT_EQ(unpack, 8);
  EXPECT_EQ(pack, 2);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 4);
}

TEST_F(GlObjects, TextureCreateRejectsEmptySizes) {
  EXPECT_THROW(Texture2D::create(0, 4, GL_RGBA8), fish::Error);
  EXPECT_THROW(Renderbuffer::create(4, -1, GL_DEPTH_COMPONENT24), fish::Error);
}

TEST_F(GlObjects, BufferDataAndSubData) {
  Buffer b = Buffer::create();
  const std::array<float, 4> data = {1.0f, 2.0f, 3.0f, 4.0f};
  b.setData(std::span<const float>(data));
  EXPECT_EQ(b.size(), sizeof(data));
  const float two[2] = {9.0f, 8.0f};
  b.setSubData(sizeof(float), two, sizeof(two));
  std::array<float, 4> back{};
  glGetNamedBufferSubData(b.id(), 0, sizeof(back), back.data());
  EXPECT_EQ(back, (std::array<float, 4>{1.0f, 9.0f, 8.0f, 4.0f}));
  EXPECT_THROW(b.setSubData(3 * sizeof(float), two, sizeof(two)), fish::Error);
}

TEST_F(GlObjects, FramebufferClearsAndReadsBack) {
  const int w = 7, h = 5;
  Texture2D color = Texture2D::create(w, h, GL_RGBA8);
  Renderbuffer depth = Renderbuffer::create(w, h, GL_DEPTH_COMPONENT24);
  Framebuffer fb = Framebuffer::create();
  fb.attachColor(color);
  fb.attachDepth(depth);
  ASSERT_NO_THROW(fb.checkComplete());
  fb.bind();
  glViewport(0, 0, w, h);
  // Multiples of 1/255 (51, 102, 204), so the expected bytes do not depend on how the driver rounds.
  glClearColor(0.2f, 0.4f, 0.8f, 1.0f);
  glClearDepth(1.0);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  std::vector<std::uint8_t> pixels(std::size_t(w * h * 4), 0);
  fb.read(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data(), pixels.size());
  for (int i = 0; i < w * h; ++i) {
    ASSERT_EQ(pixels[std::size_t(4 * i + 0)], 51) << "pixel " << i;
    ASSERT_EQ(pixels[std::size_t(4 * i + 1)], 102) << "pixel " << i;
    ASSERT_EQ(pixels[std::size_t(4 * i + 2)], 204) << "pixel " << i;
    ASSERT_EQ(pixels[std::size_t(4 * i + 3)], 255) << "pixel " << i;
  }
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

TEST_F(GlObjects, IncompleteFramebufferThrowsWithItsStatus) {
  Framebuffer fb = Framebuffer::create();
  EXPECT_EQ(fb.status(), static_cast<GLenum>(GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT));
  try {
    fb.checkComplete();
    FAIL() << "expected fish::Error";
  } catch (const fish::Error& e) {
    EXPECT_NE(std::string(e.what()).find("GL_FRAMEBUFFER_INCOMPLETE_MISSING_ATTACHMENT"), std::string::npos)
        << e.what();
  }
}

TEST_F(GlObjects, RenderTargetRestoresBindingAndReadsRowsInEitherOrder) {
  const glm::ivec2 size(6, 4);
  RenderTarget target = RenderTarget::create(size);
  EXPECT_EQ(target.size(), size);
  glViewport(1, 2, 3, 4);
  {
    TargetBinding binding(target);
    GLint viewport[4] = {};
    glGetIntegerv(GL_VIEWPORT, viewport);
    EXPECT_EQ(viewport[2], size.x);
    EXPECT_EQ(viewport[3], size.y);
    glClearColor(1.0f, 0.0f, 0.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    // GL row 0 only becomes blue.
    glEnable(GL_SCISSOR_TEST);
    glScissor(0, 0, size.x, 1);
    glClearColor(0.0f, 0.0f, 1.0f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glDisable(GL_SCISSOR_TEST);
  }
  GLint bound = -1, viewport[4] = {};
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &bound);
  glGetIntegerv(GL_VIEWPORT, viewport);
  EXPECT_EQ(bound, 0);
  EXPECT_EQ(viewport[0], 1);
  EXPECT_EQ(viewport[3], 4);

  const Image stored = target.readRgba(false);
  ASSERT_EQ(stored.width, size.x);
  ASSERT_EQ(stored.height, size.y);
  ASSERT_EQ(stored.channels, 4);
  EXPECT_EQ(stored.at(0, 0)[2], 255);  // row 0 = GL row 0: blue
  EXPECT_EQ(stored.at(0, 1)[0], 255);
  const Image flipped = target.readRgba(true);
  EXPECT_EQ(flipped.at(5, size.y - 1)[2], 255);
  EXPECT_EQ(flipped.at(5, 0)[0], 255);
}

}  // namespace
}  // namespace fish::gl::test
