#pragma once
// Helpers for the tests that run the fishmodel executable as a child process: fork + exec without a shell (so a
// signal is seen as a signal, not as the shell's exit status), stdout and stderr captured, no display, a time
// limit; a per-process scratch folder; and byte snapshots of a folder to prove a command changed nothing.
#include <fcntl.h>
#include <pwd.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace fish::test {

struct ChildResult {
  int status = -1;  // exit status, or 128 + signal when the child died of a signal
  int signal = 0;   // the signal that ended it, 0 when it exited
  std::string out, err;
  long maxRssKb = 0;         // the child's peak resident set (getrusage ru_maxrss of the waited child, KiB)
  double wallSeconds = 0.0;  // fork to exit
};

// A fresh folder under the temp dir, unique per test process (ctest runs several at once).
inline std::filesystem::path freshScratch(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("fish_app_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// A fixture with a fresh scratch folder per test (freshScratch, named after the suite and the test), removed after.
class ScratchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ::testing::TestInfo* t = ::testing::UnitTest::GetInstance()->current_test_info();
    scratch = freshScratch(std::string(t->test_suite_name()) + "_" + t->name());
  }
  void TearDown() override {
    std::error_code ec;
    std::filesystem::remove_all(scratch, ec);
  }
  std::filesystem::path scratch;
};

// How runFishmodel starts its child beyond the arguments.
struct ChildOptions {
  bool asNobody = false;     // when running as root, drop to the user "nobody" first (file permissions apply)
  unsigned seconds = 60;     // wall-time limit (SIGALRM, which then shows as signal 14)
  std::filesystem::path cwd;  // working folder of the child (default: the caller's)
  std::string stdoutPath;    // where stdout goes (default: a capture file under scratch, read back into out)
  std::vector<std::pair<int, rlim_t>> limits;  // setrlimit(resource, {v, v}) in the child, e.g. RLIMIT_FSIZE
  std::vector<std::pair<std::string, std::string>> env;  // setenv in the child (an empty value unsets)
};

// A started child (startFishmodel); waitFishmodel collects it. Children started together run concurrently.
struct RunningChild {
  pid_t pid = -1;
  std::filesystem::path out, err;  // capture files ("" for out when ChildOptions::stdoutPath is set)
  std::chrono::steady_clock::time_point t0;
};

