// Headless OpenGL 4.5 core context through EGL without any surface (EGL_KHR_surfaceless_context): render into
// Framebuffer objects only. Needs no X or Wayland display, so tests and the CLI run under `env -u DISPLAY`.
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cstdlib>
#include <latch>
#include <mutex>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/workarounds.h"

namespace fish::gl {

namespace {

[[noreturn]] void fail(const std::string& message) { throw Error(ExitCode::Software, "EGL: " + message); }

std::string eglErrorName(EGLint e) {
  switch (e) {
    case EGL_SUCCESS: return "EGL_SUCCESS";
    case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
    case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
    case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
    case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
    case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
    case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
    case EGL_BAD_CURRENT_SURFACE: return "EGL_BAD_CURRENT_SURFACE";
    case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
    case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
    case EGL_BAD_NATIVE_PIXMAP: return "EGL_BAD_NATIVE_PIXMAP";
    case EGL_BAD_NATIVE_WINDOW: return "EGL_BAD_NATIVE_WINDOW";
    case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
    case EGL_BAD_SURFACE: return "EGL_BAD_SURFACE";
    case EGL_CONTEXT_LOST: return "EGL_CONTEXT_LOST";
    default: return "EGL error " + std::to_string(e);
  }
}

[[noreturn]] void failEgl(const std::string& what) { fail(what + " failed (" + eglErrorName(eglGetError()) + ")"); }

bool hasExtension(const char* list, std::string_view name) {
  if (list == nullptr) return false;
  std::string_view all(list);
  for (std::size_t pos = 0; pos < all.size();) {
    std::size_t end = all.find(' ', pos);
    if (end == std::string_view::npos) end = all.size();
    if (all.substr(pos, end - pos) == name) return true;
    pos = end + 1;
  }
  return false;
}

// EGL hands out one EGLDisplay per (platform, native display), so every headless context shares it, and
// eglTerminate would destroy the other contexts too. Count the users and terminate with the last one (unless
// the workaround mesa-egl-terminate-leaks keeps the display for the life of the process).
std::mutex g_displayMutex;
int g_displayUsers = 0;

// Picks the display: Mesa's surfaceless platform when the client library offers it, otherwise the first EGL
// device (EGL_EXT_platform_device, e.g. NVIDIA's driver, which has no surfaceless platform).
EGLDisplay openDisplay() {
  const char* clientExtensions = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
  if (clientExtensions == nullptr)
    fail("no client extensions (EGL_EXT_client_extensions missing; EGL older than 1.5?)");
  if (!hasExtension(clientExtensions, "EGL_EXT_platform_base"))
    fail("EGL_EXT_platform_base missing; client extensions: " + std::string(clientExtensions));
  auto getPlatformDisplay =
      reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (getPlatformDisplay == nullptr) fail("eglGetPlatformDisplayEXT is not available");

  if (hasExtension(clientExtensions, "EGL_MESA_platform_surfaceless")) {
    EGLDisplay display = getPlatformDisplay(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) failEgl("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)");
    return display;
  }
  if (hasExtension(clientExtensions, "EGL_EXT_platform_device")) {
    auto queryDevices = reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
    EGLDeviceEXT device = EGL_NO_DEVICE_EXT;
    EGLint count = 0;
    if (queryDevices == nullptr || !queryDevices(1, &device, &count) || count < 1)
      fail("EGL_MESA_platform_surfaceless is missing and no EGL device was found");
    EGLDisplay display = getPlatformDisplay(EGL_PLATFORM_DEVICE_EXT, device, nullptr);
    if (display == EGL_NO_DISPLAY) failEgl("eglGetPlatformDisplayEXT(EGL_PLATFORM_DEVICE_EXT)");
    return display;
  }
  fail("neither EGL_MESA_platform_surfaceless nor EGL_EXT_platform_device is offered; client extensions: " +
       std::string(clientExtensions));
}

class EglContext final : public Context {
 public:
  EglContext() {
    std::lock_guard lock(g_displayMutex);
    m_display = openDisplay();
    EGLint major = 0, minor = 0;
    if (!eglInitialize(m_display, &major, &minor)) failEgl("eglInitialize");
    ++g_displayUsers;
    try {
      init();
    } catch (...) {
      releaseLocked();
      throw;
    }
  }

