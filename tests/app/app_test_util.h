#pragma once
// Helpers for the tests that run the fishmodel executable as a child process: fork + exec without a shell (so a
// signal is seen as a signal, not as the shell's exit status), stdout and stderr captured, no display, a time
// limit; a per-process scratch folder; and byte snapshots of a folder to prove a command changed nothing.
#include <fcntl.h>
#include <pwd.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "support/test_support.h"

namespace fish::test {

struct ChildResult {
  int status = -1;  // exit status, or 128 + signal when the child died of a signal
  int signal = 0;   // the signal that ended it, 0 when it exited
  std::string out, err;
};

// A fresh folder under the temp dir, unique per test process (ctest runs several at once).
inline std::filesystem::path freshScratch(const std::string& name) {
  const std::filesystem::path d =
      std::filesystem::temp_directory_path() / ("fish_app_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Runs FISHMODEL_EXE with `args`, DISPLAY and WAYLAND_DISPLAY unset, stdin /dev/null, stdout and stderr into files
// under `scratch` (read back and removed), at most `seconds` of wall time (SIGALRM). With `asNobody` and when
// running as root, the child drops to the user "nobody" first (so file permissions apply to it).
inline ChildResult runFishmodel(const std::vector<std::string>& args, const std::filesystem::path& scratch,
                                bool asNobody = false, unsigned seconds = 60) {
  const std::filesystem::path o = scratch / ".child_stdout", e = scratch / ".child_stderr";
  std::vector<std::string> argv = {FISHMODEL_EXE};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (std::string& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const passwd* nobody = asNobody && ::geteuid() == 0 ? ::getpwnam("nobody") : nullptr;
  const pid_t pid = ::fork();
  if (pid < 0) return {};
  if (pid == 0) {
    const int in = ::open("/dev/null", O_RDONLY);
    const int out = ::open(o.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    const int err = ::open(e.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
    if (in < 0 || out < 0 || err < 0) ::_exit(120);
    ::dup2(in, 0);
    ::dup2(out, 1);
    ::dup2(err, 2);
    ::unsetenv("DISPLAY");
    ::unsetenv("WAYLAND_DISPLAY");
    if (nobody && (::setgid(nobody->pw_gid) != 0 || ::setuid(nobody->pw_uid) != 0)) ::_exit(121);
    ::alarm(seconds);
    ::execv(cargv[0], cargv.data());
    ::_exit(122);
  }
  int st = 0;
  ChildResult r;
  if (::waitpid(pid, &st, 0) == pid) {
    if (WIFEXITED(st)) {
      r.status = WEXITSTATUS(st);
    } else if (WIFSIGNALED(st)) {
      r.signal = WTERMSIG(st);
      r.status = 128 + r.signal;
    }
  }
  r.out = slurp(o);
  r.err = slurp(e);
  std::error_code ec;
  std::filesystem::remove(o, ec);
  std::filesystem::remove(e, ec);
  return r;
}

// Every entry below `dir`, by relative path: a file's bytes, "<folder>" for a folder, "<other>" for anything else.
using FolderSnapshot = std::map<std::string, std::string>;
inline FolderSnapshot snapshotFolder(const std::filesystem::path& dir) {
  FolderSnapshot s;
  std::error_code ec;
  for (auto it = std::filesystem::recursive_directory_iterator(dir, ec); !ec && it != decltype(it)();
       it.increment(ec)) {
    const std::string rel = std::filesystem::relative(it->path(), dir).string();
    if (it->is_symlink())
      s[rel] = "<link>";
    else if (it->is_directory())
      s[rel] = "<folder>";
    else if (it->is_regular_file())
      s[rel] = slurp(it->path());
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

}  // namespace fish::test
