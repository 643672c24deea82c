// Window test: the real `fishmodel` binary in a GLFW window under Xvfb, driven with xdotool and checked with
// screenshots taken by system tools (ImageMagick's `import`, or `xwd | convert`).
//  1. `fishmodel edit data/sample/photo.png` opens; the canvas region of a screenshot matches the photo (pixel
//     correlation at the photo->window mapping the editor reports through FISHMODEL_TEST_STATE);
//  2. an xdotool drag on the canvas adds a stroke: red pixels appear along the drag, and the project the editor
//     writes on Ctrl+Q (FISHMODEL_TEST_SAVE_ON_EXIT) holds one foreground stroke along the dragged photo points.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <glm/geometric.hpp>
#include <glm/vec2.hpp>

#include "geom/error.h"
#include "geom/project.h"
#include "io/project_file.h"
#include "seg/image_io.h"

extern char** environ;

namespace fish {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kSample = fs::path(FISH_SOURCE_DIR) / "data" / "sample";

bool haveTool(const std::string& name) {
  return std::system(("command -v " + name + " >/dev/null 2>&1").c_str()) == 0;
}

// Runs a shell command; returns its stdout (trimmed) and exit status.
std::pair<std::string, int> shell(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return {"", -1};
  char buf[4096];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' ')) out.pop_back();
  return {out, WIFEXITED(rc) ? WEXITSTATUS(rc) : -1};
}

// A child process started with posix_spawnp; killed (SIGTERM, then SIGKILL) when still running at destruction.
class Child {
 public:
  Child() = default;
  // Output (stdout and stderr) goes to `log` when given.
  Child(const std::vector<std::string>& argv, const std::vector<std::string>& extraEnv, const fs::path& log) {
    std::vector<std::string> env;
    for (char** e = environ; *e; ++e) {
      const std::string kv = *e;
      bool overridden = false;
      for (const std::string& x : extraEnv)
        if (kv.substr(0, kv.find('=') + 1) == x.substr(0, x.find('=') + 1)) overridden = true;
      if (!overridden) env.push_back(kv);
    }
    env.insert(env.end(), extraEnv.begin(), extraEnv.end());
    std::vector<char*> av, ev;
    for (const std::string& a : argv) av.push_back(const_cast<char*>(a.c_str()));
    av.push_back(nullptr);
    for (const std::string& e : env) ev.push_back(const_cast<char*>(e.c_str()));
    ev.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    if (!log.empty()) {
      posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    }
    if (posix_spawnp(&m_pid, av[0], &fa, nullptr, av.data(), ev.data()) != 0) m_pid = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  Child(Child&& o) noexcept : m_pid(std::exchange(o.m_pid, -1)) {}
  Child& operator=(Child&& o) noexcept {
    std::swap(m_pid, o.m_pid);
    return *this;
  }
  ~Child() {
    if (m_pid <= 0) return;
    ::kill(m_pid, SIGTERM);
    if (!wait(5s)) {
      ::kill(m_pid, SIGKILL);
      wait(5s);
    }
  }
  bool started() const { return m_pid > 0; }
  void kill(int signal) {
    if (m_pid <= 0) return;
    ::kill(m_pid, signal);
    wait(10s);
  }
  // Waits up to `timeout` for the child to exit; true when it did (status()).
  bool wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (m_pid > 0) {
      int st = 0;
      const pid_t r = waitpid(m_pid, &st, WNOHANG);
      if (r == m_pid) {
        m_status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
        m_pid = -1;
        return true;
      }
      if (std::chrono::steady_clock::now() > end) return false;
      std::this_thread::sleep_for(20ms);
    }
    return true;
  }
  int status() const { return m_status; }

 private:
  pid_t m_pid = -1;
  int m_status = -1;
};

// Xvfb on a display it picks itself (-displayfd), 1280x800x24.
struct Xvfb {
  Child process;
  std::string display;

