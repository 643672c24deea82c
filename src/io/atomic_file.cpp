#include "atomic_file.h"

#include <fcntl.h>
#include <stdio.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>

#include "geom/error.h"
#include "io/file_util.h"

namespace fish::io {

namespace {

std::string errnoText(int err) { return std::strerror(err); }

[[noreturn]] void fail(ExitCode code, const std::filesystem::path& path, const std::string& what, int err) {
  throw Error(code, "cannot write " + displayPath(path) + ": " + what + (err ? ": " + errnoText(err) : ""));
}

bool isCreateRefusal(int err) { return errnoMeansCantCreate(err); }

// Owns the temporary file until it has been renamed over the destination; otherwise closes and removes it.
class TempFile {
 public:
  TempFile() = default;
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (m_fd >= 0) ::close(m_fd);
    if (!m_path.empty()) ::unlink(m_path.c_str());
  }

  // Creates a uniquely named file next to `dest`. Returns 0 or the errno of the last attempt.
  int create(const std::filesystem::path& dir, const std::string& destName) {
    // O_EXCL makes a collision an EEXIST retry, never a clobber.
    int err = EEXIST;
    for (int attempt = 0; attempt < 100 && err == EEXIST; ++attempt) {
      // Hidden, and short enough that a long destination name does not push the temp name over NAME_MAX.
      // (Built by append: GCC 12 warns falsely on "." + std::string&&, its bug 105329 in -Wrestrict.)
      std::string name = ".";
      name.append(destName, 0, 180).append(".tmp-").append(uniqueSuffix());
      std::filesystem::path candidate = dir / name;
      int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
      if (fd >= 0) {
        m_fd = fd;
        m_path = candidate;
        return 0;
      }
      err = errno;
    }
    return err;
  }

  int fd() const { return m_fd; }
  const std::filesystem::path& path() const { return m_path; }

  // Closes the descriptor, returning 0 or errno. On Linux the descriptor is released even when close fails, and
  // EINTR after a successful fsync loses nothing, so it is not an error.
  int close() {
    int fd = m_fd;
    m_fd = -1;
    if (::close(fd) != 0 && errno != EINTR) return errno;
    return 0;
  }

  // The file now lives under the destination name: nothing to clean up.
  void committed() { m_path.clear(); }

 private:
  int m_fd = -1;
  std::filesystem::path m_path;
};

int writeAll(int fd, const std::uint8_t* data, std::size_t size) {
  while (size > 0) {
    // Linux caps one write at about 2 GiB anyway; smaller chunks keep every call well inside ssize_t.
    std::size_t chunk = size < (std::size_t{1} << 30) ? size : (std::size_t{1} << 30);
    ssize_t n = ::write(fd, data, chunk);
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return EIO;  // no progress and no error: do not spin
    data += n;
    size -= static_cast<std::size_t>(n);
  }
  return 0;
}

int fsyncRetry(int fd) {
  while (::fsync(fd) != 0) {
    if (errno != EINTR) return errno;
  }
  return 0;
}

}  // namespace

std::filesystem::path resolveOutputFile(const std::filesystem::path& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    const int err = errno;
    // Missing (or a parent that is missing or not a folder): the folder checks of the caller report it.
    if (err == ENOENT || err == ENOTDIR) return path;
    fail(ExitCode::CantCreate, path, err == ENAMETOOLONG ? "name too long" : "cannot look it up", err);
  }
  std::filesystem::path target = path;
  if (S_ISLNK(st.st_mode)) {
    // Followed to the end of its chain: the target is what gets replaced, the link stays a link.
    char* real = ::realpath(path.c_str(), nullptr);
    if (!real) {
      const int err = errno;
      fail(ExitCode::CantCreate, path,
           err == ENOENT ? "is a symbolic link to a missing file" : err == ELOOP ? "symbolic link loop" : "cannot follow the symbolic link",
           err);
    }
    target = real;
    std::free(real);
    if (::stat(target.c_str(), &st) != 0) fail(ExitCode::CantCreate, path, "cannot follow the symbolic link", errno);
  }
  if (S_ISDIR(st.st_mode)) fail(ExitCode::CantCreate, path, "the destination is a folder", EISDIR);
  if (!S_ISREG(st.st_mode))
    fail(ExitCode::CantCreate, path, "exists and is not a regular file (a device, FIFO or socket); not replaced", 0);
  return target;
}

