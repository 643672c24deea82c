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

// ---- the project and model writers ----------------------------------------------------------------------------

// One writer under test: the bytes of the file's old and new versions, the writer itself (save(true) writes the new
// version, save(false) the old one) and the loader that must accept whatever is left.
struct Writer {
  std::string what;
  std::string fileName;
  std::string oldBytes, newBytes;
  std::function<void(const fs::path&, bool)> save;
  std::function<void(const fs::path&)> load;
};

// The file is the old version or the new one, whole, and loads.
void expectOldOrNew(const Writer& w, const fs::path& file) {
  const std::string bytes = test::readText(file);
  EXPECT_TRUE(bytes == w.oldBytes || bytes == w.newBytes) << "a mix: " << bytes.size() << " bytes";
  EXPECT_NO_THROW(w.load(file));
}

// The old version in place, then the writer in a child capped at each offset, stopped by EFBIG or by SIGXFSZ.
void interruptUnderCaps(const Writer& w) {
  ScratchDir dir;
  const fs::path file = dir / w.fileName;
  int rounds = 0;
  for (const Stop stop : {Stop::Efbig, Stop::Sigxfsz})
    for (const rlim_t cap : capsFor(w.newBytes.size(), 24, 40)) {
      SCOPED_TRACE(::testing::Message() << "cap " << cap << (stop == Stop::Efbig ? " EFBIG" : " SIGXFSZ"));
      writeFileAtomic(file, w.oldBytes);
      const bool done = runCapped(cap, stop, [&] { w.save(file, true); });
      EXPECT_EQ(done, cap >= w.newBytes.size());
      expectOldOrNew(w, file);
      EXPECT_EQ(test::readText(file), done ? w.newBytes : w.oldBytes);
      const int left = expectOnlyHiddenLeftovers(dir.path(), {w.fileName});
      if (stop == Stop::Efbig) {
        EXPECT_EQ(left, 0) << "the error path must remove its temporary file";
      }
      ++rounds;
    }
  EXPECT_GE(rounds, 100);
  std::printf("%s: %d capped interruptions\n", w.what.c_str(), rounds);
}

// A child saving the new and the old version in turn, killed after a random delay of up to maxDelayUs, 30 times.
void interruptByKills(const Writer& w, unsigned seed, int maxDelayUs) {
  ScratchDir dir;
  const fs::path file = dir / w.fileName;
  writeFileAtomic(file, w.oldBytes);
  std::mt19937 rng(seed);
  int newer = 0, leftovers = 0;
  for (int round = 0; round < 30; ++round) {
    SCOPED_TRACE(round);
    killAfter(std::chrono::microseconds(std::uniform_int_distribution<int>(0, maxDelayUs)(rng)), [&] {
      for (int i = 0;; ++i) w.save(file, i % 2 == 0);
    });
    expectOldOrNew(w, file);
    newer += test::readText(file) == w.newBytes;
    const int left = expectOnlyHiddenLeftovers(dir.path(), {w.fileName});
    EXPECT_LE(left, 1);
    leftovers += left;
  }
  std::printf("%s: 30 kills, %d found the new content, %d left a temporary file\n", w.what.c_str(), newer, leftovers);
}

Writer projectWriter() {
  Project oldP = test::makeFullProject(), newP = test::makeFullProject();
  newP.segmentation.iterations = 3;
  newP.part(Part::Body).strokes.push_back({StrokeKind::Foreground, 4.0f, {{2.0f, 2.0f}, {20.0f, 12.0f}}});
  return {"project writer", "fish.fishproj", serializeProject(oldP), serializeProject(newP),
          [oldP, newP](const fs::path& f, bool newer) { saveProject(newer ? newP : oldP, f); },
          [](const fs::path& f) { (void)loadProject(f); }};
}

struct Models {
  FishModel oldM = test::makeHandModel(), newM = test::makeBuiltModel();
  std::string oldBytes, newBytes;
  Models() {
    oldBytes = bytesText(encodeModelGlb(oldM, bodyMesh(oldM), finMeshes(oldM)));
    newBytes = bytesText(encodeModelGlb(newM, bodyMesh(newM), finMeshes(newM)));
  }
};

Writer modelWriter(const Models& m) {
  return {"model writer", "fish.glb", m.oldBytes, m.newBytes,
          [&m](const fs::path& f, bool newer) { saveModel(newer ? m.newM : m.oldM, f); },
          [](const fs::path& f) { (void)loadModel(f); }};
}

TEST(Interrupt, ProjectWriterUnderFileSizeCaps) { interruptUnderCaps(projectWriter()); }
TEST(Interrupt, ProjectWriterKilledAtRandomMoments) { interruptByKills(projectWriter(), 12345, 20000); }
TEST(Interrupt, ModelWriterUnderFileSizeCaps) {
  const Models m;
  interruptUnderCaps(modelWriter(m));
}
TEST(Interrupt, ModelWriterKilledAtRandomMoments) {
  const Models m;
  interruptByKills(modelWriter(m), 777, 60000);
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
  std::set<std::string> files = {"index.json", ".lock"};  // .lock: the database's flock file (issue 8)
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
    std::set<std::string> files = {"index.json", ".lock"};  // .lock: the database's flock file (issue 8)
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
