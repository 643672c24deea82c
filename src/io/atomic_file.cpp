#include "atomic_file.h"

#include <fcntl.h>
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

// errno values from creating the temporary file that mean "this folder cannot take new files" (CantCreate) rather
// than "the device failed" (IoErr).
bool isCreateRefusal(int err) {
  switch (err) {
    case EACCES:
    case EPERM:
    case EROFS:
    case ENOENT:
    case ENOTDIR:
    case EISDIR:
    case ENAMETOOLONG:
    case ELOOP:
      return true;
    default:
      return false;
  }
}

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
    // pid + process-wide counter make names unique within this machine's processes; the random part guards against
    // leftovers of an earlier process with the same pid. O_EXCL makes a collision an EEXIST retry, never a clobber.
    static std::atomic<unsigned> counter{0};
    std::random_device rd;
    int err = EEXIST;
    for (int attempt = 0; attempt < 100 && err == EEXIST; ++attempt) {
      char suffix[64];
      std::snprintf(suffix, sizeof suffix, ".tmp-%ld-%u-%08x", static_cast<long>(::getpid()),
                    counter.fetch_add(1, std::memory_order_relaxed), static_cast<unsigned>(rd()));
      // Hidden, and short enough that a long destination name does not push the temp name over NAME_MAX.
      // (Built by append: GCC 12 warns falsely on "." + std::string&&, its bug 105329 in -Wrestrict.)
      std::string name = ".";
      name.append(destName, 0, 180).append(suffix);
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

void writeFileAtomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  if (path.empty() || !path.has_filename()) fail(ExitCode::CantCreate, path, "not a file name", 0);
  std::filesystem::path dir = path.parent_path();
  if (dir.empty()) dir = ".";

  struct stat st {};
  if (::stat(dir.c_str(), &st) != 0) fail(ExitCode::CantCreate, path, "folder " + displayPath(dir), errno);
  if (!S_ISDIR(st.st_mode)) fail(ExitCode::CantCreate, path, displayPath(dir) + " is not a folder", ENOTDIR);
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    fail(ExitCode::CantCreate, path, "the destination is a folder", EISDIR);

  // Opened before anything is written so that the only step after the rename (fsync of the folder) cannot fail for
  // a reason we could have detected up front.
  int dirFd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dirFd < 0) fail(ExitCode::CantCreate, path, "cannot open folder " + displayPath(dir), errno);
  struct DirCloser {
    int fd;
    ~DirCloser() { ::close(fd); }
  } dirCloser{dirFd};

  TempFile tmp;
  if (int err = tmp.create(dir, path.filename().string()))
    fail(isCreateRefusal(err) ? ExitCode::CantCreate : ExitCode::IoErr, path, "cannot create a temporary file", err);
  if (int err = writeAll(tmp.fd(), bytes.data(), bytes.size())) fail(ExitCode::IoErr, path, "write failed", err);
  if (int err = fsyncRetry(tmp.fd())) fail(ExitCode::IoErr, path, "fsync failed", err);
  if (int err = tmp.close()) fail(ExitCode::IoErr, path, "close failed", err);
  if (::rename(tmp.path().c_str(), path.c_str()) != 0) {
    int err = errno;
    fail(err == EISDIR ? ExitCode::CantCreate : ExitCode::IoErr, path, "rename failed", err);
  }
  tmp.committed();

  // Makes the rename itself durable. The destination already holds the new bytes at this point, so a failure here
  // is reported (the write may not survive a crash) but cannot be undone. Some file systems do not support fsync
  // on folders (EINVAL); there is nothing more to do on those.
  if (int err = fsyncRetry(dirFd); err != 0 && err != EINVAL && err != ENOTSUP)
    fail(ExitCode::IoErr, path, "fsync of folder " + displayPath(dir) + " failed", err);
  removeStaleTemps(dir, path.filename().string());  // after the new file is durable
}

std::size_t removeStaleTemps(const std::filesystem::path& dir, const std::string& destName) {
  constexpr auto kStaleTempAge = std::chrono::minutes(10);
  const std::string prefix = "." + destName.substr(0, std::min<std::size_t>(destName.size(), 180)) + ".tmp-";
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