namespace {

// The destination's folder: must exist, be a folder and (for a pre-check) be writable.
std::filesystem::path outputFolder(const std::filesystem::path& requested, const std::filesystem::path& resolved) {
  std::filesystem::path dir = resolved.parent_path();
  if (dir.empty()) dir = ".";
  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) {
    const int err = errno;
    std::string what = "folder ";
    what.append(displayPath(dir)).append(err == ENOENT ? " does not exist" : "");
    fail(ExitCode::CantCreate, requested, what, err);
  }
  if (!S_ISDIR(st.st_mode)) fail(ExitCode::CantCreate, requested, displayPath(dir) + " is not a folder", ENOTDIR);
  return dir;
}

enum class Commit { Replace, NoReplace };

// writeFileAtomic (Replace) and writeFileAtomicNoReplace; false only when NoReplace found `requested` taken.
bool writeAtomic(const std::filesystem::path& requested, std::span<const std::uint8_t> bytes, Commit mode) {
  if (requested.empty() || !requested.has_filename()) fail(ExitCode::CantCreate, requested, "not a file name", 0);
  struct stat st {};
  std::filesystem::path path = requested;
  if (mode == Commit::Replace) {
    path = resolveOutputFile(requested);
  } else if (::lstat(requested.c_str(), &st) == 0) {
    return false;  // taken (the rename below checks again, atomically)
  }
  const std::filesystem::path dir = outputFolder(requested, path);

  // Opened before anything is written so that the only step after the rename (fsync of the folder) cannot fail for
  // a reason we could have detected up front.
  int dirFd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dirFd < 0) fail(ExitCode::CantCreate, requested, "cannot open folder " + displayPath(dir), errno);
  struct DirCloser {
    int fd;
    ~DirCloser() { ::close(fd); }
  } dirCloser{dirFd};

  TempFile tmp;
  if (int err = tmp.create(dir, path.filename().string()))
    fail(isCreateRefusal(err) ? ExitCode::CantCreate : ExitCode::IoErr, requested, "cannot create a temporary file",
         err);
  if (int err = writeAll(tmp.fd(), bytes.data(), bytes.size())) fail(ExitCode::IoErr, requested, "write failed", err);
  if (int err = fsyncRetry(tmp.fd())) fail(ExitCode::IoErr, requested, "fsync failed", err);
  if (int err = tmp.close()) fail(ExitCode::IoErr, requested, "close failed", err);
  if (mode == Commit::Replace) {
    if (::rename(tmp.path().c_str(), path.c_str()) != 0) {
      const int err = errno;
      fail(isCreateRefusal(err) ? ExitCode::CantCreate : ExitCode::IoErr, requested, "rename failed", err);
    }
  } else if (const int err = renameNoReplace(tmp.path(), path)) {
    if (err == EEXIST) return false;  // the temporary file goes with `tmp`
    fail(isCreateRefusal(err) ? ExitCode::CantCreate : ExitCode::IoErr, requested, "rename failed", err);
  }
  tmp.committed();

  // Makes the rename itself durable. The destination already holds the new bytes at this point, so a failure here
  // is reported (the write may not survive a crash) but cannot be undone. Some file systems do not support fsync
  // on folders (EINVAL); there is nothing more to do on those.
  if (int err = fsyncRetry(dirFd); err != 0 && err != EINVAL && err != ENOTSUP)
    fail(ExitCode::IoErr, requested, "fsync of folder " + displayPath(dir) + " failed", err);
  removeStaleTemps(dir, path.filename().string());  // after the new file is durable
  return true;
}

}  // namespace

