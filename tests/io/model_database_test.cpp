// The model database: add/list/remove/rename, names, the index cache (missing, stale, unparsable), broken files.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/file_util.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "io_test_model.h"
#include "support/test_support.h"

namespace fish::io {
namespace {

namespace fs = std::filesystem;

using fish::test::codeOf;

class ModelDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_root = fs::path(FISH_BINARY_DIR) / "model_database_test" / info->name();
    fs::remove_all(m_root);
    fs::create_directories(m_root / "in");
    model = test::makeBuiltModel();
    sample = m_root / "in" / "my fish.glb";
    saveModel(model, sample);
    FishModel noFins = model;
    noFins.fins.clear();
    plain = m_root / "in" / "plain.glb";
    saveModel(noFins, plain);
  }
  fs::path db() const { return m_root / "db"; }
  static std::string readText(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(f), {});
  }
  static void writeText(const fs::path& p, const std::string& s) {
    std::ofstream f(p, std::ios::binary);
    f << s;
  }
  fs::path m_root, sample, plain;
  FishModel model;
};

TEST_F(ModelDatabaseTest, CreateAddListRemoveRename) {
  EXPECT_EQ(codeOf([&] { ModelDatabase d(db(), false); }), ExitCode::NoInput);
  ModelDatabase d(db());
  EXPECT_TRUE(d.list().empty());
  EXPECT_TRUE(fs::exists(db() / "index.json"));

  EXPECT_EQ(d.add(sample), "my_fish");  // sanitised stem
  EXPECT_EQ(d.add(sample), "my_fish-2");  // derived names get a suffix
  EXPECT_EQ(d.add(plain, "Plain.v1"), "Plain.v1");
  const std::vector<ModelEntry>& l = d.list();
  ASSERT_EQ(l.size(), 3u);
  EXPECT_EQ(l[0].name, "Plain.v1");  // sorted
  EXPECT_EQ(l[1].name, "my_fish");
  EXPECT_TRUE(l[0].fins.empty());
  EXPECT_EQ(l[1].fins.size(), model.fins.size());
  EXPECT_FALSE(l[1].broken);
  EXPECT_EQ(l[1].sha256.size(), 64u);
  EXPECT_EQ(l[1].file, fs::absolute(db() / "my_fish.glb"));
  EXPECT_EQ(d.load("my_fish"), model);

  // The index lists the same.
  const nlohmann::json idx = nlohmann::json::parse(readText(db() / "index.json"));
  EXPECT_EQ(idx["version"], 1);
  ASSERT_EQ(idx["models"].size(), 3u);
  EXPECT_EQ(idx["models"][1]["file"], "my_fish.glb");
  EXPECT_EQ(idx["models"][1]["fins"][0], "dorsal");

  d.rename("my_fish-2", "second");
  EXPECT_TRUE(fs::exists(db() / "second.glb"));
  EXPECT_FALSE(fs::exists(db() / "my_fish-2.glb"));
  EXPECT_EQ(codeOf([&] { d.rename("second", "my_fish"); }), ExitCode::Usage);  // taken
  EXPECT_EQ(codeOf([&] { d.rename("nope", "x"); }), ExitCode::Usage);
  d.remove("second");
  EXPECT_EQ(d.list().size(), 2u);
  EXPECT_EQ(codeOf([&] { d.remove("second"); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { d.load("second"); }), ExitCode::Usage);

  // A blend saved as a new model (the editor's "save blend").
  {
    const std::vector<ModelDatabase::LoadedCanonical> two = d.loadAllCanonical();
    const CanonicalModel mix = blend({&two[0].model, &two[1].model}, {0.5, 0.5});
    EXPECT_EQ(d.addModel(fromCanonical(mix), "mix"), "mix");
    EXPECT_EQ(codeOf([&] { d.addModel(fromCanonical(mix), "mix"); }), ExitCode::Usage);
    ASSERT_EQ(d.list().size(), 3u);
    EXPECT_FALSE(d.list()[0].broken);
    d.remove("mix");
  }
  const std::vector<ModelDatabase::LoadedCanonical> all = d.loadAllCanonical();
  ASSERT_EQ(all.size(), 2u);
  EXPECT_EQ(all[1].name, "my_fish");
  EXPECT_TRUE(all[1].model.fins[0].present);
}

TEST_F(ModelDatabaseTest, NameRules) {
  ModelDatabase d(db());
  d.add(sample, "fish");
  const std::vector<std::string> bads = {"", "a/b", "../x", "..", ".hidden", "-x", "a b", "x\n", std::string(65, 'a')};
  for (const std::string& bad : bads) {
    EXPECT_FALSE(isValidModelName(bad)) << bad;
    EXPECT_EQ(codeOf([&] { d.add(sample, bad.empty() ? std::string("\x01") : bad); }), ExitCode::Usage) << bad;
    EXPECT_EQ(codeOf([&] { d.rename("fish", bad); }), ExitCode::Usage) << bad;
  }
  EXPECT_EQ(codeOf([&] { d.add(sample, "fish"); }), ExitCode::Usage);  // explicit name taken
  EXPECT_TRUE(isValidModelName(std::string(64, 'a')));
  EXPECT_EQ(sanitizeModelName("../../etc/passwd"), "_.._etc_passwd");
  EXPECT_EQ(sanitizeModelName(""), "model");
  EXPECT_EQ(sanitizeModelName("..."), "model");
  EXPECT_EQ(d.list().size(), 1u);
  // A file that is not a model is refused and nothing is added.
  writeText(m_root / "in" / "junk.glb", "not a glb");
  EXPECT_EQ(codeOf([&] { d.add(m_root / "in" / "junk.glb"); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { d.add(m_root / "in" / "missing.glb"); }), ExitCode::NoInput);
  EXPECT_EQ(d.list().size(), 1u);
}

TEST_F(ModelDatabaseTest, StaleIndexIsRebuilt) {
  {
    ModelDatabase d(db());
    d.add(sample, "a");
  }
  // Added outside the tool.
  fs::copy_file(plain, db() / "b.glb");
  {
    ModelDatabase d(db());
    ASSERT_EQ(d.list().size(), 2u);
    EXPECT_EQ(d.list()[1].name, "b");
    // Removed outside the tool, seen by the same instance.
    fs::remove(db() / "a.glb");
    ASSERT_EQ(d.list().size(), 1u);
    EXPECT_EQ(d.list()[0].name, "b");
    // Changed outside the tool: the entry is re-read (new size and fins).
    const std::string before = d.list()[0].sha256;
    fs::copy_file(sample, db() / "b.glb", fs::copy_options::overwrite_existing);
    ASSERT_EQ(d.list().size(), 1u);
    EXPECT_NE(d.list()[0].sha256, before);
    EXPECT_EQ(d.list()[0].fins.size(), model.fins.size());
  }
  // The index on disk was rewritten to match.
  const nlohmann::json idx = nlohmann::json::parse(readText(db() / "index.json"));
  ASSERT_EQ(idx["models"].size(), 1u);
  EXPECT_EQ(idx["models"][0]["name"], "b");
  // Missing index: rebuilt.
  fs::remove(db() / "index.json");
  EXPECT_EQ(ModelDatabase(db()).list().size(), 1u);
  EXPECT_TRUE(fs::exists(db() / "index.json"));
}

TEST_F(ModelDatabaseTest, UnparsableIndexIsRebuilt) {
  {
    ModelDatabase d(db());
    d.add(sample, "a");
  }
  for (const std::string& junk : std::vector<std::string>{"{", "[]", "{\"version\": 2, \"models\": []}",
                                                          "{\"version\": 1, \"models\": [{}]}",
                                                          "{\"version\": 1, \"models\": [{\"name\": \"x\", "
                                                          "\"file\": \"../x.glb\"}]}"}) {
    writeText(db() / "index.json", junk);
    ModelDatabase d(db());
    ASSERT_EQ(d.list().size(), 1u) << junk;
    EXPECT_EQ(d.list()[0].name, "a");
    EXPECT_NO_THROW(nlohmann::json::parse(readText(db() / "index.json"))) << junk;
  }
}

TEST_F(ModelDatabaseTest, BrokenModelIsListedNotFatal) {
  ModelDatabase d(db());
  d.add(sample, "good");
  writeText(db() / "broken.glb", "glTF but not really");
  writeText(db() / "notes.txt", "ignored");
  writeText(db() / ".hidden.glb", "ignored too");
  const std::vector<ModelEntry>& l = d.list();
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].name, "broken");
  EXPECT_TRUE(l[0].broken);
  EXPECT_FALSE(l[0].error.empty());
  EXPECT_EQ(l[0].error.find('\n'), std::string::npos);
  EXPECT_FALSE(l[1].broken);
  EXPECT_EQ(codeOf([&] { d.load("broken"); }), ExitCode::DataErr);
  EXPECT_EQ(d.loadAll().size(), 1u);
  // The broken entry survives a reopen through the index (and its message with it).
  ModelDatabase again(db());
  ASSERT_EQ(again.list().size(), 2u);
  EXPECT_TRUE(again.list()[0].broken);
  EXPECT_EQ(again.list()[0].error, l[0].error);
}