// Starts FISHMODEL_EXE with `args`, DISPLAY and WAYLAND_DISPLAY unset, stdin /dev/null, stdout and stderr into files
// under `scratch` named by `tag` (so several children can run at once), as `opt` says.
inline RunningChild startFishmodel(const std::vector<std::string>& args, const std::filesystem::path& scratch,
                                   const ChildOptions& opt, const std::string& tag = "") {
  RunningChild c;
  c.out = opt.stdoutPath.empty() ? scratch / (".child_stdout" + tag) : std::filesystem::path();
  c.err = scratch / (".child_stderr" + tag);
  const std::string outTarget = opt.stdoutPath.empty() ? c.out.string() : opt.stdoutPath;
  std::vector<std::string> argv = {FISHMODEL_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const passwd* nobody = opt.asNobody && ::geteuid() == 0 ? ::getpwnam("nobody") : nullptr;
  c.t0 = std::chrono::steady_clock::now();
  c.pid = ::fork();
  if (c.pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(outTarget.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    const int err = ::open(c.err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (in < 0 || out < 0 || err < 0) ::_exit(120);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::unsetenv("DISPLAY");
    ::unsetenv("WAYLAND_DISPLAY");
    for (const auto& [k, v] : opt.env) {
      if (v.empty())
        ::unsetenv(k.c_str());
      else
        ::setenv(k.c_str(), v.c_str(), 1);
    }
    if (!opt.cwd.empty() && ::chdir(opt.cwd.c_str()) != 0) ::_exit(123);
    if (nobody && (::setgid(nobody->pw_gid) != 0 || ::setuid(nobody->pw_uid) != 0)) ::_exit(121);
    for (const auto& [res, v] : opt.limits) {
      const rlimit rl{v, v};
      if (::setrlimit(res, &rl) != 0) ::_exit(124);
    }
    ::alarm(opt.seconds);
    ::execv(cargv[0], cargv.data());
    ::_exit(122);
  }
  return c;
}

// Waits for a child of startFishmodel; the peak RSS comes from wait4's rusage.
inline ChildResult waitFishmodel(const RunningChild& c) {
  ChildResult r;
  if (c.pid < 0) return r;
  int st = 0;
  rusage ru{};
  if (::wait4(c.pid, &st, 0, &ru) == c.pid) {
    if (WIFEXITED(st)) {
      r.status = WEXITSTATUS(st);
    } else if (WIFSIGNALED(st)) {
      r.signal = WTERMSIG(st);
      r.status = 128 + r.signal;
    }
    r.maxRssKb = ru.ru_maxrss;
  }
  r.wallSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c.t0).count();
  if (!c.out.empty()) r.out = slurp(c.out);
  r.err = slurp(c.err);
  std::error_code ec;
  if (!c.out.empty()) std::filesystem::remove(c.out, ec);
  std::filesystem::remove(c.err, ec);
  return r;
}

// Runs FISHMODEL_EXE with `args` and waits for it (startFishmodel + waitFishmodel).
inline ChildResult runFishmodel(const std::vector<std::string>& args, const std::filesystem::path& scratch,
                                const ChildOptions& opt) {
  return waitFishmodel(startFishmodel(args, scratch, opt));
}

inline ChildResult runFishmodel(const std::vector<std::string>& args, const std::filesystem::path& scratch,
                                bool asNobody = false, unsigned seconds = 60) {
  ChildOptions opt;
  opt.asNobody = asNobody;
  opt.seconds = seconds;
  return runFishmodel(args, scratch, opt);
}

// Every entry below `dir`, by relative path: a file's bytes (or what `fileValue` makes of its path, e.g. a hash
// for large files), "<folder>" for a folder, "<other>" for anything else.
using FolderSnapshot = std::map<std::string, std::string>;
inline FolderSnapshot snapshotFolder(const std::filesystem::path& dir,
                                     const std::function<std::string(const std::filesystem::path&)>& fileValue = slurp) {
  FolderSnapshot s;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != decltype(it)();
       it.increment(ec)) {
    const std::string rel = it->path().lexically_relative(dir).string();  // never follows links
    if (it->is_symlink())
      s[rel] = "<link>";
    else if (it->is_directory())
      s[rel] = "<folder>";
    else if (it->is_regular_file())
      s[rel] = fileValue(it->path());
    else
      s[rel] = "<other>";
  }
  return s;
}

// Expects `after` to hold exactly the entries of `before` with the same bytes, except the relative paths listed in
// `mayChange` (which may differ, appear or vanish).
inline void expectSameFolder(const FolderSnapshot& before, const FolderSnapshot& after,
                             const std::vector<std::string>& mayChange = {}) {
  auto allowed = [&](const std::string& rel) {
    for (const std::string& m : mayChange)
      if (rel == m) return true;
    return false;
  };
  for (const auto& [rel, bytes] : before) {
    if (allowed(rel)) continue;
    const auto it = after.find(rel);
    if (it == after.end()) {
      ADD_FAILURE() << rel << " was removed";
    } else if (it->second != bytes) {
      ADD_FAILURE() << rel << " was changed (" << bytes.size() << " -> " << it->second.size() << " bytes)";
    }
  }
  for (const auto& [rel, bytes] : after)
    if (!allowed(rel) && !before.count(rel)) ADD_FAILURE() << rel << " was created (" << bytes.size() << " bytes)";
}

// Built with AddressSanitizer (tools/sanitize.sh). There a child's peak RSS is not the program's (ASan's shadow
// memory, and a quarantine that keeps up to 256 MiB of freed blocks), and ASan itself reserves terabytes of address
// space and starts threads of its own: memory figures are not checked, and cases that limit the address space or
// the number of processes (asanCannotHonour) are skipped; the normal build checks both.
#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kUnderAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kUnderAsan = true;
#else
inline constexpr bool kUnderAsan = false;
#endif
#else
inline constexpr bool kUnderAsan = false;
#endif

inline bool asanCannotHonour(const std::vector<std::pair<int, rlim_t>>& limits) {
  for (const auto& [resource, value] : limits)
    if (resource == RLIMIT_AS || resource == RLIMIT_DATA || resource == RLIMIT_NPROC) return kUnderAsan;
  return false;
}

// The memory goal of issue 8 for one child: peak RSS <= 50 x the size of its input files + 300 MB, and never over
// 1.5 GB. `inputBytes`: the bytes of every file the command reads. Not checked under ASan (kUnderAsan).
inline void expectPeakRssWithinBudget(const ChildResult& r, std::uint64_t inputBytes) {
  if (kUnderAsan) return;
  const std::uint64_t peak = static_cast<std::uint64_t>(r.maxRssKb) * 1024;
  const std::uint64_t budget = std::min<std::uint64_t>(50 * inputBytes + (std::uint64_t{300} << 20),
                                                       std::uint64_t{1536} << 20);
  EXPECT_LE(peak, budget) << "peak RSS " << (peak >> 20) << " MiB for " << inputBytes << " input bytes";
}

// Total bytes of the regular files below `dir` (links not followed).
inline std::uint64_t folderBytes(const std::filesystem::path& dir) {
  std::uint64_t n = 0;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != decltype(it)(); it.increment(ec))
    if (it->is_regular_file(ec) && !it->is_symlink(ec)) n += it->file_size(ec);
  return n;
}

}  // namespace fish::test
