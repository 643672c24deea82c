#include "staged_folder.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/folder_lock.h"

namespace fish::io {

namespace {

namespace fs = std::filesystem;

std::string errText(int err) { return err ? std::string(": ") + std::strerror(err) : std::string(); }

[[noreturn]] void fail(ExitCode code, const fs::path& dir, const std::string& what, int err) {
  throw Error(code, "cannot write outputs to " + displayPath(dir) + ": " + what + errText(err));
}

// "out/" -> "out": the folder's own name is needed for the stage beside it.
fs::path withoutTrailingSlash(const fs::path& dir) {
  fs::path p = dir.empty() ? fs::path(".") : dir;
  if (!p.has_filename() && p.has_parent_path()) p = p.parent_path();
  return p;
}

// A hidden folder `parent/<prefix><pid>-<n>-<random>` of its own. Returns 0 or the errno.
int makeStageFolder(const fs::path& parent, const std::string& prefix, mode_t mode, fs::path& out) {
  int err = EEXIST;
  for (int attempt = 0; attempt < 100 && err == EEXIST; ++attempt) {
    const fs::path candidate = parent / (prefix + uniqueSuffix());
    if (::mkdir(candidate.c_str(), mode) == 0) {
      out = candidate;
      return 0;
    }
    err = errno;
  }
  return err;
}

// The stage and what must happen to it: removed (with whatever is left in it) unless `keep`.
struct Stage {
  fs::path path;
  bool keep = false;
  Stage() = default;
  Stage(const Stage&) = delete;
  Stage& operator=(const Stage&) = delete;
  ~Stage() {
    if (path.empty() || keep) return;
    std::error_code ec;
    fs::remove_all(path, ec);  // best effort: a hidden leftover is all a failure here can leave
  }
};

void writeIntoStage(const fs::path& dir, const Stage& stage, const std::vector<StagedFile>& files) {
  for (const StagedFile& f : files)
    if (const int err = writeNewFile(stage.path / f.name, f.bytes))
      fail(errnoMeansCantCreate(err) ? ExitCode::CantCreate : ExitCode::IoErr, dir, f.name + ": write failed", err);
  syncFolder(stage.path);
}

// Creates the missing folders above `dir` (outermost first into `created`); CantCreate naming `dir` on failure.
void makeParents(const fs::path& dir, const fs::path& parent, std::vector<fs::path>& created) {
  std::vector<fs::path> missing;  // innermost first
  struct stat st {};
  for (fs::path cur = parent; !cur.empty() && ::lstat(cur.c_str(), &st) != 0; cur = cur.parent_path()) {
    missing.push_back(cur);
    if (cur.parent_path() == cur) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0777) == 0) {
      created.push_back(*it);
      continue;
    }
    const int err = errno;
    if (err == EEXIST && ::stat(it->c_str(), &st) == 0 && S_ISDIR(st.st_mode)) continue;  // made meanwhile
    fail(ExitCode::CantCreate, dir, "cannot create folder " + displayPath(*it), err);
  }
}

void removeFolders(const std::vector<fs::path>& created) {
  for (auto it = created.rbegin(); it != created.rend(); ++it) ::rmdir(it->c_str());  // only if empty
}

// Moves the staged files into the existing folder `dir` (see the header), under its lock.
void moveInto(const fs::path& dir, Stage& stage, const std::vector<StagedFile>& files, const CommitFaultHook& fault) {
  const FolderLock lock = FolderLock::onFolder(dir, FolderLock::Mode::Exclusive);
  auto inject = [&](const char* step, const std::string& name) { return fault ? fault(step, name) : 0; };
  const fs::path old = stage.path / ".old";
  if (::mkdir(old.c_str(), 0700) != 0) fail(ExitCode::IoErr, dir, "cannot make " + displayPath(old), errno);

  enum class Backup { None, Linked, Moved };
  struct Step {
    std::string name;
    Backup backup = Backup::None;
    bool movedIn = false;
  };
  std::vector<Step> done;
  // Undoes `done`, newest first; throws the error (CantCreate or IoErr) with what could not be undone, if anything.
  auto undoAndFail = [&](ExitCode code, const std::string& what, int err) {
    std::string stuck;
    int stuckCount = 0;
    for (auto it = done.rbegin(); it != done.rend(); ++it) {
      const fs::path dest = dir / it->name, kept = old / it->name;
      if (it->backup != Backup::None && (it->movedIn || it->backup == Backup::Moved)) {
        const int injected = inject("restore", it->name);
        if (injected != 0 || ::rename(kept.c_str(), dest.c_str()) != 0) {
          if (!stuck.empty()) stuck += ", ";
          stuck += it->name;
          ++stuckCount;
        }
      } else if (it->movedIn) {
        ::unlink(dest.c_str());  // new in the folder: ours
      }
    }
    std::string msg = what + errText(err);
    if (stuck.empty()) {
      msg += "; the folder is as it was";
    } else {
      stage.keep = true;  // the only copies of those old versions
      msg += "; the old " + stuck + " could not be put back and " + (stuckCount > 1 ? "are" : "is") + " kept in " +
             displayPath(old);
    }
    fail(code, dir, msg, 0);
  };

  for (const StagedFile& f : files) {
    const fs::path dest = dir / f.name, kept = old / f.name;
    Step step{f.name};
    struct stat st {};
    if (::lstat(dest.c_str(), &st) == 0) {
      if (!S_ISREG(st.st_mode)) {
        done.push_back(step);
        undoAndFail(ExitCode::CantCreate, f.name + " exists and is not a regular file; not replaced", 0);
      }
      int err = inject("backup", f.name);
      if (!err) {
        const int linkErr = inject("link", f.name);
        if (linkErr == 0 && ::link(dest.c_str(), kept.c_str()) == 0) {
          step.backup = Backup::Linked;
        } else {
          err = linkErr ? linkErr : errno;
          // No hard links here (FAT, some network file systems): moved aside instead (missing for a moment).
          if (err == EPERM || err == ENOTSUP || err == EOPNOTSUPP || err == EMLINK) {
            err = ::rename(dest.c_str(), kept.c_str()) == 0 ? 0 : errno;
            if (!err) step.backup = Backup::Moved;
          }
        }
      }
      if (err) {
        done.push_back(step);
        undoAndFail(ExitCode::IoErr, "cannot keep the old " + f.name + " aside", err);
      }
    }
    int err = inject("move", f.name);
    if (!err && ::rename((stage.path / f.name).c_str(), dest.c_str()) != 0) err = errno;
    if (err) {
      done.push_back(step);
      undoAndFail(ExitCode::IoErr, "moving " + f.name + " in failed", err);
    }
    step.movedIn = true;
    done.push_back(step);
  }
  // Every new file is in place; the stage now holds only the old versions (removed with it).
  syncFolder(dir);
}

}  // namespace