TEST_F(ModelDatabaseTest, DefaultPath) {
  const char* oldXdg = std::getenv("XDG_DATA_HOME");
  const std::string keepXdg = oldXdg ? oldXdg : "";
  setenv("XDG_DATA_HOME", "/tmp/xdg", 1);
  EXPECT_EQ(defaultDatabasePath(), fs::path("/tmp/xdg/fishmodel/models"));
  setenv("XDG_DATA_HOME", "relative", 1);  // not absolute: ignored (XDG base directory spec)
  const char* home = std::getenv("HOME");
  if (home) {
    EXPECT_EQ(defaultDatabasePath(), fs::path(home) / ".local/share/fishmodel/models");
  }
  if (oldXdg)
    setenv("XDG_DATA_HOME", keepXdg.c_str(), 1);
  else
    unsetenv("XDG_DATA_HOME");
}

// Issue 8, class 7: size and mtime are not enough. A model replaced in place by other bytes of the same size, its
// mtime put back, is re-read (its ctime changed); the same bytes rewritten keep their entry (the hash matches).
TEST_F(ModelDatabaseTest, InPlaceReplacementWithTheOldMtimeIsDetected) {
  {
    ModelDatabase d(db());
    d.add(sample, "a");
    d.add(plain, "b");
  }
  auto rewrite = [&](const fs::path& p, const std::string& bytes) {
    struct stat st {};
    ASSERT_EQ(::stat(p.c_str(), &st), 0);
    writeText(p, bytes);
    const timespec times[2] = {st.st_atim, st.st_mtim};
    ASSERT_EQ(::utimensat(AT_FDCWD, p.c_str(), times, 0), 0);
  };
  const std::string aBytes = readText(db() / "a.glb");
  std::this_thread::sleep_for(std::chrono::milliseconds(20));  // a ctime the index cannot already hold
  rewrite(db() / "a.glb", aBytes);
  rewrite(db() / "b.glb", std::string(fs::file_size(db() / "b.glb"), 'x'));
  ModelDatabase d(db());
  const std::vector<ModelEntry>& l = d.list();
  ASSERT_EQ(l.size(), 2u);
  EXPECT_FALSE(l[0].broken) << l[0].error;
  EXPECT_EQ(l[0].fins.size(), model.fins.size());
  EXPECT_TRUE(l[1].broken);
  EXPECT_FALSE(l[1].unreadable);
  // The index now holds the new ctime, so a second open trusts it again.
  const nlohmann::json idx = nlohmann::json::parse(readText(db() / "index.json"));
  struct stat st {};
  ASSERT_EQ(::stat((db() / "b.glb").c_str(), &st), 0);
  EXPECT_EQ(idx["models"][1]["ctime_ns"], std::int64_t(st.st_ctim.tv_sec) * 1000000000 + st.st_ctim.tv_nsec);
  EXPECT_EQ(idx["models"][1]["inode"], std::uint64_t(st.st_ino));
  EXPECT_TRUE(idx["models"][1]["error"].is_string());
}