  bool start(const fs::path& log) {
    int fds[2];
    if (pipe(fds) != 0) return false;
    process = Child({"Xvfb", "-displayfd", std::to_string(fds[1]), "-screen", "0", "1280x800x24", "-nolisten", "tcp"},
                    {}, log);
    close(fds[1]);
    if (!process.started()) {
      close(fds[0]);
      return false;
    }
    std::string number;
    char c;
    while (read(fds[0], &c, 1) == 1 && c != '\n') number += c;
    close(fds[0]);
    if (number.empty()) return false;
    display = ":" + number;
    return true;
  }
};

// Editor state written by fishmodel (FISHMODEL_TEST_STATE): see src/editor/editor_main.h.
struct EditorState {
  glm::vec2 canvasMin{0}, canvasSize{0}, offset{0};
  float zoom = 0;
  int photoW = 0, photoH = 0, strokes = -1;
  bool modelStage = false, hasModel = false;
  std::string dialog;  // title of the open modal, "" when none
  glm::vec2 toWindow(glm::vec2 photo) const { return canvasMin + offset + photo * zoom; }
};

// The `count` numbers following "key": in `s` (brackets and commas skipped); empty when absent.
std::vector<float> numbersAfter(const std::string& s, const std::string& key, int count) {
  std::size_t i = s.find("\"" + key + "\":");
  if (i == std::string::npos) return {};
  i += key.size() + 3;
  std::vector<float> out;
  while (static_cast<int>(out.size()) < count && i < s.size()) {
    if (s[i] == '[' || s[i] == ',' || s[i] == ' ') {
      ++i;
      continue;
    }
    char* end = nullptr;
    const float v = std::strtof(s.c_str() + i, &end);
    if (end == s.c_str() + i) return {};
    out.push_back(v);
    i = static_cast<std::size_t>(end - s.c_str());
  }
  return static_cast<int>(out.size()) == count ? out : std::vector<float>{};
}

std::optional<EditorState> readState(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  const auto canvas = numbersAfter(s, "canvas", 4), zoom = numbersAfter(s, "zoom", 1),
             offset = numbersAfter(s, "offset", 2), photo = numbersAfter(s, "photo", 2),
             strokes = numbersAfter(s, "strokes", 1);
  if (canvas.empty() || zoom.empty() || offset.empty() || photo.empty() || strokes.empty()) return std::nullopt;
  EditorState st;
  st.canvasMin = {canvas[0], canvas[1]};
  st.canvasSize = {canvas[2], canvas[3]};
  st.zoom = zoom[0];
  st.offset = {offset[0], offset[1]};
  st.photoW = static_cast<int>(photo[0]);
  st.photoH = static_cast<int>(photo[1]);
  st.strokes = static_cast<int>(strokes[0]);
  st.modelStage = s.find("\"stage\":\"model\"") != std::string::npos;
  st.hasModel = s.find("\"model\":true") != std::string::npos;
  if (std::size_t i = s.find("\"dialog\":\""); i != std::string::npos) {
    i += 10;
    st.dialog = s.substr(i, s.find('"', i) - i);
  }
  return st;
}

template <class Pred>
std::optional<EditorState> waitState(const fs::path& p, Pred pred, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (auto s = readState(p); s && pred(*s)) return s;
    std::this_thread::sleep_for(50ms);
  }
  return std::nullopt;
}

// Screenshot of window `wid` with system tools, decoded to RGB.
Image screenshot(const std::string& display, const std::string& wid, const fs::path& png) {
  fs::remove(png);
  const std::string env = "DISPLAY=" + display + " ";
  std::string cmd;
  if (haveTool("import"))
    cmd = env + "import -window " + wid + " png:" + png.string() + " 2>&1";
  else
    cmd = env + "xwd -silent -id " + wid + " | convert xwd:- png:" + png.string() + " 2>&1";
  const auto [out, rc] = shell(cmd);
  if (rc != 0) throw Error(ExitCode::Software, "screenshot failed: " + out);
  Image img = seg::decodePng(seg::readFileBytes(png), png.string());
  if (img.channels == 4) {  // drop alpha
    Image rgb(img.width, img.height, 3);
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x)
        for (int c = 0; c < 3; ++c) rgb.at(x, y)[c] = img.at(x, y)[c];
    return rgb;
  }
  return img;
}

