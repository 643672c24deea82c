#include "editor/editor_main.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <system_error>
#include <thread>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "editor/editor_app.h"
#include "geom/error.h"
#include "gl/context.h"
#include "io/atomic_file.h"
#include "io/autosave.h"
#include "io/settings_file.h"
#include "io/file_util.h"
#include "io/project_file.h"

namespace fish::editor {

namespace fs = std::filesystem;

namespace {

constexpr double kHotSeconds = 1.0;          // keep redrawing this long after the last input
constexpr double kIdleWaitSeconds = 0.25;    // then wake at least this often (status, job completion)
constexpr double kMinFrameSeconds = 1.0 / 60.0;  // frame cap: vsync is not honoured everywhere (Xvfb)

std::optional<long> envLong(const char* name) {
  const char* v = std::getenv(name);
  if (v == nullptr || *v == '\0') return std::nullopt;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || n < 0) return std::nullopt;
  return n;
}

const char* envPath(const char* name) {
  const char* v = std::getenv(name);
  return (v != nullptr && *v != '\0') ? v : nullptr;
}

std::string automationState(const EditorApp& app) {
  const Project& p = app.document().project();
  std::size_t strokes = 0, segmented = 0;
  for (const PartState& s : p.parts) {
    strokes += s.strokes.size();
    segmented += s.segmented() ? 1 : 0;
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "{\"canvas\":[%.1f,%.1f,%.1f,%.1f],\"zoom\":%.6f,\"offset\":[%.3f,%.3f],\"photo\":[%d,%d],"
                "\"strokes\":%zu,\"segmented\":%zu,\"busy\":%s,\"dialog\":\"%s\",\"stage\":\"%s\","
                "\"model\":%s}\n",
                app.canvasMin().x, app.canvasMin().y, app.canvasSize().x, app.canvasSize().y, app.view().zoom,
                app.view().offset.x, app.view().offset.y, p.photo.width, p.photo.height, strokes, segmented,
                app.busy() ? "true" : "false", app.openDialogTitle(),
                app.stage() == Stage::Model   ? "model"
                : app.stage() == Stage::Blend ? "blend"
                                              : "segmentation", app.document().hasModel() ? "true" : "false");
  return buf;
}

// The user's settings file and autosave folder (XDG). FISHMODEL_AUTOSAVE_SECONDS overrides the settings' interval
// (tests: a crash test need not wait a minute). A missing HOME turns both off with a status-bar message.
std::unique_ptr<Persistence> makeUserPersistence() {
  fs::path settings, state;
  std::string problem;
  try {
    settings = io::defaultSettingsPath();
  } catch (const std::exception& e) {
    problem = e.what();
  }
  try {
    state = io::AutosaveStore::defaultFolder();
  } catch (const std::exception& e) {
    problem = e.what();
  }
  std::optional<std::chrono::seconds> interval;
  if (const std::optional<long> s = envLong("FISHMODEL_AUTOSAVE_SECONDS")) interval = std::chrono::seconds(*s);
  return std::make_unique<Persistence>(state, settings, interval, problem);
}

}  // namespace

int runEditor(const std::optional<fs::path>& input) {
  if (input) {
    std::error_code ec;
    if (!fs::exists(*input, ec)) {
      std::fprintf(stderr, "fishmodel: %s: no such file\n", io::displayPath(*input).c_str());
      return static_cast<int>(ExitCode::NoInput);
    }
  }
  const std::optional<long> exitAfterFrames = envLong("FISHMODEL_EXIT_AFTER_FRAMES");
  const char* saveOnExit = envPath("FISHMODEL_TEST_SAVE_ON_EXIT");
  const char* statePath = envPath("FISHMODEL_TEST_STATE");

  try {
    gl::GlfwWindow window(1280, 800, "fishmodel");
    EditorApp app(Document{}, window.handle());
    if (saveOnExit != nullptr) app.setConfirmQuit(false);
    app.enablePersistence(makeUserPersistence());
    if (input) app.openFile(*input);  // a failure shows in the status bar; the editor still opens

    std::string title, lastState;
    double last = glfwGetTime();
    double lastInput = last;
    while (true) {
      const bool hot = app.busy() || glfwGetTime() - lastInput < kHotSeconds;
      if (hot)
        glfwPollEvents();
      else
        glfwWaitEventsTimeout(kIdleWaitSeconds);
      if (window.shouldClose()) {  // the window's close button: same as File > Quit
        window.setShouldClose(false);
        app.requestQuit();
      }
      const double now = glfwGetTime();
      app.frame(window.framebufferSize(), static_cast<float>(now - last));
      last = now;
      window.swapBuffers();
      if (app.sawInput()) lastInput = now;

      if (std::string t = app.windowTitle(); t != title) {
        window.setTitle(t);
        title = std::move(t);
      }
      if (statePath != nullptr) {
        if (std::string s = automationState(app); s != lastState) {
          io::writeFileAtomic(statePath, s);
          lastState = std::move(s);
        }
      }
      if (app.quitConfirmed()) {
        app.cleanExit();  // the autosave goes, the settings are written
        break;
      }
      if (exitAfterFrames && app.frameCount() >= static_cast<std::uint64_t>(*exitAfterFrames)) break;
      if (hot) {
        const double spare = kMinFrameSeconds - (glfwGetTime() - now);
        if (spare > 0.0) std::this_thread::sleep_for(std::chrono::duration<double>(spare));
      }
    }
    if (saveOnExit != nullptr) io::saveProject(app.document().project(), saveOnExit);
  } catch (const Error& e) {
    std::fprintf(stderr, "fishmodel: %s\n", e.what());
    return e.exitStatus();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fishmodel: %s\n", e.what());
    return static_cast<int>(ExitCode::Software);
  }
  return 0;
}

}  // namespace fish::editor