// An index of an earlier version (no ctime_ns, inode, unreadable) is taken, re-hashed once and rewritten.
TEST_F(ModelDatabaseTest, IndexWithoutCtimeFieldsIsUpgraded) {
  {
    ModelDatabase d(db());
    d.add(sample, "a");
  }
  nlohmann::json idx = nlohmann::json::parse(readText(db() / "index.json"));
  for (nlohmann::json& m : idx["models"]) {
    m.erase("ctime_ns");
    m.erase("inode");
    m.erase("unreadable");
  }
  writeText(db() / "index.json", idx.dump());
  ModelDatabase d(db());
  ASSERT_EQ(d.list().size(), 1u);
  EXPECT_FALSE(d.list()[0].broken);
  EXPECT_TRUE(nlohmann::json::parse(readText(db() / "index.json"))["models"][0].contains("ctime_ns"));
}

// An unreadable model is listed broken (and again readable, fine). Root reads everything: skipped there (the CLI
// catalogue runs this case as "nobody").
TEST_F(ModelDatabaseTest, UnreadableModelIsListedBroken) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads files without permission; bad_input_tests covers this as nobody";
  ModelDatabase d(db());
  d.add(sample, "a");
  fs::permissions(db() / "a.glb", fs::perms::none);
  ASSERT_EQ(d.list().size(), 1u);
  EXPECT_TRUE(d.list()[0].broken);
  EXPECT_TRUE(d.list()[0].unreadable);
  fs::permissions(db() / "a.glb", fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_FALSE(ModelDatabase(db()).list()[0].broken);
}

