// Interrupted writers (issue 5, section 3): the project writer (io::saveProject), the model writer (io::saveModel)
// and the database index writer (io::ModelDatabase remove / rename / add) run in a forked child that is stopped part
// way, over and over:
//  - under RLIMIT_FSIZE caps at many byte offsets, with SIGXFSZ ignored (the write fails with EFBIG: the error path)
//    and with SIGXFSZ at its default action (the child dies at exactly that byte: a crash mid-write);
//  - by SIGKILL at random moments while the child saves in a loop.
// After each interruption the destination holds the old or the new content, complete, and it loads
// (io::loadProject / io::loadModel / ModelDatabase::list + load); whatever the dead child left behind is a hidden
// temporary file that no load and no database listing picks up.
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <map>
#include <filesystem>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/atomic_file.h"
#include "io/io_test_model.h"
#include "io/io_test_project.h"
#include "io/io_test_util.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "io/project_file.h"

namespace fish::io {
namespace {

namespace fs = std::filesystem;
using test::ScratchDir;

enum class Stop { Efbig, Sigxfsz };

// Runs `body` in a forked child whose files may not grow past `cap` bytes. Efbig: the failing write returns EFBIG
// (the writer's error path runs); Sigxfsz: the child is killed by SIGXFSZ at that write. Returns true when the
// child finished `body` without error.
bool runCapped(rlim_t cap, Stop stop, const std::function<void()>& body) {
  const pid_t pid = ::fork();
  if (pid < 0) return false;
  if (pid == 0) {
    const rlimit none{0, 0};
    ::setrlimit(RLIMIT_CORE, &none);
    std::signal(SIGXFSZ, stop == Stop::Efbig ? SIG_IGN : SIG_DFL);
    const rlimit lim{cap, cap};
    if (::setrlimit(RLIMIT_FSIZE, &lim) != 0) ::_exit(100);
    try {
      body();
    } catch (...) {
      ::_exit(1);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  if (stop == Stop::Sigxfsz && WIFSIGNALED(status)) {
    EXPECT_EQ(WTERMSIG(status), SIGXFSZ);
  }
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

// Runs `loop` (which saves forever) in a forked child and SIGKILLs it after `delay`.
void killAfter(std::chrono::microseconds delay, const std::function<void()>& loop) {
  const pid_t pid = ::fork();
  if (pid < 0) return;
  if (pid == 0) {
    try {
      loop();
    } catch (...) {
    }
    ::_exit(0);
  }
  std::this_thread::sleep_for(delay);
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
}

// Byte offsets to cap at: every one in the first `dense` bytes (headers), then `spread` spaced through the rest,
// then the exact size and one past it (the write just fits).
std::vector<rlim_t> capsFor(std::size_t size, std::size_t dense, std::size_t spread) {
  std::set<rlim_t> caps;
  for (std::size_t k = 0; k < dense && k < size; ++k) caps.insert(k);
  for (std::size_t k = 0; k < spread; ++k) caps.insert(dense + (size - dense) * k / spread);
  caps.insert(size - 1);
  caps.insert(size);
  caps.insert(size + 1);
  return {caps.begin(), caps.end()};
}

// Entries of `dir` other than `expected`: each must be a hidden temporary file of the atomic writer (".NAME.tmp-..."),
// which no load opens and the database skips. They are removed, so the next round starts clean. Returns how many.
int expectOnlyHiddenLeftovers(const fs::path& dir, const std::set<std::string>& expected) {
  int n = 0;
  for (const std::string& name : test::listDir(dir)) {
    if (expected.count(name)) continue;
    EXPECT_EQ(name[0], '.') << name << " left behind (not hidden)";
    EXPECT_NE(name.find(".tmp-"), std::string::npos) << name << " left behind (not a temporary file)";
    fs::remove(dir / name);
    ++n;
  }
  return n;
}

std::string bytesText(const std::vector<std::uint8_t>& v) { return std::string(v.begin(), v.end()); }

// ---- the project writer ---------------------------------------------------------------------------------------

struct Projects {
  Project oldP = test::makeFullProject(), newP = test::makeFullProject();
  std::string oldText, newText;
  Projects() {
    newP.segmentation.iterations = 3;
    newP.part(Part::Body).strokes.push_back({StrokeKind::Foreground, 4.0f, {{2.0f, 2.0f}, {20.0f, 12.0f}}});
    oldText = serializeProject(oldP);
    newText = serializeProject(newP);
  }
};

// The project file is the old one or the new one, whole, and loads.
void expectOldOrNewProject(const fs::path& file, const Projects& p, bool mustBeNew) {
  const std::string text = test::readText(file);
  EXPECT_TRUE(text == p.oldText || text == p.newText) << "a mix: " << text.size() << " bytes";
  if (mustBeNew) {
    EXPECT_EQ(text, p.newText);
  }
  EXPECT_NO_THROW((void)loadProject(file));
}

TEST(Interrupt, ProjectWriterUnderFileSizeCaps) {
  const Projects p;
  ScratchDir dir;
  const fs::path file = dir / "fish.fishproj";
  int rounds = 0;
  for (const Stop stop : {Stop::Efbig, Stop::Sigxfsz})
    for (const rlim_t cap : capsFor(p.newText.size(), 24, 40)) {
      SCOPED_TRACE(::testing::Message() << "cap " << cap << (stop == Stop::Efbig ? " EFBIG" : " SIGXFSZ"));
      saveProject(p.oldP, file);
      const bool done = runCapped(cap, stop, [&] { saveProject(p.newP, file); });
      EXPECT_EQ(done, cap >= p.newText.size());
      expectOldOrNewProject(file, p, done);
      if (!done) {
        EXPECT_EQ(test::readText(file), p.oldText);
      }
      const int left = expectOnlyHiddenLeftovers(dir.path(), {"fish.fishproj"});
      if (stop == Stop::Efbig) {
        EXPECT_EQ(left, 0) << "the error path must remove its temporary file";
      }
      ++rounds;
    }
  EXPECT_GE(rounds, 100);
  std::printf("project writer: %d capped interruptions\n", rounds);
}

TEST(Interrupt, ProjectWriterKilledAtRandomMoments) {
  const Projects p;
  ScratchDir dir;
  const fs::path file = dir / "fish.fishproj";
  saveProject(p.oldP, file);
  std::mt19937 rng(12345);
  int newer = 0, leftovers = 0;
  for (int round = 0; round < 30; ++round) {
    SCOPED_TRACE(round);
    killAfter(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 20000)(rng)), [&] {
      for (int i = 0;; ++i) saveProject(i % 2 ? p.oldP : p.newP, file);
    });
    expectOldOrNewProject(file, p, false);
    newer += test::readText(file) == p.newText;
    const int left = expectOnlyHiddenLeftovers(dir.path(), {"fish.fishproj"});
    EXPECT_LE(left, 1);
    leftovers += left;
  }
  std::printf("project writer: 30 kills, %d found the new content, %d left a temporary file\n", newer, leftovers);
}

// ---- the model writer -----------------------------------------------------------------------------------------

struct Models {
  FishModel oldM = test::makeHandModel(), newM = test::makeBuiltModel();
  std::string oldBytes, newBytes;
  Models() {
    oldBytes = bytesText(encodeModelGlb(oldM, bodyMesh(oldM), finMeshes(oldM)));
    newBytes = bytesText(encodeModelGlb(newM, bodyMesh(newM), finMeshes(newM)));
  }
};

void expectOldOrNewModel(const fs::path& file, const Models& m, bool mustBeNew) {
  const std::string bytes = test::readText(file);
  EXPECT_TRUE(bytes == m.oldBytes || bytes == m.newBytes) << "a mix: " << bytes.size() << " bytes";
  if (mustBeNew) {
    EXPECT_EQ(bytes.size(), m.newBytes.size());
  }
  EXPECT_NO_THROW((void)loadModel(file));
}

TEST(Interrupt, ModelWriterUnderFileSizeCaps) {
  const Models m;
  ScratchDir dir;
  const fs::path file = dir / "fish.glb";
  int rounds = 0;
  for (const Stop stop : {Stop::Efbig, Stop::Sigxfsz})
    for (const rlim_t cap : capsFor(m.newBytes.size(), 24, 40)) {
      SCOPED_TRACE(::testing::Message() << "cap " << cap << (stop == Stop::Efbig ? " EFBIG" : " SIGXFSZ"));
      writeFileAtomic(file, m.oldBytes);
      const bool done = runCapped(cap, stop, [&] { saveModel(m.newM, file); });
      EXPECT_EQ(done, cap >= m.newBytes.size());
      expectOldOrNewModel(file, m, done);
      if (!done) {
        EXPECT_EQ(test::readText(file), m.oldBytes);
      }
      const int left = expectOnlyHiddenLeftovers(dir.path(), {"fish.glb"});
      if (stop == Stop::Efbig) {
        EXPECT_EQ(left, 0) << "the error path must remove its temporary file";
      }
      ++rounds;
    }
  EXPECT_GE(rounds, 100);
  std::printf("model writer: %d capped interruptions\n", rounds);
}

TEST(Interrupt, ModelWriterKilledAtRandomMoments) {
  const Models m;
  ScratchDir dir;
  const fs::path file = dir / "fish.glb";
  writeFileAtomic(file, m.oldBytes);
  std::mt19937 rng(777);
  int newer = 0, leftovers = 0;
  for (int round = 0; round < 30; ++round) {
    SCOPED_TRACE(round);
    killAfter(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 60000)(rng)), [&] {
      for (int i = 0;; ++i) saveModel(i % 2 ? m.oldM : m.newM, file);
    });
    expectOldOrNewModel(file, m, false);
    newer += test::readText(file) == m.newBytes;
    const int left = expectOnlyHiddenLeftovers(dir.path(), {"fish.glb"});
    EXPECT_LE(left, 1);
    leftovers += left;
  }
  std::printf("model writer: 30 kills, %d found the new content, %d left a temporary file\n", newer, leftovers);
}

// ---- the database index writer --------------------------------------------------------------------------------

// A database a, b, c (two different models) with a current index, rebuilt from scratch for every round.
class DbRound {
 public:
  explicit DbRound(const Models& m) : m_models(m) {}
  fs::path reset(const fs::path& root) {
    const fs::path db = root / "db";
    fs::remove_all(db);
    fs::create_directories(db);
    writeFileAtomic(db / "a.glb", m_models.newBytes);
    writeFileAtomic(db / "b.glb", m_models.oldBytes);
    writeFileAtomic(db / "c.glb", m_models.newBytes);
    ModelDatabase(db, false).list();  // writes the index
    m_index = test::readText(db / "index.json");
    return db;
  }
  const std::string& indexBefore() const { return m_index; }

