// Concurrent `fishmodel db` commands on one database folder (issue 8, class 2), run as real child processes
// started together: an add never replaces a model, derived names are unique, an explicit --name has exactly one
// winner, counts are exact and the index matches the folder afterwards; the folder lock makes a waiting command
// wait and gives up with exit 75 after FISHMODEL_LOCK_WAIT. Every assertion is on counts, names and bytes, never
// on timing; each test runs a bounded number of short children.
#include <gtest/gtest.h>

#include <sys/file.h>
#include <sys/wait.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "io/io_test_model.h"
#include "io/model_file.h"
#include "io/sha256.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace fish;

namespace {

constexpr int kRounds = 20;

// prefix + i + suffix (by append: GCC 12 warns falsely on "literal" + std::string&&, its bug 105329 in -Wrestrict).
std::string numbered(const char* prefix, int i, const char* suffix = "") {
  std::string s = prefix;
  s.append(std::to_string(i)).append(suffix);
  return s;
}

// Small valid model files that differ in their bytes (the hand model with another recorded fit error).
std::string variantGlb(int i) {
  FishModel m = io::test::makeHandModel();
  m.fitMaxError = 1000.0 + i;
  const std::vector<std::uint8_t> b = io::encodeModelGlb(m, bodyMesh(m), finMeshes(m));
  return std::string(b.begin(), b.end());
}

// The *.glb files of a database folder (not hidden), name -> bytes.
std::map<std::string, std::string> models(const fs::path& db) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::directory_iterator(db)) {
    const std::string f = e.path().filename().string();
    if (f[0] != '.' && e.path().extension() == ".glb") out[e.path().stem().string()] = test::slurp(e.path());
  }
  return out;
}

// index.json lists exactly the folder's models, with each file's size and SHA-256.
void expectIndexMatchesFolder(const fs::path& db) {
  const json j = json::parse(test::slurp(db / "index.json"), nullptr, false);
  ASSERT_TRUE(j.is_object()) << test::slurp(db / "index.json");
  const std::map<std::string, std::string> files = models(db);
  std::set<std::string> listed;
  for (const json& m : j["models"]) {
    const std::string name = m["name"];
    listed.insert(name);
    const auto it = files.find(name);
    ASSERT_NE(it, files.end()) << "index names " << name << ", not in the folder";
    EXPECT_EQ(m["size"], it->second.size()) << name;
    EXPECT_EQ(m["sha256"], io::sha256Hex(std::string_view(it->second))) << name;
    EXPECT_TRUE(m["error"].is_null()) << name << ": " << m["error"];
  }
  std::set<std::string> names;
  for (const auto& [n, bytes] : files) names.insert(n);
  EXPECT_EQ(listed, names);
}

// Starts every command at once (each its own process), then waits for all.
std::vector<test::ChildResult> runTogether(const std::vector<std::vector<std::string>>& commands,
                                           const fs::path& scratch, const test::ChildOptions& opt = {}) {
  std::vector<test::RunningChild> running;
  for (std::size_t i = 0; i < commands.size(); ++i)
    running.push_back(test::startFishmodel(commands[i], scratch, opt, numbered("_", i)));
  std::vector<test::ChildResult> out;
  for (const test::RunningChild& c : running) out.push_back(test::waitFishmodel(c));
  return out;
}

std::string expectedName(const std::string& stem, int k) { return k == 1 ? stem : numbered((stem + "-").c_str(), k); }

void expectClean(const test::ChildResult& r, std::uint64_t inputBytes) {
  EXPECT_EQ(r.signal, 0) << r.err;
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  test::expectPeakRssWithinBudget(r, inputBytes);
}

using ConcurrentDb = test::ScratchTest;

// 2-4 adds of one file at once: every add succeeds under its own derived name, none is lost or overwritten, the
// reported counts are exactly the numbers after each add in some order.
TEST_F(ConcurrentDb, AddsOfTheSameFileAllLand) {
  const std::string glb = variantGlb(0);
  test::writeBytes(scratch / "fish.glb", glb);
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE(numbered("round ", round));
    const int k = 2 + round % 3;
    const fs::path db = scratch / (numbered("db", round));
    // Odd rounds start with a model already there (copied in by hand, no index yet).
    const int before = round % 2;
    if (before) {
      fs::create_directories(db);
      test::writeBytes(db / "fish.glb", variantGlb(99));
    }
    std::vector<std::vector<std::string>> cmds(k, {"db", "add", (scratch / "fish.glb").string(), "--db", db.string()});
    const std::vector<test::ChildResult> rs = runTogether(cmds, scratch);
    std::set<std::string> names;
    std::multiset<int> counts;
    for (const test::ChildResult& r : rs) {
      expectClean(r, glb.size());
      const json j = json::parse(r.out, nullptr, false);
      ASSERT_TRUE(j.is_object()) << r.out;
      EXPECT_TRUE(names.insert(j["name"].get<std::string>()).second) << "name reported twice: " << j["name"];
      counts.insert(j["models"].get<int>());
    }
    std::set<std::string> wantNames;
    std::multiset<int> wantCounts;
    for (int i = 1; i <= k; ++i) {
      wantNames.insert(expectedName("fish", before + i));
      wantCounts.insert(before + i);
    }
    EXPECT_EQ(names, wantNames);
    EXPECT_EQ(counts, wantCounts);
    const std::map<std::string, std::string> m = models(db);
    ASSERT_EQ(m.size(), std::size_t(before + k));
    for (const std::string& n : wantNames) EXPECT_EQ(m.at(n), glb) << n;
    if (before) {
      EXPECT_EQ(m.at("fish"), variantGlb(99)) << "the model that was there was replaced";
    }
    expectIndexMatchesFolder(db);
  }
}

