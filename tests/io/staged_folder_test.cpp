// io::writeFilesTogether (staged_folder.h): a failure injected at every step of the commit leaves the destination
// exactly as it was; the hard-link-less path; a failure while undoing keeps the old versions and says where.
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"
#include "io/staged_folder.h"
#include "io_test_util.h"
#include "support/test_support.h"

namespace fish::io {
namespace {

using test::listDir;
using test::readText;
using test::ScratchDir;
using test::writeText;
using fish::test::expectError;

std::vector<std::uint8_t> bytes(const std::string& s) { return {s.begin(), s.end()}; }

// name -> content of every entry (hidden ones included; "<folder>" for folders).
std::map<std::string, std::string> contents(const std::filesystem::path& dir) {
  std::map<std::string, std::string> m;
  for (const std::string& n : listDir(dir))
    m[n] = std::filesystem::is_directory(dir / n) ? "<folder>" : readText(dir / n);
  return m;
}

const std::vector<StagedFile> kNew = {{"a.png", bytes("new a")}, {"b.png", bytes("new b")}, {"c.json", bytes("new c")}};

void writeOld(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  writeText(dir / "a.png", "old a");
  writeText(dir / "b.png", "old b");
  writeText(dir / "notes.txt", "mine");
}

// A hook failing one (step, name) with `err`.
CommitFaultHook failAt(std::string step, std::string name, int err = EIO) {
  return [=](const std::string& s, const std::string& n) { return s == step && n == name ? err : 0; };
}

TEST(StagedFolder, WritesIntoANewFolderInOneRename) {
  ScratchDir dir;
  writeFilesTogether(dir / "out", kNew);
  EXPECT_EQ(contents(dir / "out"),
            (std::map<std::string, std::string>{{"a.png", "new a"}, {"b.png", "new b"}, {"c.json", "new c"}}));
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"out"});  // no stage left beside it
  struct stat st {};
  ASSERT_EQ(::stat((dir / "out").c_str(), &st), 0);
  const mode_t mask = ::umask(0);
  ::umask(mask);
  EXPECT_EQ(st.st_mode & 0777, 0777 & ~mask);  // as mkdir would make it, not mkdtemp's 0700
}

TEST(StagedFolder, ReplacesOldFilesAndKeepsOthers) {
  ScratchDir dir;
  writeOld(dir / "out");
  writeFilesTogether(dir / "out", kNew);
  EXPECT_EQ(contents(dir / "out"), (std::map<std::string, std::string>{
                                       {"a.png", "new a"}, {"b.png", "new b"}, {"c.json", "new c"}, {"notes.txt", "mine"}}));
}

// Every step of the move phase, failed in turn: the folder holds exactly its old entries with their old bytes.
TEST(StagedFolder, AFailureAtAnyStepLeavesTheFolderAsItWas) {
  for (const std::string step : {"backup", "link", "move"})
    for (const StagedFile& f : kNew) {
      if (step != "move" && f.name == "c.json") continue;  // no old c.json: nothing to keep aside
      SCOPED_TRACE(step + " " + f.name);
      ScratchDir dir;
      writeOld(dir / "out");
      const auto before = contents(dir / "out");
      expectError([&] { writeFilesTogether(dir / "out", kNew, failAt(step, f.name)); }, ExitCode::IoErr,
                            "the folder is as it was");
      EXPECT_EQ(contents(dir / "out"), before);
    }
}

// Where hard links are refused (EPERM from link), old files are moved aside instead: the result is the same.
TEST(StagedFolder, WithoutHardLinksOldFilesAreMovedAside) {
  ScratchDir dir;
  writeOld(dir / "out");
  const CommitFaultHook noLinks = [](const std::string& s, const std::string&) { return s == "link" ? EPERM : 0; };
  writeFilesTogether(dir / "out", kNew, noLinks);
  EXPECT_EQ(contents(dir / "out"), (std::map<std::string, std::string>{
                                       {"a.png", "new a"}, {"b.png", "new b"}, {"c.json", "new c"}, {"notes.txt", "mine"}}));
  // And a later failure puts the moved-aside files back.
  ScratchDir dir2;
  writeOld(dir2 / "out");
  const auto before = contents(dir2 / "out");
  const CommitFaultHook noLinksThenFail = [](const std::string& s, const std::string& n) {
    return s == "link" ? EPERM : s == "move" && n == "c.json" ? ENOSPC : 0;
  };
  expectError([&] { writeFilesTogether(dir2 / "out", kNew, noLinksThenFail); }, ExitCode::IoErr,
                        std::strerror(ENOSPC));
  EXPECT_EQ(contents(dir2 / "out"), before);
}

// Putting an old version back fails too: the stage is kept, the message names it, the old bytes are there.
TEST(StagedFolder, AFailedUndoKeepsTheOldVersionsAndSaysWhere) {
  ScratchDir dir;
  writeOld(dir / "out");
  const CommitFaultHook hook = [](const std::string& s, const std::string& n) {
    return (s == "move" && n == "c.json") || (s == "restore" && n == "a.png") ? EIO : 0;
  };
  std::string msg;
  try {
    writeFilesTogether(dir / "out", kNew, hook);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    msg = e.what();
    EXPECT_EQ(e.code(), ExitCode::IoErr);
  }
  EXPECT_NE(msg.find("the old a.png could not be put back and is kept in "), std::string::npos) << msg;
  const std::string kept = msg.substr(msg.find("kept in ") + 8);
  EXPECT_EQ(readText(std::filesystem::path(kept) / "a.png"), "old a");
  EXPECT_EQ(readText(dir / "out" / "b.png"), "old b");  // undone
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "c.json"));
}

TEST(StagedFolder, ANewFolderThatCannotBeRenamedIntoPlaceLeavesNothing) {
  ScratchDir dir;
  expectError([&] { writeFilesTogether(dir / "x" / "y" / "out", kNew, failAt("rename-folder", "out")); },
                        ExitCode::IoErr, "moving the stage into place failed");
  EXPECT_TRUE(listDir(dir.path()).empty());  // the stage and the parents made for it are gone
}

// Another run makes the folder between our stage and our rename: our files are moved into it one by one.
TEST(StagedFolder, AFolderMadeMeanwhileIsJoined) {
  ScratchDir dir;
  const auto out = dir / "out";
  const CommitFaultHook race = [&](const std::string& s, const std::string&) {
    if (s != "rename-folder") return 0;
    writeOld(out);  // the other run wins the rename
    return 0;
  };
  writeFilesTogether(out, kNew, race);
  EXPECT_EQ(contents(out), (std::map<std::string, std::string>{
                               {"a.png", "new a"}, {"b.png", "new b"}, {"c.json", "new c"}, {"notes.txt", "mine"}}));
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"out"});
}

TEST(StagedFolder, OutputNamesThatAreNotRegularFilesAreRefusedBeforeWriting) {
  ScratchDir dir;
  writeOld(dir / "out");
  std::filesystem::create_directory(dir / "out" / "c.json");
  const auto before = contents(dir / "out");
  expectError([&] { writeFilesTogether(dir / "out", kNew); }, ExitCode::CantCreate,
                        "c.json exists and is not a regular file");
  EXPECT_EQ(contents(dir / "out"), before);
  std::filesystem::create_symlink("missing", dir / "link");
  expectError([&] { writeFilesTogether(dir / "link", kNew); }, ExitCode::CantCreate,
                        "is a symbolic link to a missing folder");
}

}  // namespace
}  // namespace fish::io