 private:
  const Models& m_models;
  std::string m_index;
};

std::vector<std::string> names(const std::vector<ModelEntry>& entries) {
  std::vector<std::string> out;
  for (const ModelEntry& e : entries) out.push_back(e.name);
  return out;
}

// After an interrupted operation: index.json (when there) is a whole JSON document; a fresh open lists `old` or
// `now` names, every listed model loads; leftovers are hidden temporaries only. Returns the names listed.
std::vector<std::string> expectConsistentDb(const fs::path& db, const std::vector<std::string>& old,
                                            const std::vector<std::string>& now) {
  if (fs::exists(db / "index.json")) {
    const auto j = nlohmann::json::parse(test::readText(db / "index.json"), nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << "index.json is not whole";
  }
  ModelDatabase d(db, false);
  const std::vector<std::string> listed = names(d.list());
  EXPECT_TRUE(listed == old || listed == now) << ::testing::PrintToString(listed);
  for (const ModelEntry& e : d.list()) {
    EXPECT_FALSE(e.broken) << e.name << ": " << e.error;
    EXPECT_NO_THROW((void)d.load(e.name)) << e.name;
  }
  std::set<std::string> files = {"index.json"};
  for (const std::string& n : listed) files.insert(n + ".glb");
  expectOnlyHiddenLeftovers(db, files);
  return listed;
}

TEST(Interrupt, DatabaseIndexWriterUnderFileSizeCaps) {
  const Models m;
  ScratchDir dir;
  DbRound round(m);
  const std::vector<std::string> all = {"a", "b", "c"};
  int rounds = 0;
  round.reset(dir.path());
  const std::size_t indexSize = round.indexBefore().size();
  for (const Stop stop : {Stop::Efbig, Stop::Sigxfsz})
    for (const rlim_t cap : capsFor(indexSize, 8, 16)) {
      SCOPED_TRACE(::testing::Message() << "cap " << cap << (stop == Stop::Efbig ? " EFBIG" : " SIGXFSZ"));
      // remove: the file goes first (no write), then the index is rewritten.
      fs::path db = round.reset(dir.path());
      runCapped(cap, stop, [&] { ModelDatabase(db, false).remove("b"); });
      EXPECT_EQ(expectConsistentDb(db, all, {"a", "c"}), (std::vector<std::string>{"a", "c"}));
      // rename: the file is renamed (no write), then the index is rewritten.
      db = round.reset(dir.path());
      runCapped(cap, stop, [&] { ModelDatabase(db, false).rename("b", "z"); });
      EXPECT_EQ(expectConsistentDb(db, all, {"a", "c", "z"}), (std::vector<std::string>{"a", "c", "z"}));
      EXPECT_EQ(test::readText(db / "z.glb"), m.oldBytes);
      rounds += 2;
    }
  // add: the model file is written first (atomic), then the index; caps through both.
  for (const Stop stop : {Stop::Efbig, Stop::Sigxfsz})
    for (const rlim_t cap : capsFor(m.oldBytes.size(), 4, 12)) {
      SCOPED_TRACE(::testing::Message() << "add, cap " << cap << (stop == Stop::Efbig ? " EFBIG" : " SIGXFSZ"));
      const fs::path db = round.reset(dir.path());
      writeFileAtomic(dir / "new.glb", m.oldBytes);
      const bool done = runCapped(cap, stop, [&] { ModelDatabase(db, false).add(dir / "new.glb", "d"); });
      const std::vector<std::string> listed = expectConsistentDb(db, all, {"a", "b", "c", "d"});
      if (done) {
        EXPECT_EQ(listed.size(), 4u);
      }
      ++rounds;
    }
  EXPECT_GE(rounds, 100);
  std::printf("database index writer: %d capped interruptions\n", rounds);
}

TEST(Interrupt, DatabaseKilledAtRandomMoments) {
  const Models m;
  ScratchDir dir;
  DbRound round(m);
  writeFileAtomic(dir / "new.glb", m.oldBytes);
  std::mt19937 rng(4242);
  int leftovers = 0;
  std::map<std::string, int> seen;
  for (int r = 0; r < 30; ++r) {
    SCOPED_TRACE(r);
    const fs::path db = round.reset(dir.path());
    // Add, rename, remove in a loop: the folder is always one of four states.
    killAfter(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 30000)(rng)), [&] {
      for (;;) {
        ModelDatabase d(db, false);
        d.add(dir / "new.glb", "d");
        d.rename("d", "e");
        d.remove("e");
      }
    });
    if (fs::exists(db / "index.json")) {
      const auto j = nlohmann::json::parse(test::readText(db / "index.json"), nullptr, false);
      EXPECT_FALSE(j.is_discarded()) << "index.json is not whole";
    }
    ModelDatabase d(db, false);
    const std::vector<std::string> listed = names(d.list());
    const std::vector<std::vector<std::string>> states = {
        {"a", "b", "c"}, {"a", "b", "c", "d"}, {"a", "b", "c", "e"}};
    EXPECT_NE(std::find(states.begin(), states.end(), listed), states.end()) << ::testing::PrintToString(listed);
    for (const ModelEntry& e : d.list()) EXPECT_FALSE(e.broken) << e.name << ": " << e.error;
    std::set<std::string> files = {"index.json"};
    for (const std::string& n : listed) files.insert(n + ".glb");
    const int left = expectOnlyHiddenLeftovers(db, files);
    EXPECT_LE(left, 1);
    leftovers += left;
    ++seen[::testing::PrintToString(listed)];
  }
  std::printf("database: 30 kills, %d left a temporary file; states:", leftovers);
  for (const auto& [state, n] : seen) std::printf(" %s x%d", state.c_str(), n);
  std::printf("\n");
}

}  // namespace
}  // namespace fish::io