std::filesystem::path checkOutputFile(const std::filesystem::path& path) {
  if (path.empty() || !path.has_filename()) fail(ExitCode::CantCreate, path, "not a file name", 0);
  const std::filesystem::path resolved = resolveOutputFile(path);
  const std::filesystem::path dir = outputFolder(path, resolved);
  if (::access(dir.c_str(), W_OK) != 0)
    fail(ExitCode::CantCreate, path, "folder " + displayPath(dir) + " is not writable", errno);
  return resolved;
}

void writeFileAtomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  (void)writeAtomic(path, bytes, Commit::Replace);
}

bool writeFileAtomicNoReplace(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  return writeAtomic(path, bytes, Commit::NoReplace);
}

namespace detail {

int renameNoReplaceByLink(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (::link(from.c_str(), to.c_str()) != 0) return errno;  // EEXIST when taken: link never replaces
  if (::unlink(from.c_str()) != 0) {
    const int err = errno;
    ::unlink(to.c_str());  // back to where we were: only `from` names the file
    return err;
  }
  return 0;
}

}  // namespace detail

int renameNoReplace(const std::filesystem::path& from, const std::filesystem::path& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return 0;
  int err = errno;
  if (err != EINVAL && err != ENOSYS && err != ENOTSUP) return err;
  // The file system does not take the flag: a hard link cannot replace either.
  err = detail::renameNoReplaceByLink(from, to);
  if (err != EPERM && err != ENOTSUP && err != EOPNOTSUPP) return err;
  // No hard links either (FAT): check, then rename. Not atomic against writers outside the caller's lock.
  struct stat st {};
  if (::lstat(to.c_str(), &st) == 0) return EEXIST;
  return ::rename(from.c_str(), to.c_str()) == 0 ? 0 : errno;
}

std::string uniqueSuffix() {
  static std::atomic<unsigned> counter{0};
  std::random_device rd;
  char suffix[64];
  std::snprintf(suffix, sizeof suffix, "%ld-%u-%08x", static_cast<long>(::getpid()),
                counter.fetch_add(1, std::memory_order_relaxed), static_cast<unsigned>(rd()));
  return suffix;
}

int writeNewFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return errno;
  int err = writeAll(fd, bytes.data(), bytes.size());
  if (!err) err = fsyncRetry(fd);
  if (::close(fd) != 0 && !err && errno != EINTR) err = errno;
  if (err) ::unlink(path.c_str());
  return err;
}

std::size_t removeStaleTemps(const std::filesystem::path& dir, const std::string& destName) {
  constexpr auto kStaleTempAge = std::chrono::minutes(10);
  std::string prefix = ".";  // by append: GCC 12's -Wrestrict bug 105329 (see TempFile::create)
  prefix.append(destName, 0, 180).append(".tmp-");
  std::size_t removed = 0;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), last; !ec && it != last; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) continue;
    // ".<name>.tmp-<pid>-<n>-<random>": only a writer that is gone can have left it.
    char* stop = nullptr;
    const long pid = std::strtol(name.c_str() + prefix.size(), &stop, 10);
    if (stop == name.c_str() + prefix.size() || *stop != '-' || pid <= 0) continue;
    if (pid == static_cast<long>(::getpid())) continue;  // ours: a concurrent write in this process
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive (or not ours to ask)
    // A pid from another PID namespace (a container, another NFS client) is not running *here*: only temporaries
    // untouched for kStaleTempAge are taken for leftovers (a live writer renames its file within seconds).
    std::error_code te;
    const auto written = std::filesystem::last_write_time(it->path(), te);
    if (te || std::filesystem::file_time_type::clock::now() - written < kStaleTempAge) continue;
    std::error_code rm;
    if (std::filesystem::is_regular_file(it->symlink_status(rm)) && std::filesystem::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

void syncFolder(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw Error(ExitCode::IoErr, "cannot open folder " + displayPath(dir) + ": " + errnoText(errno));
  const int err = fsyncRetry(fd);
  ::close(fd);
  if (err != 0 && err != EINVAL && err != ENOTSUP)
    throw Error(ExitCode::IoErr, "fsync of folder " + displayPath(dir) + " failed: " + errnoText(err));
}

void writeFileAtomic(const std::filesystem::path& path, std::string_view text) {
  writeFileAtomic(path,
                  std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()));
}

}  // namespace fish::io