// Pearson correlation between photo pixels and the screenshot pixels they map to (all three channels).
double photoCorrelation(const Image& photo, const Image& shot, const EditorState& st, glm::vec2 shift = {0, 0}) {
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  long n = 0;
  for (int y = 3; y < photo.height; y += 5)
    for (int x = 3; x < photo.width; x += 5) {
      const glm::vec2 w = st.toWindow(glm::vec2(x + 0.5f, y + 0.5f) + shift);
      const int u = static_cast<int>(w.x), v = static_cast<int>(w.y);
      if (u < 0 || v < 0 || u >= shot.width || v >= shot.height) continue;
      for (int c = 0; c < 3; ++c) {
        const double a = photo.at(x, y)[c], b = shot.at(u, v)[c];
        sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b;
        ++n;
      }
    }
  if (n < 100) return 0.0;
  const double cov = sxy / n - (sx / n) * (sy / n);
  const double va = sxx / n - (sx / n) * (sx / n), vb = syy / n - (sy / n) * (sy / n);
  return (va > 0 && vb > 0) ? cov / std::sqrt(va * vb) : 0.0;
}

// A left-button drag with xdotool from photo point a to b (10 steps) in window `wid`; the shell's exit code.
int dragStroke(const std::string& display, const std::string& wid, const EditorState& st, glm::vec2 a, glm::vec2 b) {
  std::string drag = "DISPLAY=" + display + " xdotool";
  const glm::vec2 wa = st.toWindow(a);
  drag += " mousemove --window " + wid + " " + std::to_string(int(wa.x)) + " " + std::to_string(int(wa.y)) +
          " sleep 0.3 mousedown 1 sleep 0.3";
  for (int i = 1; i <= 10; ++i) {
    const glm::vec2 w = st.toWindow(a + (b - a) * (i / 10.0f));
    drag += " mousemove --window " + wid + " " + std::to_string(int(w.x)) + " " + std::to_string(int(w.y)) +
            " sleep 0.05";
  }
  drag += " sleep 0.3 mouseup 1";
  return shell(drag).second;
}

bool isStrokeRed(const std::uint8_t* c) { return c[0] > 170 && c[1] < 100 && c[2] < 100; }

// One X server per suite: our own Xvfb, so the test neither needs nor disturbs a desktop; an existing DISPLAY is
// used only when Xvfb is not installed.
class EditorWindow : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_dir = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "editor_window";
    fs::remove_all(s_dir);
    fs::create_directories(s_dir);
    // The editors started here keep their settings, autosaves and database in the suite's folder, not the user's.
    for (const char* v : {"XDG_STATE_HOME", "XDG_CONFIG_HOME", "XDG_DATA_HOME"})
      ::setenv(v, (s_dir / "xdg" / v).c_str(), 1);
    if (haveTool("Xvfb")) {
      s_xvfb = std::make_unique<Xvfb>();
      if (s_xvfb->start(s_dir / "xvfb.log"))
        s_display = s_xvfb->display;
      else
        s_problem = "Xvfb did not start; see " + (s_dir / "xvfb.log").string();
    } else if (const char* d = std::getenv("DISPLAY"); d && *d) {
      s_display = d;
    }
  }
  static void TearDownTestSuite() { s_xvfb.reset(); }

  void SetUp() override {
    ASSERT_TRUE(s_problem.empty()) << s_problem;
    if (s_display.empty()) GTEST_SKIP() << "no Xvfb and no DISPLAY";
    if (!haveTool("xdotool")) GTEST_SKIP() << "xdotool is not installed";
    if (!haveTool("import") && !(haveTool("xwd") && haveTool("convert")))
      GTEST_SKIP() << "neither ImageMagick's import nor xwd + convert is installed";
  }

  static inline std::unique_ptr<Xvfb> s_xvfb;
  static inline std::string s_display, s_problem;
  static inline fs::path s_dir;
};

