#include <cstdlib>
#include <optional>
#include <string>

#include "gl/workarounds.h"
#include "gl_test_context.h"

namespace fish::gl::test {
namespace {

// Sets or unsets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : m_name(name) {
    if (const char* old = std::getenv(name)) m_old = old;
    if (value)
      setenv(name, value, 1);
    else
      unsetenv(name);
  }
  ~ScopedEnv() {
    if (m_old)
      setenv(m_name, m_old->c_str(), 1);
    else
      unsetenv(m_name);
  }

 private:
  const char* m_name;
  std::optional<std::string> m_old;
};

using HeadlessContext = GlTest;

TEST_F(HeadlessContext, IsOpenGl45CoreProfile) {
  GLint major = 0, minor = 0, profile = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_GE(major * 10 + minor, 45) << context().description();
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT) << "profile mask " << profile;
  EXPECT_FALSE(profile & GL_CONTEXT_COMPATIBILITY_PROFILE_BIT);
}

TEST_F(HeadlessContext, DescriptionNamesRendererAndVersion) {
  const std::string d = context().description();
  EXPECT_NE(d.find(reinterpret_cast<const char*>(glGetString(GL_RENDERER))), std::string::npos) << d;
  EXPECT_NE(d.find(reinterpret_cast<const char*>(glGetString(GL_VERSION))), std::string::npos) << d;
}

TEST_F(HeadlessContext, HasNoDefaultFramebuffer) {
  EXPECT_EQ(context().framebufferSize(), glm::ivec2(0, 0));
  context().swapBuffers();  // a no-op, must not fail
}

// EGL hands every surfaceless context the same EGLDisplay; destroying one context must not terminate the
// display under the other (egl_context.cpp counts the users).
TEST_F(HeadlessContext, SecondContextComesAndGoesWithoutBreakingTheFirst) {
  {
    auto second = createHeadlessContext();
    GLint major = 0;
    glGetIntegerv(GL_MAJOR_VERSION, &major);
    EXPECT_GE(major, 4);
    Buffer b = Buffer::create();  // made and deleted in the second context
    EXPECT_NE(b.id(), 0u);
  }
  context().makeCurrent();
  Buffer b = Buffer::create();
  EXPECT_TRUE(glIsBuffer(b.id()));
}

TEST(HeadlessContextWithoutDisplay, WorksWithDisplayVariablesUnset) {
  ScopedEnv noX("DISPLAY", nullptr);
  ScopedEnv noWayland("WAYLAND_DISPLAY", nullptr);
  std::unique_ptr<Context> c;
  ASSERT_NO_THROW(c = createHeadlessContext());
  GLint major = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  EXPECT_GE(major, 4);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
  EXPECT_FALSE(displayAvailable());
}

TEST(Workarounds, OnUnlessListedByExactName) {
  {
    ScopedEnv none("FISHMODEL_GL_DISABLE_WORKAROUNDS", nullptr);
    EXPECT_TRUE(workaroundEnabled("mesa-egl-terminate-leaks"));
  }
  {
    ScopedEnv listed("FISHMODEL_GL_DISABLE_WORKAROUNDS", "something-else,mesa-egl-terminate-leaks");
    EXPECT_FALSE(workaroundEnabled("mesa-egl-terminate-leaks"));
  }
  {
    ScopedEnv prefix("FISHMODEL_GL_DISABLE_WORKAROUNDS", "mesa-egl,mesa-egl-terminate-leaks-not");
    EXPECT_TRUE(workaroundEnabled("mesa-egl-terminate-leaks"));
  }
}

bool displayVariableSet() {
  for (const char* name : {"DISPLAY", "WAYLAND_DISPLAY"})
    if (const char* v = std::getenv(name); v != nullptr && *v != '\0') return true;
  return false;
}

TEST(GlfwWindowTest, ThrowsWithoutADisplay) {
  if (displayVariableSet()) GTEST_SKIP() << "a display is set; covered by OpensA45CoreWindow";
  EXPECT_FALSE(displayAvailable());
  try {
    GlfwWindow window(64, 48, "test");
    FAIL() << "expected fish::Error";
  } catch (const fish::Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Software);
    EXPECT_NE(std::string(e.what()).find("display"), std::string::npos) << e.what();
  }
}

// A display variable naming no server: glfwInit fails, and the window's error carries GLFW's own reason.
TEST(GlfwWindowTest, UnreachableDisplayThrowsGlfwsReason) {
  ScopedEnv badX("DISPLAY", ":987");
  ScopedEnv noWayland("WAYLAND_DISPLAY", nullptr);
  EXPECT_FALSE(displayAvailable());
  try {
    GlfwWindow window(64, 48, "test");
    FAIL() << "expected fish::Error";
  } catch (const fish::Error& e) {
    EXPECT_EQ(e.code(), ExitCode::Software);
    EXPECT_NE(std::string(e.what()).find("GLFW error"), std::string::npos) << e.what();
  }
}

// Runs only where a display exists (a desktop, or `xvfb-run ctest -L gl`).
TEST(GlfwWindowTest, OpensA45CoreWindow) {
  if (!displayAvailable()) GTEST_SKIP() << "no display";
  GlfwWindow window(64, 48, "fishmodel gl test");
  GLint major = 0, minor = 0, profile = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  glGetIntegerv(GL_MINOR_VERSION, &minor);
  glGetIntegerv(GL_CONTEXT_PROFILE_MASK, &profile);
  EXPECT_GE(major * 10 + minor, 45) << window.description();
  EXPECT_TRUE(profile & GL_CONTEXT_CORE_PROFILE_BIT);
  const glm::ivec2 size = window.framebufferSize();
  EXPECT_GT(size.x, 0);
  EXPECT_GT(size.y, 0);
  EXPECT_FALSE(window.shouldClose());
  window.setShouldClose(true);
  EXPECT_TRUE(window.shouldClose());
  window.setTitle("renamed");
  glClearColor(0.2f, 0.4f, 0.8f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  window.swapBuffers();
  EXPECT_NE(window.description().find("GLFW"), std::string::npos);
  EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
}

}  // namespace
}  // namespace fish::gl::test
