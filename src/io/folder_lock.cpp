#include "folder_lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <thread>

#include "geom/error.h"
#include "io/file_util.h"

namespace fish::io {

namespace {

// flock(LOCK_NB) until it is ours or the wait is over (polling keeps the wait bounded without signals).
void lockOrThrow(int fd, FolderLock::Mode mode, const std::filesystem::path& shown) {
  const int op = (mode == FolderLock::Mode::Exclusive ? LOCK_EX : LOCK_SH) | LOCK_NB;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(lockWaitSeconds());
  auto pause = std::chrono::milliseconds(1);
  for (;;) {
    if (::flock(fd, op) == 0) return;
    const int err = errno;
    if (err == EINTR) continue;
    if (err != EWOULDBLOCK) {
      // No locks on this file system (some network mounts): nothing to serialise with.
      if (err == ENOLCK || err == EOPNOTSUPP || err == EINVAL) return;
      ::close(fd);
      throw Error(ExitCode::IoErr, displayPath(shown) + ": cannot lock: " + std::strerror(err));
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      ::close(fd);
      throw Error(ExitCode::Cancelled, displayPath(shown) + ": busy: another fishmodel process holds its lock (waited " +
                                           std::to_string(lockWaitSeconds()) + " s); try again");
    }
    std::this_thread::sleep_for(pause);
    pause = std::min(pause * 2, std::chrono::milliseconds(50));
  }
}

}  // namespace

FolderLock& FolderLock::operator=(FolderLock&& other) noexcept {
  if (this != &other) {
    if (m_fd >= 0) ::close(m_fd);
    m_fd = other.m_fd;
    other.m_fd = -1;
  }
  return *this;
}

FolderLock::~FolderLock() {
  if (m_fd >= 0) ::close(m_fd);  // releases the flock
}

int lockWaitSeconds() {
  if (const char* v = std::getenv("FISHMODEL_LOCK_WAIT"); v && *v) {
    char* end = nullptr;
    const long s = std::strtol(v, &end, 10);
    if (*end == '\0' && s >= 0 && s <= 3600) return static_cast<int>(s);
  }
  return 30;
}

FolderLock FolderLock::onFile(const std::filesystem::path& lockFile, Mode mode) {
  const int flags = O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK;
  int fd = ::open(lockFile.c_str(), O_RDWR | O_CREAT | flags, 0644);
  int err = fd < 0 ? errno : 0;
  if (fd < 0 && mode == Mode::Shared) {
    fd = ::open(lockFile.c_str(), O_RDONLY | flags);
    if (fd < 0 && errno == ENOENT && (err == EACCES || err == EROFS || err == EPERM)) return FolderLock();
  }
  if (fd < 0) {
    const std::string why = err == EISDIR ? "it is a folder" : err == ELOOP ? "it is a symbolic link" : std::strerror(err);
    throw Error(ExitCode::CantCreate, displayPath(lockFile) + ": cannot lock: " + why);
  }
  struct stat st {};
  if (::fstat(fd, &st) == 0 && !S_ISREG(st.st_mode) && !(mode == Mode::Shared && S_ISDIR(st.st_mode))) {
    ::close(fd);
    throw Error(ExitCode::CantCreate, displayPath(lockFile) + ": cannot lock: not a regular file");
  }
  lockOrThrow(fd, mode, lockFile.parent_path());
  return FolderLock(fd);
}

FolderLock FolderLock::onFolder(const std::filesystem::path& dir, Mode mode) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw Error(ExitCode::CantCreate, displayPath(dir) + ": cannot lock the folder: " + std::strerror(errno));
  lockOrThrow(fd, mode, dir);
  return FolderLock(fd);
}

}  // namespace fish::io
