#include "io/atomic_file.h"
#include "support/test_support.h"

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"
#include "io_test_util.h"

namespace fish::io {
namespace {

using test::listDir;
using test::readText;
using test::ScratchDir;
using test::writeText;

// Expects `f` to throw fish::Error with `code` and a one-line message containing each of `parts`.
using fish::test::expectError;

TEST(AtomicFile, CreatesFileWithContentAndMode0644) {
  ScratchDir dir;
  mode_t old = ::umask(022);
  writeFileAtomic(dir / "a.txt", std::string_view("hello"));
  ::umask(old);
  EXPECT_EQ(readText(dir / "a.txt"), "hello");
  struct stat st {};
  ASSERT_EQ(::stat((dir / "a.txt").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"a.txt"});
}

TEST(AtomicFile, ReplacesExistingFileAndLeavesNoTemporary) {
  ScratchDir dir;
  writeText(dir / "a.bin", std::string(10000, 'x'));
  std::vector<std::uint8_t> bytes = {0, 1, 2, 255, 0, 7};
  writeFileAtomic(dir / "a.bin", bytes);
  std::string got = readText(dir / "a.bin");
  EXPECT_EQ(got, std::string(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"a.bin"});
}

TEST(AtomicFile, EmptyContentAndRelativePath) {
  ScratchDir dir;
  auto cwd = std::filesystem::current_path();
  std::filesystem::current_path(dir.path());
  writeFileAtomic("empty", std::string_view());
  std::filesystem::current_path(cwd);
  EXPECT_TRUE(std::filesystem::is_regular_file(dir / "empty"));
  EXPECT_EQ(std::filesystem::file_size(dir / "empty"), 0u);
}

TEST(AtomicFile, LargeContentIsWrittenCompletely) {
  ScratchDir dir;
  std::string big(20 << 20, '\0');
  for (std::size_t i = 0; i < big.size(); ++i) big[i] = static_cast<char>(i * 2654435761u >> 13);
  writeFileAtomic(dir / "big", big);
  EXPECT_EQ(readText(dir / "big"), big);
}

TEST(AtomicFile, MissingFolderIsCantCreate) {
  ScratchDir dir;
  expectError([&] { writeFileAtomic(dir / "nope" / "a.txt", std::string_view("x")); }, ExitCode::CantCreate,
              {(dir / "nope" / "a.txt").string(), std::strerror(ENOENT)});
  EXPECT_TRUE(listDir(dir.path()).empty());
}

TEST(AtomicFile, ParentIsRegularFileIsCantCreate) {
  ScratchDir dir;
  writeText(dir / "file", "keep");
  expectError([&] { writeFileAtomic(dir / "file" / "a.txt", std::string_view("x")); }, ExitCode::CantCreate,
              {(dir / "file" / "a.txt").string(), "not a folder", std::strerror(ENOTDIR)});
  EXPECT_EQ(readText(dir / "file"), "keep");
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"file"});
}

TEST(AtomicFile, DestinationIsFolderIsCantCreate) {
  ScratchDir dir;
  std::filesystem::create_directory(dir / "sub");
  writeText(dir / "sub" / "inside", "keep");
  expectError([&] { writeFileAtomic(dir / "sub", std::string_view("x")); }, ExitCode::CantCreate,
              {(dir / "sub").string(), "is a folder", std::strerror(EISDIR)});
  EXPECT_EQ(readText(dir / "sub" / "inside"), "keep");
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"sub"});
}

TEST(AtomicFile, UnwritableFolderIsCantCreate) {
  if (::geteuid() == 0) GTEST_SKIP() << "root ignores folder permissions; the file-size-limit test covers failures";
  ScratchDir dir;
  std::filesystem::create_directory(dir / "ro");
  writeText(dir / "ro" / "a.txt", "old");
  std::filesystem::permissions(dir / "ro", std::filesystem::perms::owner_read | std::filesystem::perms::owner_exec);
  expectError([&] { writeFileAtomic(dir / "ro" / "a.txt", std::string_view("new")); }, ExitCode::CantCreate,
              {(dir / "ro" / "a.txt").string(), std::strerror(EACCES)});
  std::filesystem::permissions(dir / "ro", std::filesystem::perms::owner_all);
  EXPECT_EQ(readText(dir / "ro" / "a.txt"), "old");
  EXPECT_EQ(listDir(dir / "ro"), std::set<std::string>{"a.txt"});
}

