#pragma once
// Advisory locks (flock) that serialise fishmodel processes working on one folder: the model database takes one on
// its lock file for every operation, `segment` one on its output folder while it moves its files in. The kernel
// drops a flock when its process dies, however it dies, so a crash never leaves a folder locked.
#include <filesystem>
#include <string>

namespace fish::io {

class FolderLock {
 public:
  enum class Mode { Shared, Exclusive };

  FolderLock() = default;
  FolderLock(FolderLock&& other) noexcept : m_fd(other.m_fd) { other.m_fd = -1; }
  FolderLock& operator=(FolderLock&& other) noexcept;
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;
  ~FolderLock();

  // A lock on the regular file `lockFile` (created with mode 0644 when missing; never followed when it is a link).
  // Exclusive: throws fish::Error(CantCreate) naming it when it cannot be opened for writing (a folder, a link, a
  // device, a read-only folder). Shared: opened read-only when it cannot be written, and no lock at all when it
  // neither exists nor can be created (a read-only folder: nothing can change there through fishmodel either).
  static FolderLock onFile(const std::filesystem::path& lockFile, Mode mode);
  // A lock on the folder itself (its directory descriptor; nothing is created). Throws fish::Error(CantCreate)
  // when it cannot be opened.
  static FolderLock onFolder(const std::filesystem::path& dir, Mode mode);

  bool held() const { return m_fd >= 0; }

 private:
  explicit FolderLock(int fd) : m_fd(fd) {}
  int m_fd = -1;
};

// How long a lock is waited for before giving up with fish::Error(Cancelled, exit 75, "... is busy ..."): the
// environment variable FISHMODEL_LOCK_WAIT in seconds (an integer 0..3600), else 30.
int lockWaitSeconds();

}  // namespace fish::io