TEST_F(EditorWindow, ShowsThePhotoAndAnXdotoolDragAddsAStroke) {
  const fs::path& dir = s_dir;
  const std::string& display = s_display;

  const fs::path state = dir / "state.json", saved = dir / "saved.fishproj";
  Child app({FISHMODEL_EXE, "edit", (kSample / "photo.png").string()},
            {"DISPLAY=" + display, "FISHMODEL_TEST_STATE=" + state.string(),
             "FISHMODEL_TEST_SAVE_ON_EXIT=" + saved.string()},
            dir / "fishmodel.log");
  ASSERT_TRUE(app.started());

  const std::string env = "DISPLAY=" + display + " ";
  const auto [wid, rc] = shell(env + "timeout 60 xdotool search --sync --onlyvisible --name '^fishmodel' | head -n 1");
  ASSERT_EQ(rc, 0);
  ASSERT_FALSE(wid.empty()) << "no fishmodel window appeared; log: " << (dir / "fishmodel.log");

  const std::optional<EditorState> st0 =
      waitState(state, [](const EditorState& s) { return s.photoW == 566 && s.zoom > 0; }, 60s);
  ASSERT_TRUE(st0) << "the editor did not report a canvas with the sample photo";
  EXPECT_EQ(st0->photoH, 256);
  EXPECT_EQ(st0->strokes, 0);
  std::this_thread::sleep_for(500ms);  // a few more frames, so the shown frame is the settled one

  // 1. The photo is in the canvas.
  const Image photo = seg::loadPhoto(kSample / "photo.png");
  const Image shot1 = screenshot(display, wid, dir / "shot_before.png");
  ASSERT_EQ(shot1.width, 1280);
  ASSERT_EQ(shot1.height, 800);
  const double r = photoCorrelation(photo, shot1, *st0);
  const double rMisplaced = photoCorrelation(photo, shot1, *st0, {23.0f, 17.0f});
  std::printf("canvas vs photo: r = %.3f at the reported mapping, %.3f when misplaced by (23, 17) px\n", r,
              rMisplaced);
  EXPECT_GT(r, 0.95) << "the canvas does not show the photo at the reported place; see " << (dir / "shot_before.png");
  // The same statistic at a wrong placement is much lower, so the check would catch a blank or misplaced canvas.
  EXPECT_LT(rMisplaced, r - 0.15);

  // 2. An xdotool drag across the fish's body.
  const glm::vec2 a{150.0f, 128.0f}, b{350.0f, 120.0f};
  ASSERT_EQ(dragStroke(display, wid, *st0, a, b), 0);
  const std::optional<EditorState> st1 = waitState(state, [](const EditorState& s) { return s.strokes == 1; }, 20s);
  ASSERT_TRUE(st1) << "no stroke was added by the drag";
  // Move the pointer away (no brush outline over the stroke), let it redraw, then look for red along the drag.
  shell(env + "xdotool mousemove --window " + wid + " 5 795");
  std::this_thread::sleep_for(500ms);
  const Image shot2 = screenshot(display, wid, dir / "shot_after.png");
  int redBefore = 0, redAfter = 0, samples = 0;
  for (int i = 1; i < 20; ++i) {
    const glm::vec2 w = st1->toWindow(a + (b - a) * (i / 20.0f));
    redBefore += isStrokeRed(shot1.at(int(w.x), int(w.y)));
    redAfter += isStrokeRed(shot2.at(int(w.x), int(w.y)));
    ++samples;
  }
  EXPECT_EQ(redBefore, 0);
  EXPECT_GE(redAfter, samples - 1) << "the stroke is not drawn; see " << (dir / "shot_after.png");

  // 3. Ctrl+Q quits (no question: FISHMODEL_TEST_SAVE_ON_EXIT) and writes the project.
  shell(env + "xdotool key --clearmodifiers ctrl+q");
  ASSERT_TRUE(app.wait(30s)) << "fishmodel did not quit on Ctrl+Q";
  EXPECT_EQ(app.status(), 0);
  const Project p = io::loadProject(saved);
  ASSERT_EQ(p.part(Part::Body).strokes.size(), 1u);
  const Stroke& s = p.part(Part::Body).strokes[0];
  EXPECT_EQ(s.kind, StrokeKind::Foreground);
  // xdotool moves to whole window pixels; ImGui floors the position: within ~1.5 window pixels.
  const float tol = 1.5f / st0->zoom + 0.5f;
  EXPECT_LT(glm::distance(s.points.front(), a), tol);
  EXPECT_LT(glm::distance(s.points.back(), b), tol);
  EXPECT_GE(s.points.size(), 5u);
}

