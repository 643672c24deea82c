// Crash recovery through the editor shell: a child process autosaves a document (AutosaveController, as the editor
// does every frame) and is SIGKILLed; the next EditorApp with persistence on the same folders shows the "Recover
// unsaved work" modal and Recover brings the work back as one undoable step. A child that is still running is not
// mistaken for a crash. Settings (brush radius) round-trip through a clean exit. Headless (EGL), one GL context per
// test created after the fork.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "editor/autosave_controller.h"
#include "editor/editor_app.h"
#include "editor/persistence.h"
#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/render_target.h"
#include "io/settings_file.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kPhoto = fs::path(FISH_SOURCE_DIR) / "data" / "sample" / "photo.png";

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("fish_recovery_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

// A child that opens the sample photo, paints `strokes` strokes, autosaves once into `state`, writes `ready` and
// then waits to be killed (or exits by itself after 60 s). Returns its pid.
pid_t autosavingChild(const fs::path& state, const fs::path& ready, int strokes) {
  const pid_t pid = ::fork();
  if (pid != 0) return pid;
  int code = 0;
  try {
    io::AutosaveStore store(state);
    const auto t0 = AutosaveController::Clock::now();
    AutosaveController autosave(store, 1s, t0, AutosaveController::Writes::Inline);
    Document doc;
    doc.openPhotoFile(kPhoto);
    for (int i = 0; i < strokes; ++i)
      doc.addStroke(Part::Body, Stroke{StrokeKind::Foreground, 5.0f, {{100.0f + 10 * i, 120.0f}, {300.0f, 125.0f}}});
    autosave.tick(doc, t0 + 2s);
    code = autosave.saveCount() == 1 ? 0 : 3;
    std::ofstream(ready.string() + ".tmp") << code;
    fs::rename(ready.string() + ".tmp", ready);  // whole when the parent sees it
    for (int i = 0; i < 600; ++i) std::this_thread::sleep_for(100ms);
  } catch (...) {
    code = 4;
  }
  ::_exit(code);
}

// True when the child's `ready` file appeared within the timeout and says its autosave worked ("0").
bool waitForFile(const fs::path& p, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(p)) {
      std::ifstream in(p);
      std::string code;
      in >> code;
      return code == "0";
    }
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

void killChild(pid_t pid) {
  ::kill(pid, SIGKILL);
  int st = 0;
  ::waitpid(pid, &st, 0);
}

class EditorRecovery : public ::testing::Test {
 protected:
  // After any fork: the GL context and the app.
  void startApp(const fs::path& state, const fs::path& settings) {
    try {
      m_context = gl::createHeadlessContext();
    } catch (const Error& e) {
      FAIL() << "no headless GL context: " << e.what();
    }
    m_context->makeCurrent();
    m_target = gl::RenderTarget::create({1280, 800}, GL_RGBA8, 0);
    app = std::make_unique<EditorApp>();
    app->enablePersistence(std::make_unique<Persistence>(state, settings, 60s));
  }
  void TearDown() override {
    app.reset();
    m_target = gl::RenderTarget();
    m_context.reset();
  }
  void frame(int n = 1) {
    for (int i = 0; i < n; ++i) {
      m_target.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
      app->frame({1280, 800}, 1.0f / 60.0f);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    }
  }
  std::unique_ptr<gl::Context> m_context;
  gl::RenderTarget m_target;
  std::unique_ptr<EditorApp> app;
};

TEST_F(EditorRecovery, AfterSigkillTheNextStartOffersTheWorkAndRecoverBringsItBack) {
  const fs::path dir = scratch("crash"), state = dir / "state", settings = dir / "settings.json";
  const pid_t child = autosavingChild(state, dir / "ready", 3);
  ASSERT_TRUE(waitForFile(dir / "ready", 60s)) << "the child did not autosave";
  killChild(child);  // a crash: no clean exit, the lock goes with the process

  startApp(state, settings);
  frame(2);
  EXPECT_STREQ(app->openDialogTitle(), "Recover unsaved work");
  ASSERT_EQ(app->persistence()->autosave()->recoveryOffered().size(), 1u);
  EXPECT_FALSE(app->document().hasPhoto());

  ASSERT_TRUE(app->recoverAutosave(0)) << app->message();
  frame(2);
  EXPECT_STREQ(app->openDialogTitle(), "");
  EXPECT_EQ(app->document().project().photo.width, 566);
  EXPECT_EQ(app->document().project().part(Part::Body).strokes.size(), 3u);
  EXPECT_TRUE(app->document().modified()) << "recovered work is unsaved work";
  // One undo step: undo gives back the empty start document, redo the recovered work.
  ASSERT_TRUE(app->undo());
  EXPECT_FALSE(app->document().hasPhoto());
  ASSERT_TRUE(app->redo());
  EXPECT_EQ(app->document().project().part(Part::Body).strokes.size(), 3u);

  // A manual save removes the autosave: a later start offers nothing.
  ASSERT_TRUE(app->saveProject(dir / "recovered.fishproj")) << app->message();
  app->cleanExit();
  app.reset();
  io::AutosaveStore store(state);
  EXPECT_TRUE(store.recoverable().empty());
}

TEST_F(EditorRecovery, ARunningSecondInstanceIsNotMistakenForACrash) {
  const fs::path dir = scratch("alive"), state = dir / "state", settings = dir / "settings.json";
  const pid_t child = autosavingChild(state, dir / "ready", 1);
  ASSERT_TRUE(waitForFile(dir / "ready", 60s)) << "the child did not autosave";
  startApp(state, settings);  // while the child runs and holds its session
  frame(2);
  EXPECT_STREQ(app->openDialogTitle(), "");
  EXPECT_TRUE(app->persistence()->autosave()->recoveryOffered().empty());
  app.reset();
  // Once it is gone (killed), its work is offered.
  killChild(child);
  io::AutosaveStore store(state);
  EXPECT_EQ(store.recoverable().size(), 1u);
}

TEST_F(EditorRecovery, DiscardAndLaterAndSettingsRoundTrip) {
  const fs::path dir = scratch("discard"), state = dir / "state", settings = dir / "settings.json";
  for (int i = 0; i < 2; ++i) {
    const pid_t child = autosavingChild(state, dir / ("ready" + std::to_string(i)), 1 + i);
    ASSERT_TRUE(waitForFile(dir / ("ready" + std::to_string(i)), 60s));
    killChild(child);
  }
  io::Settings s;
  s.brushRadius = 17.5f;
  io::saveSettings(s, settings);

  startApp(state, settings);
  frame();
  EXPECT_FLOAT_EQ(app->document().settings.brushRadius, 17.5f);  // the settings file applies
  ASSERT_EQ(app->persistence()->autosave()->recoveryOffered().size(), 2u);
  ASSERT_TRUE(app->discardAutosave(0)) << app->message();  // gone for good
  EXPECT_EQ(app->persistence()->autosave()->recoveryOffered().size(), 1u);
  app->dismissRecovery();  // "Later": stays on disk
  frame();
  EXPECT_STREQ(app->openDialogTitle(), "");
  app->document().settings.brushRadius = 9.0f;
  app->cleanExit();
  app.reset();
  EXPECT_EQ(io::AutosaveStore(state).recoverable().size(), 1u);
  EXPECT_FLOAT_EQ(io::loadSettings(settings).settings.brushRadius, 9.0f);  // written at the clean exit
}

}  // namespace
}  // namespace fish::editor