// Different files with the same stem at once: each lands under its own name with its own bytes.
TEST_F(ConcurrentDb, AddsOfDifferentFilesWithOneStemKeepEachFile) {
  for (int i = 0; i < 4; ++i) {
    fs::create_directories(scratch / (numbered("in", i)));
    test::writeBytes(scratch / (numbered("in", i)) / "fish.glb", variantGlb(i));
  }
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE(numbered("round ", round));
    const int k = 2 + round % 3;
    const fs::path db = scratch / (numbered("db", round));
    std::vector<std::vector<std::string>> cmds;
    for (int i = 0; i < k; ++i)
      cmds.push_back({"db", "add", (scratch / (numbered("in", i)) / "fish.glb").string(), "--db", db.string()});
    const std::vector<test::ChildResult> rs = runTogether(cmds, scratch);
    const std::map<std::string, std::string> m = models(db);
    ASSERT_EQ(m.size(), std::size_t(k));
    std::set<std::string> names, want;
    for (int i = 0; i < k; ++i) {
      expectClean(rs[i], variantGlb(i).size());
      const json j = json::parse(rs[i].out, nullptr, false);
      ASSERT_TRUE(j.is_object()) << rs[i].out;
      const std::string name = j["name"];
      names.insert(name);
      want.insert(expectedName("fish", i + 1));
      ASSERT_TRUE(m.count(name)) << name;
      EXPECT_EQ(m.at(name), variantGlb(i)) << "child " << i << " reported " << name << " but another file is there";
    }
    EXPECT_EQ(names, want);
    expectIndexMatchesFolder(db);
  }
}

// The same explicit --name at once: exactly one add wins; the others exit 64 with one line, nothing replaced.
TEST_F(ConcurrentDb, SameExplicitNameHasExactlyOneWinner) {
  for (int i = 0; i < 4; ++i) test::writeBytes(scratch / (numbered("m", i, ".glb")), variantGlb(i));
  for (int round = 0; round < kRounds; ++round) {
    SCOPED_TRACE(numbered("round ", round));
    const int k = 2 + round % 3;
    const fs::path db = scratch / (numbered("db", round));
    std::vector<std::vector<std::string>> cmds;
    for (int i = 0; i < k; ++i)
      cmds.push_back({"db", "add", (scratch / (numbered("m", i, ".glb"))).string(), "--name", "shared",
                      "--db", db.string()});
    const std::vector<test::ChildResult> rs = runTogether(cmds, scratch);
    int winner = -1, losers = 0;
    for (int i = 0; i < k; ++i) {
      EXPECT_EQ(rs[i].signal, 0);
      if (rs[i].status == 0) {
        EXPECT_EQ(winner, -1) << "two winners";
        winner = i;
        EXPECT_EQ(json::parse(rs[i].out)["models"], 1);
      } else {
        ++losers;
        EXPECT_EQ(rs[i].status, 64) << rs[i].err;
        EXPECT_NE(rs[i].err.find("a model named \"shared\" already exists"), std::string::npos) << rs[i].err;
        EXPECT_EQ(std::count(rs[i].err.begin(), rs[i].err.end(), '\n'), 2) << rs[i].err;  // + the --help hint
        EXPECT_TRUE(rs[i].out.empty());
      }
    }
    ASSERT_NE(winner, -1);
    EXPECT_EQ(losers, k - 1);
    const std::map<std::string, std::string> m = models(db);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m.at("shared"), variantGlb(winner));
    expectIndexMatchesFolder(db);
  }
}