// A write that fails part way (EFBIG after a short write, as ENOSPC would) must leave the old file as it was and
// remove the temporary file.
TEST(AtomicFile, FailedWriteKeepsOldFileAndRemovesTemporary) {
  ScratchDir dir;
  const std::string old = "old content";
  writeText(dir / "a.txt", old);
  const std::filesystem::path target = dir / "a.txt";
  int rc = test::runWithFileSizeLimit(4096, [&] {
    try {
      writeFileAtomic(target, std::string(100000, 'n'));
      return 1;  // should have failed
    } catch (const Error& e) {
      std::string msg = e.what();
      if (e.code() != ExitCode::IoErr) return 2;
      if (msg.find(target.string()) == std::string::npos) return 3;
      if (msg.find(std::strerror(EFBIG)) == std::string::npos) return 4;
      if (msg.find('\n') != std::string::npos) return 5;
      return 0;
    }
  });
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(readText(target), old);
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"a.txt"});
}

// Writers racing on one destination: every one succeeds, the result is one writer's complete content, and no
// temporary file is left (names are unique per call, not per process).
TEST(AtomicFile, ConcurrentWritersNeverMix) {
  ScratchDir dir;
  const std::filesystem::path target = dir / "shared.txt";
  constexpr int k_threads = 8;
  std::vector<std::string> contents;
  for (int t = 0; t < k_threads; ++t) contents.push_back(std::string(50000 + t, static_cast<char>('a' + t)));
  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  for (int t = 0; t < k_threads; ++t)
    threads.emplace_back([&, t] {
      for (int i = 0; i < 5; ++i) {
        try {
          writeFileAtomic(target, contents[t]);
        } catch (...) {
          ++failures;
        }
      }
    });
  for (auto& th : threads) th.join();
  EXPECT_EQ(failures.load(), 0);
  std::string got = readText(target);
  EXPECT_NE(std::find(contents.begin(), contents.end(), got), contents.end());
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"shared.txt"});
}

}  // namespace
}  // namespace fish::io

namespace fish::io {
namespace {

// A pid no process has: a child that has exited and been reaped.
pid_t deadPid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return pid;
}

// A writer killed mid-save leaves ".<name>.tmp-<pid>-..."; the next save of that name removes it, and only it.
TEST(AtomicFile, NextSaveRemovesTemporariesOfDeadWriters) {
  test::ScratchDir dir;
  const pid_t dead = deadPid();
  const std::string deadTemp = ".fish.glb.tmp-" + std::to_string(dead) + "-3-deadbeef";
  const std::string liveTemp = ".fish.glb.tmp-" + std::to_string(::getppid()) + "-1-00000000";  // a live process
  const std::string otherName = ".other.glb.tmp-" + std::to_string(dead) + "-1-00000000";       // another file's
  const std::string odd = ".fish.glb.tmp-notapid";
  const std::string youngTemp = ".fish.glb.tmp-" + std::to_string(dead) + "-4-00000001";  // dead pid, written now
  for (const std::string& n : {deadTemp, liveTemp, otherName, odd, youngTemp}) {
    writeFileAtomic(dir / n, "partial");
    if (n != youngTemp)
      std::filesystem::last_write_time(dir / n, std::filesystem::file_time_type::clock::now() - std::chrono::hours(1));
  }
  writeFileAtomic(dir / "fish.glb", "new content");
  EXPECT_FALSE(std::filesystem::exists(dir / deadTemp));
  EXPECT_TRUE(std::filesystem::exists(dir / liveTemp));
  EXPECT_TRUE(std::filesystem::exists(dir / otherName));
  EXPECT_TRUE(std::filesystem::exists(dir / odd));
  EXPECT_TRUE(std::filesystem::exists(dir / youngTemp)) << "a recent temporary may be a writer in another namespace";
  EXPECT_EQ(fish::test::slurp(dir / "fish.glb"), "new content");
  EXPECT_EQ(removeStaleTemps(dir.path(), "other.glb"), 1u);
  EXPECT_EQ(removeStaleTemps(dir.path(), "other.glb"), 0u);
}

// An existing destination that is not a regular file (FIFO, socket, device) is never replaced (issue 8, class 5).
TEST(AtomicFile, NonRegularDestinationIsRefusedAndKept) {
  ScratchDir dir;
  ASSERT_EQ(::mkfifo((dir / "fifo").c_str(), 0644), 0);
  expectError([&] { writeFileAtomic(dir / "fifo", std::string_view("x")); }, ExitCode::CantCreate,
              {(dir / "fifo").string(), "exists and is not a regular file"});
  struct stat st {};
  ASSERT_EQ(::lstat((dir / "fifo").c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  expectError([&] { checkOutputFile(dir / "fifo"); }, ExitCode::CantCreate, "exists and is not a regular file");
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"fifo"});
}

// A link is followed: its target gets the new bytes (atomically, in the target's folder) and the link stays.
TEST(AtomicFile, SymbolicLinkDestinationReplacesItsTarget) {
  ScratchDir dir;
  std::filesystem::create_directory(dir / "real");
  writeText(dir / "real" / "v1.txt", "old");
  std::filesystem::create_symlink("real/v1.txt", dir / "latest.txt");
  std::filesystem::create_symlink("latest.txt", dir / "chain.txt");
  writeFileAtomic(dir / "chain.txt", std::string_view("new"));
  EXPECT_EQ(readText(dir / "real" / "v1.txt"), "new");
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "latest.txt"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "chain.txt"));
  EXPECT_EQ(listDir(dir / "real"), std::set<std::string>{"v1.txt"});
  EXPECT_EQ(checkOutputFile(dir / "chain.txt"), std::filesystem::canonical(dir / "real" / "v1.txt"));
  // Dangling and looping links are refused, left as they are.
  std::filesystem::create_symlink("missing/file", dir / "dangling");
  expectError([&] { writeFileAtomic(dir / "dangling", std::string_view("x")); }, ExitCode::CantCreate,
              {"symbolic link to a missing file"});
  std::filesystem::create_symlink("loop2", dir / "loop1");
  std::filesystem::create_symlink("loop1", dir / "loop2");
  expectError([&] { writeFileAtomic(dir / "loop1", std::string_view("x")); }, ExitCode::CantCreate,
              {"symbolic link loop", std::strerror(ELOOP)});
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "dangling"));
  EXPECT_TRUE(std::filesystem::is_symlink(dir / "loop1"));
}