// Issue 8, class 14: a file whose name is not printable UTF-8 is not a model of the database, and nothing throws.
TEST_F(ModelDatabaseTest, NamesThatAreNotUtf8AreSkipped) {
  ModelDatabase d(db());
  d.add(sample, "a");
  fs::copy_file(sample, db() / "\xff\xfe.glb");
  fs::copy_file(sample, db() / "tab\there.glb");
  fs::copy_file(sample, db() / "caf\xc3\xa9.glb");  // valid UTF-8: listed
  const std::vector<ModelEntry>& l = d.list();
  ASSERT_EQ(l.size(), 2u);
  EXPECT_EQ(l[0].name, "a");
  EXPECT_EQ(l[1].name, "caf\xc3\xa9");
  EXPECT_EQ(d.loadAll().size(), 2u);
  EXPECT_NO_THROW(nlohmann::json::parse(readText(db() / "index.json")));
}

TEST(PrintableUtf8, AcceptsTextAndRefusesBrokenSequencesAndControls) {
  EXPECT_TRUE(isPrintableUtf8("fish-2.glb"));
  EXPECT_TRUE(isPrintableUtf8("caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x90\x9f"));  // é € 🐟
  for (const std::string& bad : {std::string("\xff"), std::string("\xc3"), std::string("\xc0\xaf"),
                                std::string("\xed\xa0\x80"), std::string("\xf4\x90\x80\x80"), std::string("a\nb"),
                                std::string("\x7f"), std::string("\x80")})
    EXPECT_FALSE(isPrintableUtf8(bad)) << nlohmann::json(bad).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// The lock file: a folder in its place refuses changes (CantCreate) but still lets the database be read.
TEST_F(ModelDatabaseTest, LockFileThatIsAFolderRefusesChangesOnly) {
  {
    ModelDatabase d(db());
    d.add(sample, "a");
  }
  fs::remove(db() / ".lock");
  fs::create_directory(db() / ".lock");
  ModelDatabase d(db());
  EXPECT_EQ(d.list().size(), 1u);
  fish::test::expectError([&] { d.add(plain, "b"); }, ExitCode::CantCreate, "cannot lock: it is a folder");
  fish::test::expectError([&] { d.remove("a"); }, ExitCode::CantCreate, "cannot lock: it is a folder");
  EXPECT_EQ(d.list().size(), 1u);
}

// entries() is the database as the last operation left it; add never replaces a file put there by hand.
TEST_F(ModelDatabaseTest, AddNeverReplacesAndEntriesAreTheCommittedState) {
  ModelDatabase d(db());
  writeText(db() / "model.glb", "someone else's file");
  EXPECT_EQ(d.addModel(model, ""), "model-2");
  EXPECT_EQ(readText(db() / "model.glb"), "someone else's file");
  EXPECT_EQ(d.entries().size(), 2u);
  fish::test::expectError([&] { d.addModel(model, "model"); }, ExitCode::Usage, "already exists");
}

}  // namespace
}  // namespace fish::io
