// `fishmodel db remove` and `fishmodel db rename`, run as child processes: remove then list no longer shows the
// model and its file is gone; rename keeps the bytes under the new name; every refused call leaves the database
// folder byte-identical (index included).
#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "io/io_test_model.h"
#include "io/model_file.h"
#include "io/sha256.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

std::string fileSha(const fs::path& p) {
  const std::string bytes = test::slurp(p);
  return io::sha256Hex(std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

std::vector<std::string> listedNames(const nlohmann::json& list) {
  std::vector<std::string> names;
  for (const nlohmann::json& m : list["models"]) names.push_back(m["name"].get<std::string>());
  return names;
}

class DbCli : public ::testing::Test {
 protected:
  fs::path scratch, db;

  void SetUp() override {
    scratch = test::freshScratch(std::string("db_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    db = scratch / "db";
    // Two different models (the built fish and a finless hand-made one) as a.glb, b.glb and c.glb, added by the CLI.
    const FishModel built = io::test::makeBuiltModel();
    io::saveModel(built, scratch / "fish.glb");
    io::saveModel(io::test::makeHandModel(), scratch / "hand.glb");
    for (const auto& [file, name] : {std::pair{"fish.glb", "a"}, {"hand.glb", "b"}, {"fish.glb", "c"}}) {
      const test::ChildResult r = run({"db", "add", (scratch / file).string(), "--name", name});
      ASSERT_EQ(r.status, 0) << r.err;
    }
  }
  void TearDown() override { fs::remove_all(scratch); }

  test::ChildResult run(std::vector<std::string> args) {
    args.push_back("--db");
    args.push_back(db.string());
    return test::runFishmodel(args, scratch);
  }
  nlohmann::json list() {
    const test::ChildResult r = run({"db", "list"});
    EXPECT_EQ(r.status, 0) << r.err;
    return nlohmann::json::parse(r.out, nullptr, false);
  }
};

TEST_F(DbCli, RemoveThenListNoLongerShowsIt) {
  ASSERT_EQ(listedNames(list()), (std::vector<std::string>{"a", "b", "c"}));
  const test::ChildResult r = run({"db", "remove", "b"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out), (nlohmann::json{{"removed", "b"}, {"models", 2}}));
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_FALSE(fs::exists(db / "b.glb"));
  EXPECT_EQ(listedNames(list()), (std::vector<std::string>{"a", "c"}));
  // The index was rewritten without it (a later run that trusted it would list a missing file).
  EXPECT_EQ(test::slurp(db / "index.json").find("\"b.glb\""), std::string::npos);
  // No temporary file left behind (.lock is the database's lock file, there for good).
  for (const auto& e : fs::directory_iterator(db))
    if (e.path().filename() != ".lock") {
      EXPECT_NE(e.path().filename().string()[0], '.') << e.path();
    }
}

TEST_F(DbCli, RenameKeepsTheBytesUnderTheNewName) {
  const std::string before = fileSha(db / "b.glb");
  const test::ChildResult r = run({"db", "rename", "b", "hand_v2"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out),
            (nlohmann::json{{"renamed", {{"from", "b"}, {"to", "hand_v2"}}}, {"models", 3}}));
  EXPECT_FALSE(fs::exists(db / "b.glb"));
  ASSERT_TRUE(fs::exists(db / "hand_v2.glb"));
  EXPECT_EQ(fileSha(db / "hand_v2.glb"), before);
  const nlohmann::json j = list();
  EXPECT_EQ(listedNames(j), (std::vector<std::string>{"a", "c", "hand_v2"}));
  for (const nlohmann::json& m : j["models"]) EXPECT_FALSE(m["broken"].get<bool>()) << m.dump();
  // The renamed model still loads as the same model.
  EXPECT_NO_THROW(io::loadModel(db / "hand_v2.glb"));
}

TEST_F(DbCli, RefusedCallsLeaveTheFolderByteIdentical) {
  (void)list();  // the index is current
  const test::FolderSnapshot before = test::snapshotFolder(db);
  ASSERT_TRUE(before.count("index.json"));
  struct Case {
    std::vector<std::string> args;
    int status;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {{"db", "rename", "a", "c"}, 64, "a model named \"c\" already exists"},
      {{"db", "rename", "a", "../x"}, 64, "cannot rename to '../x': not a valid model name"},
      {{"db", "rename", "a", ".hidden"}, 64, "not a valid model name"},
      {{"db", "rename", "a", "-x"}, 64, "unknown option '-x'"},
      {{"db", "rename", "a", std::string(65, 'n')}, 64, "not a valid model name"},
      {{"db", "rename", "a", "x.glb/y"}, 64, "not a valid model name"},
      {{"db", "rename", "nope", "fresh"}, 64, "no model named \"nope\" in the database"},
      {{"db", "rename", "a"}, 64, "db rename: missing TO"},
      {{"db", "rename"}, 64, "db rename: missing FROM"},
      {{"db", "rename", "a", "b", "c"}, 64, "unexpected argument 'c'"},
      {{"db", "remove", "nope"}, 64, "no model named \"nope\" in the database"},
      {{"db", "remove", "../a"}, 64, "no model named \"../a\""},
      {{"db", "remove"}, 64, "db remove: missing NAME"},
      {{"db", "remove", "a", "--name", "x"}, 64, "unknown option '--name'"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args[1] + " " + (c.args.size() > 2 ? c.args[2] : ""));
    const test::ChildResult r = run(c.args);
    EXPECT_EQ(r.status, c.status) << r.err;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    test::expectSameFolder(before, test::snapshotFolder(db));
  }
  // A missing database folder: 66, nothing created.
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"db", "remove", "a"}, std::vector<std::string>{"db", "rename", "a", "z"}}) {
    std::vector<std::string> withDb = args;
    withDb.push_back("--db");
    withDb.push_back((scratch / "nowhere").string());
    const test::ChildResult m = test::runFishmodel(withDb, scratch);
    EXPECT_EQ(m.status, 66) << m.err;
    EXPECT_NE(m.err.find("no such model database folder"), std::string::npos) << m.err;
    EXPECT_FALSE(fs::exists(scratch / "nowhere"));
  }
  test::expectSameFolder(before, test::snapshotFolder(db));
}

}  // namespace