TEST(AtomicFile, NameTooLongIsCantCreate) {
  ScratchDir dir;
  expectError([&] { writeFileAtomic(dir / std::string(300, 'n'), std::string_view("x")); }, ExitCode::CantCreate,
              {"name too long", std::strerror(ENAMETOOLONG)});
  EXPECT_TRUE(listDir(dir.path()).empty());
}

// No-replace writes: a taken name (file, link, even dangling) is left alone and false returned, no temporary left.
TEST(AtomicFile, NoReplaceNeverReplaces) {
  ScratchDir dir;
  const std::string_view text = "new";
  const auto span = std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
  EXPECT_TRUE(writeFileAtomicNoReplace(dir / "a", span));
  EXPECT_EQ(readText(dir / "a"), "new");
  writeText(dir / "b", "old");
  EXPECT_FALSE(writeFileAtomicNoReplace(dir / "b", span));
  EXPECT_EQ(readText(dir / "b"), "old");
  std::filesystem::create_symlink("nowhere", dir / "c");
  EXPECT_FALSE(writeFileAtomicNoReplace(dir / "c", span));
  EXPECT_EQ(listDir(dir.path()), (std::set<std::string>{"a", "b", "c"}));
}

// Both paths of renameNoReplace: the flag, and link()+unlink() (what runs where the file system refuses the flag).
TEST(AtomicFile, RenameNoReplaceByFlagAndByLink) {
  ScratchDir dir;
  for (auto rename : {&renameNoReplace, &detail::renameNoReplaceByLink}) {
    writeText(dir / "from", "moving");
    writeText(dir / "taken", "kept");
    EXPECT_EQ(rename(dir / "from", dir / "taken"), EEXIST);
    EXPECT_EQ(readText(dir / "taken"), "kept");
    EXPECT_EQ(readText(dir / "from"), "moving");
    EXPECT_EQ(rename(dir / "from", dir / "free"), 0);
    EXPECT_EQ(readText(dir / "free"), "moving");
    EXPECT_EQ(listDir(dir.path()), (std::set<std::string>{"free", "taken"}));
    std::filesystem::remove(dir / "free");
    std::filesystem::remove(dir / "taken");
  }
}

// Writers racing for one name with no-replace: exactly one wins, the others see it taken.
TEST(AtomicFile, NoReplaceRaceHasOneWinner) {
  ScratchDir dir;
  constexpr int kThreads = 8;
  std::atomic<int> wins{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i)
    threads.emplace_back([&, i] {
      const std::string text = "writer " + std::to_string(i);
      const auto span = std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size());
      if (writeFileAtomicNoReplace(dir / "one", span)) ++wins;
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(wins.load(), 1);
  EXPECT_EQ(readText(dir / "one").rfind("writer ", 0), 0u);
  EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"one"});
}

}  // namespace
}  // namespace fish::io
