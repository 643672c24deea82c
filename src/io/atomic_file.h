#pragma once
// Crash-safe file replacement: the bytes go to a temporary file in the destination's folder, which is fsync'ed and
// renamed over the destination, then the folder is fsync'ed. A reader sees the old file or the new one, never a mix.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace fish::io {

// The new file has mode 0644 (less the umask). The temporary file is ".<name>.tmp-<pid>-<n>-<random>", created with
// O_EXCL, so concurrent writers in one or more processes never share one.
// Throws fish::Error with a one-line message naming `path` and the system error: CantCreate when the folder is
// missing, is not a folder or is not writable, or `path` is a folder; IoErr when writing, fsync, close or rename fail
// (ENOSPC, EFBIG, EIO, ...). The destination is then untouched and the temporary file removed. The one exception is
// a failed fsync of the folder after the rename (IoErr): the new content is in place but may not survive a crash.
void writeFileAtomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
void writeFileAtomic(const std::filesystem::path& path, std::string_view text);

// Removes the temporary files of `destName` in `dir` that a killed writer left behind: ".<destName>.tmp-<pid>-..."
// regular files whose pid is no running process and that are at least 10 minutes old (a live writer's, this
// process's, a young file's and unparsable names are kept: a pid may belong to another PID namespace).
// writeFileAtomic calls it after each successful replace, so leftovers of a crash go with the next save. Never
// throws; returns how many it removed.
std::size_t removeStaleTemps(const std::filesystem::path& dir, const std::string& destName);

// fsync of a folder, so that a rename or unlink done in it survives a crash. Throws fish::Error(IoErr) naming the
// folder when it cannot be opened or synced (file systems without fsync on folders, EINVAL/ENOTSUP, are not errors).
void syncFolder(const std::filesystem::path& dir);

}  // namespace fish::io
