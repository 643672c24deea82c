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
// A `path` that is a symbolic link is followed (resolveOutputFile): the file it points to is replaced atomically and
// the link itself is kept.
// Throws fish::Error with a one-line message naming `path` and the system error: CantCreate when the folder is
// missing, is not a folder or is not writable, `path` is a folder or another non-regular file (a device node, a
// FIFO, a socket), a dangling or looping link, or a name too long (ENAMETOOLONG); IoErr when writing, fsync, close
// or rename fail (ENOSPC, EFBIG, EDQUOT, EIO, ...). The destination is then untouched and the temporary file removed.
// The one exception is a failed fsync of the folder after the rename (IoErr): the new content is in place but may
// not survive a crash.
void writeFileAtomic(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);
void writeFileAtomic(const std::filesystem::path& path, std::string_view text);

// As writeFileAtomic, but never replaces anything: the new file appears under `path` only when nothing (not even a
// dangling link) is there, checked atomically by the final rename (renameNoReplace). Returns false, having written
// nothing and removed its temporary file, when `path` exists; throws as writeFileAtomic otherwise.
bool writeFileAtomicNoReplace(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

// Where a write to `path` lands: `path` when it does not exist or is a regular file; when it is a symbolic link, the
// regular file at the end of its chain (absolute). Throws fish::Error(CantCreate), naming `path`, when it (or the
// link's target) is a folder, a device node, a FIFO or a socket, when the link dangles or loops, or when a
// component cannot be searched or is too long.
std::filesystem::path resolveOutputFile(const std::filesystem::path& path);

// The checks writeFileAtomic makes before it writes, without writing: resolveOutputFile, then the destination's
// folder exists, is a folder and is writable. For commands that refuse a bad output before doing any work.
// Throws fish::Error(CantCreate) with a one-line message naming `path`. Returns the resolved destination.
std::filesystem::path checkOutputFile(const std::filesystem::path& path);

// rename(from, to) that fails with EEXIST instead of replacing an existing `to`: renameat2(RENAME_NOREPLACE), or,
// where the file system refuses that flag (EINVAL, ENOSYS, ENOTSUP), link(from, to) then unlink(from) (link never
// replaces either); where hard links are refused too (EPERM, ENOTSUP: FAT), a check then a plain rename (not atomic:
// callers that need it hold a lock). Both paths must be in one file system. Returns 0 or the errno.
int renameNoReplace(const std::filesystem::path& from, const std::filesystem::path& to);
namespace detail {
// The link() + unlink() path of renameNoReplace on its own (tests: the file systems they run on take the flag).
int renameNoReplaceByLink(const std::filesystem::path& from, const std::filesystem::path& to);
}  // namespace detail

// "<pid>-<n>-<random>": a name part no other call in this or another running process gives (pid + a process-wide
// counter), and unlikely to match a leftover of an earlier process with the same pid (the random part). Callers
// still create with O_EXCL / mkdir and retry on EEXIST.
std::string uniqueSuffix();

// Creates `path` (O_EXCL: never over anything) with `bytes`, mode 0644 less the umask, fsync'ed and closed. Returns 0
// or the errno of the step that failed, having removed the partial file.
int writeNewFile(const std::filesystem::path& path, std::span<const std::uint8_t> bytes);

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