  ~EglContext() override {
    std::lock_guard lock(g_displayMutex);
    releaseLocked();
  }

  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  void makeCurrent() override {
    if (!eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, m_context)) failEgl("eglMakeCurrent");
  }
  glm::ivec2 framebufferSize() const override { return {0, 0}; }
  void swapBuffers() override {}  // nothing to present: there is no surface
  std::string description() const override { return m_description; }

 private:
  void init() {
    const char* displayExtensions = eglQueryString(m_display, EGL_EXTENSIONS);
    if (!hasExtension(displayExtensions, "EGL_KHR_surfaceless_context"))
      fail("EGL_KHR_surfaceless_context missing; display extensions: " +
           std::string(displayExtensions ? displayExtensions : "(none)"));
    if (!eglBindAPI(EGL_OPENGL_API)) failEgl("eglBindAPI(EGL_OPENGL_API)");

    // EGL_SURFACE_TYPE 0 matches every config; the default (EGL_WINDOW_BIT) would rule out configs that back no
    // window, and the context never gets a surface anyway. No colour bits are asked for: all rendering goes to
    // framebuffer objects, whose formats the config does not constrain.
    const EGLint configAttributes[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_SURFACE_TYPE, 0, EGL_NONE};
    EGLConfig config = nullptr;
    EGLint count = 0;
    if (!eglChooseConfig(m_display, configAttributes, &config, 1, &count)) failEgl("eglChooseConfig");
    if (count < 1) fail("no EGL config renders desktop OpenGL (EGL_OPENGL_BIT)");

    // clang-format off
    const EGLint contextAttributes[] = {
        EGL_CONTEXT_MAJOR_VERSION, 4,
        EGL_CONTEXT_MINOR_VERSION, 5,
        EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
        EGL_NONE};
    // clang-format on
    m_context = eglCreateContext(m_display, config, EGL_NO_CONTEXT, contextAttributes);
    if (m_context == EGL_NO_CONTEXT) failEgl("eglCreateContext(OpenGL 4.5 core)");
    makeCurrent();

    const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
    m_description = std::string(renderer ? renderer : "?") + " / " + (version ? version : "?") + " (EGL surfaceless)";
  }

  // Caller holds g_displayMutex.
  void releaseLocked() {
    if (m_context != EGL_NO_CONTEXT) {
      if (eglGetCurrentContext() == m_context)
        eglMakeCurrent(m_display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(m_display, m_context);
      m_context = EGL_NO_CONTEXT;
    }
    if (--g_displayUsers == 0 && !workaroundEnabled("mesa-egl-terminate-leaks")) {
      eglTerminate(m_display);
      eglReleaseThread();
    }
  }

  EGLDisplay m_display = EGL_NO_DISPLAY;
  EGLContext m_context = EGL_NO_CONTEXT;
  std::string m_description;
};

}  // namespace

std::unique_ptr<Context> createHeadlessContext() {
  // Mesa's libEGL prints "libEGL warning: ..." lines itself when a driver fails to load (under a memory limit,
  // say) even when a context is still made, or before our own one-line error: only fatal messages unless the
  // user asked for more. Set before the first EGL call (libEGL reads it once); an existing value wins.
  static std::once_flag quiet;
  std::call_once(quiet, [] { ::setenv("EGL_LOG_LEVEL", "fatal", /*overwrite=*/0); });
  return std::make_unique<EglContext>();
}

namespace {

// Whether this process can have `n` more threads running at once now (RLIMIT_NPROC counts each thread): all of
// them are started, wait until the last one is, and end.
bool canRunThreads(int n) {
  std::latch started(n + 1);
  std::vector<std::thread> threads;
  bool ok = true;
  try {
    for (int i = 0; i < n; ++i) threads.emplace_back([&started] { started.arrive_and_wait(); });
  } catch (const std::system_error&) {
    ok = false;
  }
  started.count_down(n + 1 - static_cast<std::ptrdiff_t>(threads.size()));  // releases the ones that started
  for (std::thread& t : threads) t.join();
  return ok;
}

}  // namespace

void preferSingleThreadedRasterizer() {
  const char* set = std::getenv("LP_NUM_THREADS");
  if (set == nullptr) {
    ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
    return;
  }
  // The user's choice stands unless its threads cannot be made: llvmpipe would wait for them forever.
  const int n = std::clamp(std::atoi(set), 0, 64);
  if (n > 0 && !canRunThreads(n)) ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/1);
}

}  // namespace fish::gl