// Autosave and crash recovery in the real editor: paint a stroke, wait for the autosave (1 s interval), SIGKILL the
// editor, start it again: it opens "Recover unsaved work", Enter recovers the stroke.
TEST_F(EditorWindow, AfterSigkillTheNextStartRecoversTheAutosavedStroke) {
  const fs::path dir = s_dir / "crash";
  fs::create_directories(dir);
  const fs::path state = dir / "state.json", sessions = s_dir / "xdg" / "XDG_STATE_HOME" / "fishmodel" / "sessions";
  const std::string env = "DISPLAY=" + s_display + " ";
  auto findWindow = [&]() {
    return shell(env + "timeout 60 xdotool search --sync --onlyvisible --name '^fishmodel' | head -n 1").first;
  };
  auto manifests = [&]() {
    int n = 0;
    std::error_code ec;
    if (fs::exists(sessions, ec))
      for (const auto& d : fs::directory_iterator(sessions, ec)) n += fs::exists(d.path() / "manifest.json");
    return n;
  };
  const int before = manifests();
  {
    Child app({FISHMODEL_EXE, "edit", (kSample / "photo.png").string()},
              {"DISPLAY=" + s_display, "FISHMODEL_TEST_STATE=" + state.string(), "FISHMODEL_AUTOSAVE_SECONDS=1"},
              dir / "first.log");
    ASSERT_TRUE(app.started());
    const std::string wid = findWindow();
    ASSERT_FALSE(wid.empty());
    const std::optional<EditorState> st0 =
        waitState(state, [](const EditorState& s) { return s.photoW == 566 && s.zoom > 0; }, 60s);
    ASSERT_TRUE(st0);
    ASSERT_EQ(dragStroke(s_display, wid, *st0, {150.0f, 128.0f}, {350.0f, 120.0f}), 0);
    ASSERT_TRUE(waitState(state, [](const EditorState& s) { return s.strokes == 1; }, 20s));
    const auto end = std::chrono::steady_clock::now() + 30s;
    while (manifests() == before && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(100ms);
    ASSERT_GT(manifests(), before) << "no autosave appeared under " << sessions;
    std::this_thread::sleep_for(300ms);
    app.kill(SIGKILL);
  }
  fs::remove(state);
  Child again({FISHMODEL_EXE}, {"DISPLAY=" + s_display, "FISHMODEL_TEST_STATE=" + state.string(),
                                "FISHMODEL_TEST_SAVE_ON_EXIT=" + (dir / "recovered.fishproj").string()},
              dir / "second.log");
  ASSERT_TRUE(again.started());
  const std::string wid = findWindow();
  ASSERT_FALSE(wid.empty());
  const std::optional<EditorState> offered =
      waitState(state, [](const EditorState& s) { return s.dialog == "Recover unsaved work"; }, 60s);
  ASSERT_TRUE(offered) << "the second start did not offer the autosave; log: " << (dir / "second.log");
  shell(env + "xdotool key --window " + wid + " Return");
  const std::optional<EditorState> recovered = waitState(
      state, [](const EditorState& s) { return s.dialog.empty() && s.strokes == 1 && s.photoW == 566; }, 30s);
  ASSERT_TRUE(recovered) << "Enter did not recover the stroke";
  shell(env + "xdotool key --clearmodifiers ctrl+q");
  ASSERT_TRUE(again.wait(30s));
  EXPECT_EQ(again.status(), 0);
  EXPECT_EQ(io::loadProject(dir / "recovered.fishproj").part(Part::Body).strokes.size(), 1u);
}

TEST_F(EditorWindow, MissingInputExits66WithoutAWindow) {
  Child app({FISHMODEL_EXE, "edit", (s_dir / "does_not_exist.png").string()}, {"DISPLAY=" + s_display},
            s_dir / "missing.log");
  ASSERT_TRUE(app.started());
  ASSERT_TRUE(app.wait(30s));
  EXPECT_EQ(app.status(), 66);
  std::ifstream log(s_dir / "missing.log");
  std::string line;
  std::getline(log, line);
  EXPECT_NE(line.find("does_not_exist.png"), std::string::npos) << line;
}

// `fishmodel edit MODEL.glb` on a file from `fishmodel build` opens the model stage with the textured model in the
// 3D viewport, and quits without asking (nothing was changed).
TEST_F(EditorWindow, EditModelGlbOpensTheModelStage) {
  const fs::path glb = s_dir / "sample_body.glb", state = s_dir / "model_state.json";
  const auto [buildOut, buildRc] =
      shell(std::string(FISHMODEL_EXE) + " build " + (kSample / "photo.png").string() +
            " --part body=" + (kSample / "scribble_body.png").string() + " -o " + glb.string() + " 2>&1");
  ASSERT_EQ(buildRc, 0) << buildOut;

  Child app({FISHMODEL_EXE, "edit", glb.string()}, {"DISPLAY=" + s_display, "FISHMODEL_TEST_STATE=" + state.string()},
            s_dir / "model.log");
  ASSERT_TRUE(app.started());
  const std::string env = "DISPLAY=" + s_display + " ";
  const auto [wid, rc] = shell(env + "timeout 60 xdotool search --sync --onlyvisible --name '^fishmodel' | head -n 1");
  ASSERT_EQ(rc, 0);
  ASSERT_FALSE(wid.empty()) << "no fishmodel window appeared; log: " << (s_dir / "model.log");
  const std::optional<EditorState> st =
      waitState(state, [](const EditorState& s) { return s.hasModel && s.modelStage; }, 60s);
  ASSERT_TRUE(st) << "the editor did not open the model stage";
  EXPECT_EQ(st->photoW, 566);  // the model's photo frame
  EXPECT_EQ(st->photoH, 256);
  shell(env + "xdotool mousemove --window " + wid + " 5 795");
  std::this_thread::sleep_for(700ms);
  const Image shot = screenshot(s_display, wid, s_dir / "shot_model.png");
  // The viewport (right of the tool panel, upper part of the window): pixels that are neither the viewport's
  // background (41, 41, 46) nor the panels' (15, 15, 15) are the model.
  int model = 0, total = 0;
  for (int y = 40; y < 440; y += 2)
    for (int x = 360; x < 1270; x += 2) {
      const std::uint8_t* p = shot.at(x, y);
      auto near = [p](int r, int g, int b) {
        return std::abs(p[0] - r) <= 6 && std::abs(p[1] - g) <= 6 && std::abs(p[2] - b) <= 6;
      };
      ++total;
      if (!near(41, 41, 46) && !near(15, 15, 15)) ++model;
    }
  EXPECT_GT(model, total / 50) << "no model in the viewport; see " << (s_dir / "shot_model.png");
  shell(env + "xdotool key --clearmodifiers ctrl+q");
  ASSERT_TRUE(app.wait(30s)) << "fishmodel did not quit on Ctrl+Q";
  EXPECT_EQ(app.status(), 0);
}

}  // namespace
}  // namespace fish
