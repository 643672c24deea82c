#pragma once
// One small interface for an OpenGL 4.5 core context, with two implementations: an EGL surfaceless context
// (EGL_PLATFORM_SURFACELESS_MESA; headless tests and CLI rendering; no X display needed) and a GLFW window
// (the desktop editor). Both throw fish::Error(Software) with the reason when a context cannot be made.
#include <memory>
#include <string>

#include <glm/vec2.hpp>

struct GLFWwindow;

namespace fish::gl {

class Context {
 public:
  virtual ~Context() = default;
  virtual void makeCurrent() = 0;
  // Size of the default framebuffer in pixels; (0, 0) for a surfaceless context (render into a Framebuffer).
  virtual glm::ivec2 framebufferSize() const = 0;
  virtual void swapBuffers() = 0;
  virtual std::string description() const = 0;  // GL_RENDERER / GL_VERSION, for logs and the README
};

// EGL surfaceless context, current on the calling thread when returned. The first call sets EGL_LOG_LEVEL=fatal
// unless the variable is set, so libEGL's own warning lines do not break a command's one-line error.
std::unique_ptr<Context> createHeadlessContext();

// For a process that only draws tiny frames (the silhouette fit: ~80 triangles into 341x213): asks Mesa's llvmpipe
// to rasterize in the calling thread (LP_NUM_THREADS=0) unless the variable is already set. Measured with fit_bench
// on the quiet 2-vCPU machine: 0.10 ms per E instead of 0.27-0.32 ms with one or two rasterizer threads, whose
// hand-off (waking a thread on an idle vCPU) costs more than such a frame. A GPU driver ignores the variable. Call
// before the first context, while the process has one thread (setenv); it does not change an existing context.
// Every one-shot headless command uses it (`fishmodel render` and `fit`): llvmpipe's rasterizer threads are
// made with the context, and when the process may not create threads (RLIMIT_NPROC) llvmpipe waits forever for
// them; with LP_NUM_THREADS=0 it makes none. A value the user set is kept unless that many threads cannot be
// started right now (tried first), in which case it becomes 0 as well.
void preferSingleThreadedRasterizer();

// Desktop window with an OpenGL 4.5 core context, current when returned; vsync on.
class GlfwWindow final : public Context {
 public:
  GlfwWindow(int width, int height, const std::string& title);
  ~GlfwWindow() override;
  GlfwWindow(const GlfwWindow&) = delete;
  GlfwWindow& operator=(const GlfwWindow&) = delete;

  void makeCurrent() override;
  glm::ivec2 framebufferSize() const override;
  void swapBuffers() override;
  std::string description() const override;

  GLFWwindow* handle() const { return m_window; }
  bool shouldClose() const;
  void setShouldClose(bool v);
  void setTitle(const std::string& title);

 private:
  GLFWwindow* m_window = nullptr;
};

// True when a display is reachable for GLFW (DISPLAY or WAYLAND_DISPLAY set and glfwInit succeeds).
bool displayAvailable();

}  // namespace fish::gl
