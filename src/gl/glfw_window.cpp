// Desktop window with an OpenGL 4.5 core context (GLFW 3.3).
// GLFW_INCLUDE_NONE: glfw3.h would otherwise include the legacy <GL/gl.h>, which clashes with glcorearb.h.
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include <cstdlib>
#include <mutex>
#include <string>

#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"

namespace fish::gl {

namespace {

// GLFW reports errors through a process-wide callback, not return values: keep the last message so a failure can
// be thrown with its reason. GLFW itself is process-wide too (glfwTerminate destroys every window), so the
// windows are counted and GLFW is terminated with the last one.
std::mutex g_glfwMutex;
std::string g_lastGlfwError;
int g_windowCount = 0;

void storeGlfwError(int code, const char* description) {
  std::lock_guard lock(g_glfwMutex);
  g_lastGlfwError = "GLFW error " + std::to_string(code) + ": " + (description ? description : "(no description)");
}

std::string takeGlfwError() {
  std::lock_guard lock(g_glfwMutex);
  std::string e = g_lastGlfwError.empty() ? std::string("no GLFW error reported") : g_lastGlfwError;
  g_lastGlfwError.clear();
  return e;
}

bool displayVariableSet() {
  const char* x11 = std::getenv("DISPLAY");
  const char* wayland = std::getenv("WAYLAND_DISPLAY");
  return (x11 != nullptr && *x11 != '\0') || (wayland != nullptr && *wayland != '\0');
}

bool initGlfw() {
  glfwSetErrorCallback(storeGlfwError);
  return glfwInit() == GLFW_TRUE;
}

}  // namespace

bool displayAvailable() {
  if (!displayVariableSet()) return false;
  // glfwInit is cheap to repeat while initialised; when no window holds GLFW, undo the probe so that nothing is
  // left connected to the display.
  if (!initGlfw()) return false;
  std::lock_guard lock(g_glfwMutex);
  if (g_windowCount == 0) glfwTerminate();
  return true;
}

GlfwWindow::GlfwWindow(int width, int height, const std::string& title) {
  if (!displayVariableSet())
    throw Error(ExitCode::Software, "GLFW: no display (neither DISPLAY nor WAYLAND_DISPLAY is set)");
  if (!initGlfw()) throw Error(ExitCode::Software, "GLFW: glfwInit failed: " + takeGlfwError());
  {
    std::lock_guard lock(g_glfwMutex);
    ++g_windowCount;
  }
  glfwDefaultWindowHints();
  glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  m_window = glfwCreateWindow(width, height, title.c_str(), nullptr, nullptr);
  if (m_window == nullptr) {
    const std::string reason = takeGlfwError();
    std::lock_guard lock(g_glfwMutex);
    if (--g_windowCount == 0) glfwTerminate();
    throw Error(ExitCode::Software, "GLFW: cannot create a " + std::to_string(width) + "x" + std::to_string(height) +
                                        " window with an OpenGL 4.5 core context: " + reason);
  }
  glfwMakeContextCurrent(m_window);
  glfwSwapInterval(1);  // vsync: the editor redraws at the display rate, not as fast as it can
}

GlfwWindow::~GlfwWindow() {
  glfwDestroyWindow(m_window);
  std::lock_guard lock(g_glfwMutex);
  if (--g_windowCount == 0) glfwTerminate();
}

void GlfwWindow::makeCurrent() { glfwMakeContextCurrent(m_window); }

glm::ivec2 GlfwWindow::framebufferSize() const {
  glm::ivec2 size{0, 0};
  glfwGetFramebufferSize(m_window, &size.x, &size.y);
  return size;
}

void GlfwWindow::swapBuffers() { glfwSwapBuffers(m_window); }

std::string GlfwWindow::description() const {
  // Queried from the window's own context, so the caller's current context is switched back afterwards.
  GLFWwindow* previous = glfwGetCurrentContext();
  glfwMakeContextCurrent(m_window);
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  std::string d = std::string(renderer ? renderer : "?") + " / " + (version ? version : "?") + " (GLFW window)";
  if (previous != m_window) glfwMakeContextCurrent(previous);
  return d;
}

bool GlfwWindow::shouldClose() const { return glfwWindowShouldClose(m_window) == GLFW_TRUE; }
void GlfwWindow::setShouldClose(bool v) { glfwSetWindowShouldClose(m_window, v ? GLFW_TRUE : GLFW_FALSE); }
void GlfwWindow::setTitle(const std::string& title) { glfwSetWindowTitle(m_window, title.c_str()); }

}  // namespace fish::gl
