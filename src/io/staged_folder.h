#pragma once
// Several files that appear in a folder together or not at all (the outputs of `segment`): nothing in the
// destination is touched until every file is written and fsync'ed in a stage, and a failure at any step leaves the
// destination exactly as it was (every old file with its old bytes, nothing added).
//
// - The stage is a hidden folder on the destination's file system: beside a destination folder that does not exist
//   yet (".<name>.fishmodel-stage-<pid>-<n>", made with mode 0777 less the umask), which then becomes the
//   destination in one rename (renameNoReplace, so a folder made meanwhile by someone else is never replaced); inside
//   an existing one (".fishmodel-stage-<pid>-<n>").
// - Moving into an existing folder, under an exclusive FolderLock on it (two commits into one folder never
//   interleave), file by file: an existing file of the same name is first hard-linked into the stage (so it never
//   disappears from the folder; where hard links are refused it is renamed there instead, and is missing for that
//   moment), then the new file is renamed over it. If a step fails, the files already moved in are undone in
//   reverse order: each old version renamed back over its new one (atomically), each file that was new removed.
//   Then the stage is removed and the error reported. Should putting an old version back fail too (the file system
//   failing under us), the stage is kept and the message names where the old versions are: they are never deleted.
// - After the last move the folder is fsync'ed and the stage (the old versions) removed.
// Missing parent folders of the destination are created first and removed again on failure.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace fish::io {

struct StagedFile {
  std::string name;  // a plain file name (no '/')
  std::vector<std::uint8_t> bytes;
};

// Refuses, before any work, a destination folder that cannot take `names`: CantCreate when `dir` exists and is not
// a folder (a symbolic link to a folder is followed), is not writable, or holds one of `names` as anything but a
// regular file (a folder, a link, a device, a FIFO); when `dir` is missing, its nearest existing parent must be a
// writable folder. Messages name `dir`.
void checkOutputFolder(const std::filesystem::path& dir, const std::vector<std::string>& names);

// Test seam: called before each step of the commit with the step and the file name (the folder's name for
// "rename-folder"); a nonzero return is taken as that step's errno. Steps: "backup" (keeping an old file aside, as a
// whole), "link" (its hard link only: EPERM there takes the rename-aside path), "move" (a new file in),
// "restore" (an old file put back while undoing), "rename-folder" (a new folder's stage into place).
using CommitFaultHook = std::function<int(const std::string& step, const std::string& name)>;

// Writes `files` into `dir` as described above. Throws fish::Error naming `dir` (one line): CantCreate for what
// checkOutputFolder refuses or when the stage cannot be made, IoErr when a write, fsync or move fails.
void writeFilesTogether(const std::filesystem::path& dir, const std::vector<StagedFile>& files,
                        const CommitFaultHook& fault = {});

}  // namespace fish::io