void checkOutputFolder(const fs::path& dirIn, const std::vector<std::string>& names) {
  const fs::path dir = withoutTrailingSlash(dirIn);
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) fail(ExitCode::CantCreate, dirIn, "exists and is not a folder", ENOTDIR);
    if (::access(dir.c_str(), W_OK) != 0) fail(ExitCode::CantCreate, dirIn, "folder is not writable", errno);
    for (const std::string& n : names)
      if (::lstat((dir / n).c_str(), &st) == 0 && !S_ISREG(st.st_mode))
        fail(ExitCode::CantCreate, dirIn, n + " exists and is not a regular file; not replaced", 0);
    return;
  }
  const int err = errno;
  if (err != ENOENT && err != ENOTDIR) fail(ExitCode::CantCreate, dirIn, "cannot look it up", err);
  if (::lstat(dir.c_str(), &st) == 0 && S_ISLNK(st.st_mode))
    fail(ExitCode::CantCreate, dirIn, "is a symbolic link to a missing folder", ENOENT);
  // To be created: the nearest existing folder above it must take new entries.
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  if (ec) p = dir;
  p = p.parent_path();
  while (!p.empty() && ::lstat(p.c_str(), &st) != 0 && errno == ENOENT && p.parent_path() != p) p = p.parent_path();
  if (p.empty()) p = ".";
  if (::stat(p.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    fail(ExitCode::CantCreate, dirIn, "cannot create folder (" + displayPath(p) + " is not a folder)", 0);
  if (::access(p.c_str(), W_OK) != 0)
    fail(ExitCode::CantCreate, dirIn, "cannot create folder (" + displayPath(p) + " is not writable)", errno);
}

void writeFilesTogether(const fs::path& dirIn, const std::vector<StagedFile>& files, const CommitFaultHook& fault) {
  std::vector<std::string> names;
  for (const StagedFile& f : files) names.push_back(f.name);
  checkOutputFolder(dirIn, names);
  const fs::path dir = withoutTrailingSlash(dirIn);

  struct stat st {};
  Stage stage;
  if (::stat(dir.c_str(), &st) == 0) {
    if (const int err = makeStageFolder(dir, ".fishmodel-stage-", 0700, stage.path))
      fail(errnoMeansCantCreate(err) ? ExitCode::CantCreate : ExitCode::IoErr, dirIn, "cannot make a stage folder",
           err);
    writeIntoStage(dirIn, stage, files);
    moveInto(dir, stage, files, fault);
    return;
  }

  // A new folder: staged beside it under a hidden name, then renamed into place whole.
  fs::path parent = dir.parent_path();
  if (parent.empty()) parent = ".";
  std::vector<fs::path> created;
  try {
    makeParents(dirIn, parent, created);
    const std::string base = dir.filename().string();
    // (Built by append: GCC 12 warns falsely on "." + std::string&&, its bug 105329 in -Wrestrict.)
    std::string prefix = ".";
    prefix.append(base, 0, 120).append(".fishmodel-stage-");
    if (const int err = makeStageFolder(parent, prefix, 0777, stage.path))
      fail(errnoMeansCantCreate(err) ? ExitCode::CantCreate : ExitCode::IoErr, dirIn, "cannot make a stage folder",
           err);
    writeIntoStage(dirIn, stage, files);
    int err = fault ? fault("rename-folder", base) : 0;
    if (!err) err = renameNoReplace(stage.path, dir);
    if (err == 0) {
      stage.path.clear();  // it is the destination now
      syncFolder(parent);
      return;
    }
    if ((err == EEXIST || err == ENOTEMPTY) && ::stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      // Made meanwhile (another `segment` to the same folder): moved in file by file like any existing folder.
      moveInto(dir, stage, files, fault);
      return;
    }
    fail(errnoMeansCantCreate(err) ? ExitCode::CantCreate : ExitCode::IoErr, dirIn,
         "moving the stage into place failed", err);
  } catch (...) {
    if (!stage.keep) {
      std::error_code ec;
      if (!stage.path.empty()) fs::remove_all(stage.path, ec);
      stage.path.clear();
    }
    removeFolders(created);
    throw;
  }
}

}  // namespace fish::io