// Adds, removes, renames and a list at once; two of them want the same name. Whatever the order, the folder ends as
// one of the two serial outcomes and the index matches it.
TEST_F(ConcurrentDb, MixedAddRemoveRenameKeepTheIndexConsistent) {
  test::writeBytes(scratch / "x.glb", variantGlb(50));
  test::writeBytes(scratch / "y.glb", variantGlb(51));
  for (int round = 0; round < kRounds / 2; ++round) {
    SCOPED_TRACE(numbered("round ", round));
    const fs::path db = scratch / (numbered("db", round));
    fs::create_directories(db);
    for (int i = 0; i < 6; ++i) test::writeBytes(db / (numbered("r", i, ".glb")), variantGlb(i));
    const std::string d = db.string();
    const std::vector<std::vector<std::string>> cmds = {
        {"db", "add", (scratch / "x.glb").string(), "--db", d},
        {"db", "remove", "r1", "--db", d},
        {"db", "rename", "r2", "moved", "--db", d},
        {"db", "add", (scratch / "y.glb").string(), "--name", "y", "--db", d},
        {"db", "rename", "r4", "y", "--db", d},
        {"db", "remove", "r5", "--db", d},
        {"db", "list", "--db", d}};
    const std::vector<test::ChildResult> rs = runTogether(cmds, scratch);
    for (std::size_t i : {0u, 1u, 2u, 5u, 6u}) {
      EXPECT_EQ(rs[i].status, 0) << i << ": " << rs[i].err;
      EXPECT_TRUE(rs[i].err.empty()) << rs[i].err;
    }
    // Exactly one of "add --name y" and "rename r4 y".
    const bool addWon = rs[3].status == 0;
    EXPECT_NE(addWon, rs[4].status == 0) << rs[3].err << rs[4].err;
    EXPECT_EQ((addWon ? rs[4] : rs[3]).status, 64);
    EXPECT_NE((addWon ? rs[4] : rs[3]).err.find("already exists"), std::string::npos);

    std::map<std::string, std::string> want = {{"r0", variantGlb(0)}, {"r3", variantGlb(3)},
                                               {"moved", variantGlb(2)}, {"x", variantGlb(50)}};
    if (addWon) {
      want["y"] = variantGlb(51);
      want["r4"] = variantGlb(4);
    } else {
      want["y"] = variantGlb(4);
    }
    EXPECT_EQ(models(db), want);
    expectIndexMatchesFolder(db);
    // The list saw a consistent folder: every model it names existed at some point with one of these contents.
    const json list = json::parse(rs[6].out, nullptr, false);
    ASSERT_TRUE(list.is_object()) << rs[6].out;
    for (const json& e : list["models"]) EXPECT_FALSE(e["broken"].get<bool>()) << e;
  }
}

// Holds the database lock in this process (as a running fishmodel would) until released.
class HeldLock {
 public:
  explicit HeldLock(const fs::path& lockFile) {
    m_fd = ::open(lockFile.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    EXPECT_GE(m_fd, 0);
    EXPECT_EQ(::flock(m_fd, LOCK_EX), 0);
  }
  ~HeldLock() { release(); }
  void release() {
    if (m_fd >= 0) ::close(m_fd);
    m_fd = -1;
  }

 private:
  int m_fd = -1;
};

// While another process holds the lock, an add waits (it has not written its model); once released it completes.
TEST_F(ConcurrentDb, AddWaitsForTheLock) {
  const fs::path db = scratch / "db";
  fs::create_directories(db);
  test::writeBytes(scratch / "m.glb", variantGlb(7));
  HeldLock lock(db / ".lock");
  const test::RunningChild child =
      test::startFishmodel({"db", "add", (scratch / "m.glb").string(), "--db", db.string()}, scratch, {});
  // Whenever the child got this far, it cannot have added anything while the lock is held.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  int st = 0;
  EXPECT_EQ(::waitpid(child.pid, &st, WNOHANG), 0) << "the add finished while the lock was held";
  EXPECT_TRUE(models(db).empty());
  lock.release();
  const test::ChildResult r = test::waitFishmodel(child);
  expectClean(r, variantGlb(7).size());
  EXPECT_EQ(models(db), (std::map<std::string, std::string>{{"m", variantGlb(7)}}));
  expectIndexMatchesFolder(db);
}

// A lock not granted within FISHMODEL_LOCK_WAIT seconds: exit 75 with one line, the folder unchanged.
TEST_F(ConcurrentDb, LockNotGrantedInTimeIsExit75) {
  const fs::path db = scratch / "db";
  fs::create_directories(db);
  test::writeBytes(db / "a.glb", variantGlb(1));
  test::writeBytes(scratch / "m.glb", variantGlb(2));
  HeldLock lock(db / ".lock");
  const test::FolderSnapshot before = test::snapshotFolder(db);
  test::ChildOptions opt;
  opt.env = {{"FISHMODEL_LOCK_WAIT", "1"}};
  for (const std::vector<std::string>& cmd : std::vector<std::vector<std::string>>{
           {"db", "add", (scratch / "m.glb").string(), "--db", db.string()},
           {"db", "remove", "a", "--db", db.string()},
           {"db", "rename", "a", "b", "--db", db.string()},
           {"db", "list", "--db", db.string()}}) {
    SCOPED_TRACE(cmd[1]);
    const test::ChildResult r = test::runFishmodel(cmd, scratch, opt);
    EXPECT_EQ(r.signal, 0);
    EXPECT_EQ(r.status, 75) << r.err;
    EXPECT_NE(r.err.find("busy: another fishmodel process holds its lock (waited 1 s)"), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    test::expectSameFolder(before, test::snapshotFolder(db));
  }
}

}  // namespace
