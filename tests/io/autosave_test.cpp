// The autosave store: sessions and their locks, crash recovery across processes (fork + SIGKILL), broken sets,
// interrupted autosaves.
#include "io/autosave.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"
#include "geom/model_builder.h"
#include "io/io_test_model.h"
#include "io/io_test_project.h"
#include "io/io_test_util.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fish::io {
namespace {

namespace fs = std::filesystem;
using test::listDir;
using test::readText;
using test::writeText;

// A scratch folder (mkdtemp: unique under ctest -j), removed at the end.
// A scratch folder (mkdtemp: unique under ctest -j), removed at the end.
using Scratch = test::ScratchDir;

// A real project: the shared coral trout photo with its body scribble and the whole-fish mask as the segmented
// body (contour and texture derived from it).
const Project& coraltroutProject() {
  static const Project p = [] {
    const fs::path dir = fs::path(FISH_DATA_DIR) / "coraltrout";
    Project q;
    q.photoPath = (dir / "photo.png").string();
    q.photo = seg::loadPhoto(dir / "photo.png");
    q.part(Part::Body).baseLabels = seg::loadScribble(dir / "scribble_body.png", q.photo.width, q.photo.height);
    q.part(Part::Caudal).baseLabels = seg::loadScribble(dir / "scribble_caudal.png", q.photo.width, q.photo.height);
    q.part(Part::Body).strokes.push_back({StrokeKind::Foreground, 6.5f, {{100.0f, 120.0f}, {300.25f, 128.5f}}});
    test::setSegmented(q, Part::Body, seg::loadMask(dir / "fish_mask.png"));
    return q;
  }();
  return p;
}

const FishModel& coraltroutModel() {
  static const FishModel m = buildModel(coraltroutProject(), ModelParams{});
  return m;
}

AutosaveMeta metaFor(const std::string& name) {
  return {name, "/home/someone/fish/" + name + ".fishproj", "/home/someone/fish/" + name + ".glb"};
}

// A forked child: runs `body`, which reports to the parent with tell(byte); when body returns the child sleeps
// until killed (stay) or leaves with _exit(0) (no destructors: its session is left as a crash would leave it).
class Child {
 public:
  using Tell = std::function<void(char)>;
  explicit Child(const std::function<void(const Tell&)>& body, bool stay = true) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe failed");
    m_pid = ::fork();
    if (m_pid < 0) throw std::runtime_error("fork failed");
    if (m_pid == 0) {
      ::close(fds[0]);
      const int out = fds[1];
      const Tell tell = [out](char c) {
        if (::write(out, &c, 1) != 1) ::_exit(3);
      };
      try {
        body(tell);
      } catch (...) {
        tell('e');
      }
      if (!stay) ::_exit(0);
      for (;;) ::pause();
    }
    ::close(fds[1]);
    m_read = fds[0];
  }
  ~Child() {
    if (m_pid > 0) {
      ::kill(m_pid, SIGKILL);
      ::waitpid(m_pid, nullptr, 0);
    }
    if (m_read >= 0) ::close(m_read);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  // The next byte the child told, 0 when it closed the pipe without one.
  char heard() {
    char c = 0;
    if (::read(m_read, &c, 1) != 1) return 0;
    return c;
  }
  void sigkill() {
    ::kill(m_pid, SIGKILL);
    int status = 0;
    ::waitpid(m_pid, &status, 0);
    m_pid = -1;
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  int wait() {
    int status = 0;
    ::waitpid(m_pid, &status, 0);
    m_pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t m_pid = -1;
  int m_read = -1;
};

// Sessions begun in a child live in this (the child never returns to destroy it).
AutosaveSession& childSession() {
  static AutosaveSession s;
  return s;
}

fs::path sessionsDir(const Scratch& s) { return s.path() / "sessions"; }

// ---------------------------------------------------------------------------------------------------------------

TEST(Autosave, DefaultFolderFollowsXdgStateHome) {
  const char* oldXdg = std::getenv("XDG_STATE_HOME");
  const char* oldHome = std::getenv("HOME");
  const std::optional<std::string> xdg = oldXdg ? std::optional<std::string>(oldXdg) : std::nullopt;
  const std::optional<std::string> home = oldHome ? std::optional<std::string>(oldHome) : std::nullopt;
  ::setenv("HOME", "/home/fishy", 1);
  ::setenv("XDG_STATE_HOME", "/var/state here", 1);
  EXPECT_EQ(AutosaveStore::defaultFolder(), fs::path("/var/state here/fishmodel"));
  ::setenv("XDG_STATE_HOME", "relative/state", 1);  // the XDG spec: relative paths are ignored
  EXPECT_EQ(AutosaveStore::defaultFolder(), fs::path("/home/fishy/.local/state/fishmodel"));
  ::setenv("XDG_STATE_HOME", "", 1);
  EXPECT_EQ(AutosaveStore::defaultFolder(), fs::path("/home/fishy/.local/state/fishmodel"));
  ::unsetenv("XDG_STATE_HOME");
  EXPECT_EQ(AutosaveStore::defaultFolder(), fs::path("/home/fishy/.local/state/fishmodel"));
  xdg ? ::setenv("XDG_STATE_HOME", xdg->c_str(), 1) : ::unsetenv("XDG_STATE_HOME");
  home ? ::setenv("HOME", home->c_str(), 1) : ::unsetenv("HOME");
}

TEST(Autosave, SigkilledChildIsOfferedAndLoadsEqualButNotWhileAlive) {
  Scratch dir;
  const Project& project = coraltroutProject();
  const FishModel& model = coraltroutModel();
  ASSERT_FALSE(model.fins.empty() && model.sections.empty());
  Child child([&](const Child::Tell& tell) {
    AutosaveStore store(dir.path());
    childSession() = store.begin();
    childSession().save(project, &model, metaFor("coral trout"));
    tell('k');  // the session stays alive (lock held) until the parent kills this process
  });
  ASSERT_EQ(child.heard(), 'k');

  AutosaveStore store(dir.path());
  // Alive: its set is not offered, and neither load nor discard may touch it.
  EXPECT_TRUE(store.recoverable().empty());
  ASSERT_EQ(listDir(sessionsDir(dir)).size(), 1u);
  Recoverable guess;
  guess.session = *listDir(sessionsDir(dir)).begin();
  fish::test::expectError([&] { store.load(guess); }, ExitCode::Unavailable, {"in use by another running fishmodel"});
  fish::test::expectError([&] { store.discard(guess); }, ExitCode::Unavailable, {"in use"});
  EXPECT_EQ(listDir(sessionsDir(dir) / guess.session).size(), 4u);  // lock, manifest, project, model

  child.sigkill();
  std::vector<std::string> messages;
  const std::vector<Recoverable> offered = store.recoverable(&messages);
  EXPECT_TRUE(messages.empty());
  ASSERT_EQ(offered.size(), 1u);
  const Recoverable& r = offered[0];
  EXPECT_EQ(r.session, guess.session);
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.meta, metaFor("coral trout"));
  EXPECT_TRUE(r.hasModel);
  EXPECT_GT(r.pid, 0);
  EXPECT_EQ(r.session.rfind(std::to_string(r.pid) + "-", 0), 0u);
  const auto now = std::chrono::duration_cast<std::chrono::seconds>(
                       std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_LE(std::abs(now - r.savedAtUnix), 120);

  const RecoveredDocument back = store.load(r);
  EXPECT_TRUE(back.project == project);
  ASSERT_TRUE(back.model.has_value());
  EXPECT_TRUE(*back.model == model);
  EXPECT_EQ(back.meta, metaFor("coral trout"));
  // Loading does not consume it; discarding does.
  EXPECT_EQ(store.recoverable().size(), 1u);
  store.discard(r);
  EXPECT_TRUE(store.recoverable().empty());
  EXPECT_TRUE(listDir(sessionsDir(dir)).empty());
}

TEST(Autosave, ChildExitsCleanlyOrNot) {
  Scratch dir;
  AutosaveStore store(dir.path());
  // A live child is never offered, however often the parent looks (listing never steals or breaks its lock).
  Child live([&](const Child::Tell& tell) {
    AutosaveStore s(dir.path());
    childSession() = s.begin();
    childSession().save(test::makeFullProject(), nullptr, metaFor("live"));
    tell('k');
  });
  ASSERT_EQ(live.heard(), 'k');
  for (int i = 0; i < 50; ++i) ASSERT_TRUE(store.recoverable().empty());

  // A clean exit: save, discard, end the session: nothing to recover and nothing left behind.
  Child clean(
      [&](const Child::Tell& tell) {
        AutosaveStore s(dir.path());
        AutosaveSession session = s.begin();
        session.save(test::makeFullProject(), nullptr, metaFor("clean"));
        tell(session.discard() ? 'k' : 'd');
      },
      false);
  ASSERT_EQ(clean.heard(), 'k');
  EXPECT_EQ(clean.wait(), 0);
  EXPECT_TRUE(store.recoverable().empty());
  EXPECT_EQ(listDir(sessionsDir(dir)).size(), 1u);  // only the live child's

  // An exit without discarding (here: _exit right after a save, as a crash would) is offered.
  Child abrupt(
      [&](const Child::Tell& tell) {
        AutosaveStore s(dir.path());
        childSession() = s.begin();
        childSession().save(test::makeFishProject(), nullptr, metaFor("abrupt"));
        tell('k');
      },
      false);
  ASSERT_EQ(abrupt.heard(), 'k');
  EXPECT_EQ(abrupt.wait(), 0);
  std::vector<Recoverable> offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  EXPECT_EQ(offered[0].meta.displayName, "abrupt");
  EXPECT_TRUE(store.load(offered[0]).project == test::makeFishProject());

  live.sigkill();
  offered = store.recoverable();
  ASSERT_EQ(offered.size(), 2u);
}

TEST(Autosave, InProcessSessionLifecycle) {
  Scratch dir;
  AutosaveStore store(dir.path());
  {
    AutosaveSession s = store.begin();
    ASSERT_TRUE(s.valid());
    EXPECT_FALSE(s.hasAutosave());
    EXPECT_EQ(listDir(s.folder()), (std::set<std::string>{"lock"}));
    const std::string lock = readText(s.folder() / "lock");
    EXPECT_EQ(lock.rfind("pid " + std::to_string(::getpid()) + "\nstarted ", 0), 0u) << lock;
    s.save(test::makeFullProject(), nullptr, metaFor("a"));
    // Another open file description in this same process cannot take the lock either (flock is per open file):
    // a saved set of a live session is not offered.
    EXPECT_TRUE(store.recoverable().empty());
    EXPECT_EQ(listDir(s.folder()), (std::set<std::string>{"lock", "manifest.json", "project-1.fishproj"}));
    s.save(test::makeFishProject(), &coraltroutModel(), metaFor("b"));
    EXPECT_EQ(listDir(s.folder()),
              (std::set<std::string>{"lock", "manifest.json", "project-2.fishproj", "model-2.glb"}));
    s.save(test::makeFullProject(), nullptr, metaFor("c"));
    EXPECT_EQ(listDir(s.folder()), (std::set<std::string>{"lock", "manifest.json", "project-3.fishproj"}));
    EXPECT_TRUE(s.discard());
    EXPECT_EQ(listDir(s.folder()), (std::set<std::string>{"lock"}));
  }
  // Never saved or discarded: the session leaves nothing behind.
  EXPECT_TRUE(listDir(sessionsDir(dir)).empty());
  EXPECT_TRUE(store.recoverable().empty());

  // A session ended with its autosave in place (an exit that did not discard) is offered like a crash.
  std::string id;
  {
    AutosaveSession s = store.begin();
    s.save(test::makeFullProject(), nullptr, metaFor("left"));
    id = s.id();
  }
  const std::vector<Recoverable> offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  EXPECT_EQ(offered[0].session, id);
  EXPECT_FALSE(offered[0].hasModel);
  const RecoveredDocument back = store.load(offered[0]);
  EXPECT_TRUE(back.project == test::makeFullProject());
  EXPECT_FALSE(back.model.has_value());
}

TEST(Autosave, ResumeHoldsTheSetAndSavesInto) {
  Scratch dir;
  AutosaveStore store(dir.path());
  {
    AutosaveSession s = store.begin();
    s.save(test::makeFullProject(), &coraltroutModel(), metaFor("first"));
  }
  std::vector<Recoverable> offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  {
    auto [session, doc] = store.resume(offered[0]);
    EXPECT_TRUE(doc.project == test::makeFullProject());
    ASSERT_TRUE(doc.model);
    EXPECT_TRUE(*doc.model == coraltroutModel());
    EXPECT_TRUE(session.hasAutosave());
    EXPECT_TRUE(store.recoverable().empty());  // held now: no other instance offers it
    fish::test::expectError([&] { store.discard(offered[0]); }, ExitCode::Unavailable, {"in use"});
    session.save(test::makeFishProject(), nullptr, metaFor("second"));
    EXPECT_EQ(listDir(session.folder()), (std::set<std::string>{"lock", "manifest.json", "project-2.fishproj"}));
  }
  offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  EXPECT_EQ(offered[0].meta, metaFor("second"));
  EXPECT_TRUE(store.load(offered[0]).project == test::makeFishProject());
}

TEST(Autosave, BrokenSetsAreListedWithAnErrorAndKeptUntilDiscarded) {
  Scratch dir;
  AutosaveStore store(dir.path());
  {
    AutosaveSession s = store.begin();
    s.save(test::makeFullProject(), nullptr, metaFor("good"));
  }
  const fs::path sessions = sessionsDir(dir);
  auto makeSet = [&](const std::string& id, const std::map<std::string, std::string>& files) {
    fs::create_directories(sessions / id);
    writeText(sessions / id / "lock", "pid 1\n");
    for (const auto& [name, text] : files) writeText(sessions / id / name, text);
  };
  auto manifest = [](const std::string& id, const std::string& project, const std::string& model) {
    return std::string("{\"format\":\"fishmodel-autosave\",\"version\":1,\"session\":\"") + id +
           "\",\"generation\":1,\"display_name\":\"x\",\"project_path\":\"\",\"model_path\":\"\","
           "\"saved_at_unix\":5,\"pid\":1,\"project\":" + project + ",\"model\":" + model + "}";
  };
  makeSet("1-garbage", {{"manifest.json", "\x01\x02 not json {{{"}});
  makeSet("2-traversal", {{"manifest.json", manifest("2-traversal", "\"../../etc/passwd\"", "null")},
                          {"project-1.fishproj", "{}"}});
  makeSet("3-missing", {{"manifest.json", manifest("3-missing", "\"project-1.fishproj\"", "null")}});
  makeSet("4-badproject", {{"manifest.json", manifest("4-badproject", "\"project-1.fishproj\"", "null")},
                           {"project-1.fishproj", "{\"format\": \"nonsense\"}"}});
  makeSet("5-nomanifest", {{"project-1.fishproj", "half"}});
  makeSet("6-othersession", {{"manifest.json", manifest("7-x", "\"project-1.fishproj\"", "null")},
                             {"project-1.fishproj", "{}"}});
  makeSet("7-badmodel", {{"manifest.json", manifest("7-badmodel", "\"project-1.fishproj\"", "\"model-1.glb\"")},
                         {"project-1.fishproj", serializeProject(test::makeFullProject())},
                         {"model-1.glb", "glTF garbage"}});
  writeText(sessions / "stray-file.txt", "not a session");
  const auto before = listDir(sessions);

  std::vector<std::string> messages;
  const std::vector<Recoverable> offered = store.recoverable(&messages);
  std::map<std::string, Recoverable> byId;
  for (const Recoverable& r : offered) byId[r.session] = r;
  ASSERT_EQ(byId.size(), 8u);  // the good one and all seven broken ones
  for (std::size_t i = 1; i < offered.size(); ++i)
    EXPECT_GE(offered[i - 1].savedAtUnix, offered[i].savedAtUnix);  // newest first
  EXPECT_EQ(offered.back().session, "7-badmodel");  // saved_at_unix 5 in their manifests; ties by name
  EXPECT_NE(byId["1-garbage"].error.find("manifest.json"), std::string::npos) << byId["1-garbage"].error;
  EXPECT_NE(byId["2-traversal"].error.find("project is not project-1.fishproj"), std::string::npos)
      << byId["2-traversal"].error;
  EXPECT_NE(byId["3-missing"].error.find("project file project-1.fishproj is missing"), std::string::npos);
  EXPECT_EQ(byId["4-badproject"].error, "");  // listing reads only the manifest; loading says what is wrong
  EXPECT_NE(byId["5-nomanifest"].error.find("incomplete autosave"), std::string::npos);
  EXPECT_NE(byId["6-othersession"].error.find("does not match its folder"), std::string::npos);
  EXPECT_EQ(byId["7-badmodel"].error, "");
  for (const auto& [id, r] : byId) EXPECT_EQ(r.error.find('\n'), std::string::npos) << r.error;
  const auto now = std::chrono::duration_cast<std::chrono::seconds>(
                       std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_LE(std::abs(now - byId["1-garbage"].savedAtUnix), 3600);  // a broken set: its folder's time
  EXPECT_EQ(byId["4-badproject"].savedAtUnix, 5);                    // a readable manifest: its own
  EXPECT_EQ(std::count_if(offered.begin(), offered.end(),
                          [](const Recoverable& r) { return r.meta.displayName == "good" && r.error.empty(); }),
            1);

  for (const char* id : {"1-garbage", "2-traversal", "3-missing", "5-nomanifest", "6-othersession"})
    fish::test::expectError([&] { store.load(byId[id]); }, ExitCode::DataErr, {std::string("autosave")});
  fish::test::expectError([&] { store.load(byId["4-badproject"]); }, ExitCode::DataErr, {"4-badproject", "format"});
  fish::test::expectError([&] { store.load(byId["7-badmodel"]); }, ExitCode::DataErr, {"7-badmodel", "model-1.glb"});
  Recoverable evil;
  evil.session = "..";
  fish::test::expectError([&] { store.discard(evil); }, ExitCode::Usage, {"not a session name"});
  evil.session = "../sessions";
  fish::test::expectError([&] { store.load(evil); }, ExitCode::Usage, {"not a session name"});

  // Nothing was deleted or changed by listing or loading.
  EXPECT_EQ(listDir(sessions), before);
  EXPECT_EQ(readText(sessions / "1-garbage" / "manifest.json"), "\x01\x02 not json {{{");
  EXPECT_EQ(readText(sessions / "5-nomanifest" / "project-1.fishproj"), "half");
  // The user chooses to discard them.
  for (const auto& [id, r] : byId) store.discard(r);
  EXPECT_TRUE(store.recoverable().empty());
  EXPECT_EQ(listDir(sessions), (std::set<std::string>{"stray-file.txt"}));
}

TEST(Autosave, StaleEmptySessionsAreTidiedButYoungOnesUnderConstructionAreNot) {
  Scratch dir;
  AutosaveStore store(dir.path());
  const fs::path sessions = sessionsDir(dir);
  fs::create_directories(sessions / "9-onlylock");
  writeText(sessions / "9-onlylock" / "lock", "pid 9\n");
  fs::create_directories(sessions / ".new-8-young");
  writeText(sessions / ".new-8-young" / "lock", "");
  fs::create_directories(sessions / ".new-7-old");
  writeText(sessions / ".new-7-old" / "lock", "");
  fs::last_write_time(sessions / ".new-7-old", fs::file_time_type::clock::now() - std::chrono::hours(1));
  EXPECT_TRUE(store.recoverable().empty());
  EXPECT_EQ(listDir(sessions), (std::set<std::string>{".new-8-young"}));
}

TEST(Autosave, BeginFailsCleanlyWhenTheFolderCannotBeCreated) {
  Scratch dir;
  writeText(dir.path() / "file", "x");
  AutosaveStore store(dir.path() / "file" / "state");
  fish::test::expectError([&] { store.begin(); }, ExitCode::CantCreate, {"autosave", "cannot create folder"});
  EXPECT_TRUE(store.recoverable().empty());
}

// A process killed at any moment of an autosave leaves a set that loads: the previous generation or the new one,
// never a mix. Children write generation after generation and are SIGKILLed after varied delays.
TEST(Autosave, SigkillDuringAutosavesLeavesTheOldOrTheNewSet) {
  Scratch dir;
  const Project a = test::makeFullProject();
  const Project& b = coraltroutProject();
  const FishModel& model = coraltroutModel();
  AutosaveStore store(dir.path());
  int old = 0, fresh = 0;
  for (int round = 0; round < 40; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    Child child([&](const Child::Tell& tell) {
      AutosaveStore s(dir.path());
      childSession() = s.begin();
      childSession().save(a, nullptr, metaFor("old"));
      tell('k');
      for (;;) {
        childSession().save(b, &model, metaFor("new"));
        childSession().save(a, nullptr, metaFor("old"));
      }
    });
    ASSERT_EQ(child.heard(), 'k');
    std::this_thread::sleep_for(std::chrono::microseconds(200 + 1700 * round));
    child.sigkill();
    const std::vector<Recoverable> offered = store.recoverable();
    ASSERT_EQ(offered.size(), 1u);
    ASSERT_EQ(offered[0].error, "");
    const RecoveredDocument d = store.load(offered[0]);
    if (offered[0].meta.displayName == "old") {
      ++old;
      EXPECT_TRUE(d.project == a);
      EXPECT_FALSE(d.model.has_value());
    } else {
      ++fresh;
      EXPECT_EQ(offered[0].meta, metaFor("new"));
      EXPECT_TRUE(d.project == b);
      ASSERT_TRUE(d.model.has_value());
      EXPECT_TRUE(*d.model == model);
    }
    store.discard(offered[0]);
    ASSERT_TRUE(listDir(sessionsDir(dir)).empty());
  }
  std::printf("killed mid-autosave 40 times: old set offered %d times, new set %d times\n", old, fresh);
}

// Writes cut short at many sizes (RLIMIT_FSIZE, so the write fails with EFBIG): the save throws and the previous
// generation is still the one offered, loading equal; once the limit is large enough the new one is.
TEST(Autosave, FailedAutosaveWritesKeepThePreviousSet) {
  Scratch dir;
  const Project a = test::makeFullProject();
  const Project& b = coraltroutProject();
  const FishModel& model = coraltroutModel();
  AutosaveStore store(dir.path());
  // RLIMIT_FSIZE caps each file: the largest file of the new set decides whether it can be written.
  saveProject(b, dir.path() / "probe.fishproj");
  saveModel(model, dir.path() / "probe.glb");
  const rlim_t biggest =
      std::max(fs::file_size(dir.path() / "probe.fishproj"), fs::file_size(dir.path() / "probe.glb"));
  int failed = 0, saved = 0;
  for (rlim_t limit = 0; limit <= biggest + biggest / 8; limit += biggest / 29 + 1) {
    SCOPED_TRACE("limit " + std::to_string(limit));
    Child child(
        [&](const Child::Tell& tell) {
          AutosaveStore s(dir.path());
          childSession() = s.begin();
          childSession().save(a, nullptr, metaFor("old"));
          std::signal(SIGXFSZ, SIG_IGN);
          rlimit lim{limit, limit};
          if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) return tell('r');
          try {
            childSession().save(b, &model, metaFor("new"));
            tell('s');
          } catch (const Error& e) {
            tell(e.code() == ExitCode::IoErr || e.code() == ExitCode::CantCreate ? 'f' : 'c');
          }
        },
        false);
    const char what = child.heard();
    ASSERT_TRUE(what == 's' || what == 'f') << what;
    EXPECT_EQ(child.wait(), 0);
    const std::vector<Recoverable> offered = store.recoverable();
    ASSERT_EQ(offered.size(), 1u);
    ASSERT_EQ(offered[0].error, "");
    const RecoveredDocument d = store.load(offered[0]);
    if (what == 'f') {
      ++failed;
      EXPECT_EQ(offered[0].meta.displayName, "old");
      EXPECT_TRUE(d.project == a);
      EXPECT_FALSE(d.model);
      // The failed generation's files are gone (only the lock, the manifest and generation 1 remain).
      EXPECT_EQ(listDir(offered[0].folder), (std::set<std::string>{"lock", "manifest.json", "project-1.fishproj"}));
    } else {
      ++saved;
      EXPECT_EQ(offered[0].meta.displayName, "new");
      EXPECT_TRUE(d.project == b);
      ASSERT_TRUE(d.model);
      EXPECT_TRUE(*d.model == model);
    }
    store.discard(offered[0]);
  }
  EXPECT_GE(failed, 10);
  EXPECT_GE(saved, 1);
}

// What one autosave of a real project costs on the editor's thread (printed; the controller saves at most once per
// interval, 60 s by default).
TEST(Autosave, CostOfOneAutosaveOfARealProject) {
  Scratch dir;
  AutosaveStore store(dir.path());
  AutosaveSession s = store.begin();
  const Project& project = coraltroutProject();
  const FishModel& model = coraltroutModel();
  const auto start = std::chrono::steady_clock::now();
  s.save(project, &model, metaFor("timing"));
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::printf("one autosave of the coral trout project (%dx%d) with its model: %.1f ms\n",
              coraltroutProject().photo.width, coraltroutProject().photo.height, ms);
  EXPECT_LT(ms, 10000.0);
}

}  // namespace
}  // namespace fish::io
