// Autosave sessions and crash recovery (see autosave.h).
#include "io/autosave.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <random>
#include <system_error>
#include <utility>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/json_util.h"
#include "io/model_file.h"
#include "io/project_file.h"

namespace fish::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kLockName = "lock";
constexpr const char* kManifestName = "manifest.json";
constexpr const char* kNewPrefix = ".new-";
constexpr const char* kFormat = "fishmodel-autosave";
constexpr std::uint64_t kMaxManifestBytes = std::uint64_t{1} << 20;
// A session folder still under construction (".new-<id>") whose lock is free is tidied away only when it is older
// than this: its owner may be between creating the lock file and taking the lock.
constexpr auto kNewFolderGrace = std::chrono::minutes(1);

std::string sysError(int err) { return std::strerror(err); }

std::int64_t unixNow() {
  return std::chrono::duration_cast<std::chrono::seconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::string projectFileName(std::uint64_t generation) { return "project-" + std::to_string(generation) + ".fishproj"; }
std::string modelFileName(std::uint64_t generation) { return "model-" + std::to_string(generation) + ".glb"; }

std::string randomHex16() {
  std::random_device rd;
  const std::uint64_t v = (static_cast<std::uint64_t>(rd()) << 32) ^ rd();
  static const char* digits = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 0; i < 16; ++i) s[static_cast<std::size_t>(i)] = digits[(v >> (60 - 4 * i)) & 15];
  return s;
}

// mkdir -p with mode 0700 for the folders it creates (the autosaves are the user's private work).
void makeDirs(const fs::path& dir) {
  fs::path at;
  for (const fs::path& part : dir) {
    at /= part;
    if (::mkdir(at.c_str(), 0700) == 0) continue;
    const int err = errno;
    struct stat st {};
    if (err == EEXIST && ::stat(at.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) continue;
    throw Error(ExitCode::CantCreate, "autosave: cannot create folder " + displayPath(at) + ": " + sysError(err));
  }
}

// A plain file name that cannot leave its folder.
bool plainName(const std::string& s) {
  return !s.empty() && s != "." && s != ".." && s.find('/') == std::string::npos && s.find('\0') == std::string::npos;
}

// An open lock file; the lock (when taken) goes with the descriptor.
class LockFd {
 public:
  LockFd() = default;
  explicit LockFd(int fd) : m_fd(fd) {}
  LockFd(LockFd&& o) noexcept : m_fd(std::exchange(o.m_fd, -1)) {}
  LockFd& operator=(LockFd&& o) noexcept {
    if (this != &o) {
      reset();
      m_fd = std::exchange(o.m_fd, -1);
    }
    return *this;
  }
  ~LockFd() { reset(); }
  void reset() noexcept {
    if (m_fd >= 0) ::close(m_fd);
    m_fd = -1;
  }
  int get() const { return m_fd; }
  int release() { return std::exchange(m_fd, -1); }

 private:
  int m_fd = -1;
};

enum class LockState { Taken, Busy, Missing, Failed };

// Tries to take the lock of a session folder without waiting. Taken: `out` holds it, and the lock file is still the
// one at its path (not one unlinked by an owner tidying away meanwhile). Busy: a live process holds it. Missing: no
// lock file. Failed: it could not be opened or locked (`err` says why).
LockState tryLock(const fs::path& folder, LockFd& out, std::string& err) {
  const fs::path lockPath = folder / kLockName;
  LockFd fd(::open(lockPath.c_str(), O_RDWR | O_CLOEXEC | O_NOFOLLOW));
  if (fd.get() < 0) {
    if (errno == ENOENT) return LockState::Missing;
    err = "cannot open " + displayPath(lockPath) + ": " + sysError(errno);
    return LockState::Failed;
  }
  if (::flock(fd.get(), LOCK_EX | LOCK_NB) != 0) {
    if (errno == EWOULDBLOCK) return LockState::Busy;
    err = "cannot lock " + displayPath(lockPath) + ": " + sysError(errno);
    return LockState::Failed;
  }
  struct stat held {}, named {};
  if (::fstat(fd.get(), &held) != 0 || ::stat(lockPath.c_str(), &named) != 0 || held.st_ino != named.st_ino ||
      held.st_dev != named.st_dev)
    return LockState::Missing;  // unlinked while we opened it: the folder is being tidied away
  out = std::move(fd);
  return LockState::Taken;
}

// The manifest of a session folder, checked. Throws fish::Error(DataErr) naming what is wrong.
struct Manifest {
  std::string session;
  std::uint64_t generation = 0;
  AutosaveMeta meta;
  std::int64_t savedAtUnix = 0;
  std::int64_t pid = 0;
  std::string projectFile;
  std::string modelFile;  // empty: no model
};

Manifest readManifest(const fs::path& folder, const std::string& id) {
  const fs::path path = folder / kManifestName;
  const std::string what = displayPath(path);
  const std::string text = readFileLimited(path, kMaxManifestBytes);
  json doc;
  detail::JsonParseError perr;
  if (!detail::parseJsonTracked(text, doc, perr, {64, 10000}))
    throw Error(ExitCode::DataErr,
                what + ": " + (perr.where.empty() ? "" : perr.where + ": ") + perr.message);
  const detail::JsonFields f(what, ExitCode::DataErr);
  f.object(doc, "");
  if (f.string(f.need(doc, "format", ""), "format") != kFormat) f.fail("format", "is not " + std::string(kFormat));
  f.integer(f.need(doc, "version", ""), "version", kAutosaveVersion, kAutosaveVersion);
  Manifest m;
  m.session = f.string(f.need(doc, "session", ""), "session");
  if (m.session != id) f.fail("session", "does not match its folder " + detail::quote(id));
  m.generation = static_cast<std::uint64_t>(
      f.integer(f.need(doc, "generation", ""), "generation", 1, std::int64_t{1} << 53));
  m.meta.displayName = f.string(f.need(doc, "display_name", ""), "display_name");
  m.meta.projectPath = f.string(f.need(doc, "project_path", ""), "project_path");
  m.meta.modelPath = f.string(f.need(doc, "model_path", ""), "model_path");
  m.savedAtUnix = f.integer(f.need(doc, "saved_at_unix", ""), "saved_at_unix", 0, std::int64_t{1} << 53);
  m.pid = f.integer(f.need(doc, "pid", ""), "pid", 0, std::int64_t{1} << 31);
  m.projectFile = f.string(f.need(doc, "project", ""), "project");
  if (m.projectFile != projectFileName(m.generation)) f.fail("project", "is not " + projectFileName(m.generation));
  const json& model = f.need(doc, "model", "");
  if (!model.is_null()) {
    m.modelFile = f.string(model, "model");
    if (m.modelFile != modelFileName(m.generation)) f.fail("model", "is not " + modelFileName(m.generation));
  }
  std::error_code ec;
  if (!fs::is_regular_file(folder / m.projectFile, ec))
    throw Error(ExitCode::DataErr, what + ": its project file " + m.projectFile + " is missing");
  if (!m.modelFile.empty() && !fs::is_regular_file(folder / m.modelFile, ec))
    throw Error(ExitCode::DataErr, what + ": its model file " + m.modelFile + " is missing");
  return m;
}

std::string manifestText(const std::string& id, std::uint64_t generation, const AutosaveMeta& meta, bool hasModel) {
  json doc = json::object();
  doc["format"] = kFormat;
  doc["version"] = kAutosaveVersion;
  doc["session"] = id;
  doc["generation"] = generation;
  doc["display_name"] = meta.displayName;
  doc["project_path"] = meta.projectPath.string();
  doc["model_path"] = meta.modelPath.string();
  doc["saved_at_unix"] = unixNow();
  doc["pid"] = static_cast<std::int64_t>(::getpid());
  doc["project"] = projectFileName(generation);
  doc["model"] = hasModel ? json(modelFileName(generation)) : json(nullptr);
  return doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

// Only a lock file (and perhaps temporary files of writeFileAtomic) in the folder: nothing a user could want.
bool onlyLockInside(const fs::path& folder) {
  std::error_code ec;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name != kLockName && name.rfind('.', 0) != 0) return false;
  }
  return !ec;
}

// Removes the files of a session folder whose lock `lock` we hold: the manifest first (from then on nothing is
// offered), the rest, the lock file last, then the folder. Returns false when something could not be removed.
bool removeSessionFolder(const fs::path& folder, LockFd& lock) noexcept {
  bool ok = true;
  std::error_code ec;
  fs::remove(folder / kManifestName, ec);
  if (ec) ok = false;
  std::vector<fs::path> rest;
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().filename() != kLockName) rest.push_back(it->path());
  if (ec) ok = false;
  for (const fs::path& p : rest) {
    fs::remove_all(p, ec);
    if (ec) ok = false;
  }
  if (ok) {
    fs::remove(folder / kLockName, ec);
    lock.reset();
    fs::remove(folder, ec);
    if (ec) ok = false;
  }
  return ok;
}

fs::path folderOf(const fs::path& sessions, const std::string& id) {
  if (!plainName(id) || id.rfind('.', 0) == 0)
    throw Error(ExitCode::Usage, "autosave: " + detail::quote(id) + " is not a session name");
  return sessions / id;
}

LockFd lockForUse(const fs::path& folder, const std::string& id) {
  LockFd lock;
  std::string err;
  switch (tryLock(folder, lock, err)) {
    case LockState::Taken:
    case LockState::Missing: {
      std::error_code ec;
      if (!fs::is_directory(folder, ec))
        throw Error(ExitCode::NoInput, "autosave " + id + " is gone (" + displayPath(folder) + ")");
      return lock;
    }
    case LockState::Busy:
      throw Error(ExitCode::Unavailable, "autosave " + id + " is in use by another running fishmodel");
    case LockState::Failed:
      break;
  }
  throw Error(ExitCode::IoErr, "autosave " + id + ": " + err);
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// AutosaveSession

AutosaveSession::AutosaveSession(AutosaveSession&& o) noexcept
    : m_fd(std::exchange(o.m_fd, -1)),
      m_id(std::move(o.m_id)),
      m_folder(std::move(o.m_folder)),
      m_generation(std::exchange(o.m_generation, 0)),
      m_hadModel(std::exchange(o.m_hadModel, false)),
      m_ownerPid(std::exchange(o.m_ownerPid, 0)) {}

AutosaveSession& AutosaveSession::operator=(AutosaveSession&& o) noexcept {
  if (this != &o) {
    close();
    m_fd = std::exchange(o.m_fd, -1);
    m_id = std::move(o.m_id);
    m_folder = std::move(o.m_folder);
    m_generation = std::exchange(o.m_generation, 0);
    m_hadModel = std::exchange(o.m_hadModel, false);
    m_ownerPid = std::exchange(o.m_ownerPid, 0);
  }
  return *this;
}

AutosaveSession::~AutosaveSession() { close(); }

bool AutosaveSession::ownedHere() const { return valid() && m_ownerPid == ::getpid(); }

void AutosaveSession::close() noexcept {
  if (m_fd < 0) return;
  if (ownedHere() && m_generation == 0) {
    // Nothing to recover: tidy the session away. The lock file goes while we still hold it; a process that opened
    // it just before sees the unlink (tryLock compares inodes) and leaves the folder alone.
    LockFd lock(std::exchange(m_fd, -1));
    removeSessionFolder(m_folder, lock);
  } else {
    // A forked child only drops its copy of the descriptor (closing it does not release the parent's lock).
    ::close(std::exchange(m_fd, -1));
  }
  m_generation = 0;
}

void AutosaveSession::save(const Project& project, const FishModel* model, const AutosaveMeta& meta) {
  if (!ownedHere()) throw Error(ExitCode::Software, "autosave: no session in this process");
  const std::uint64_t generation = m_generation + 1;
  const fs::path projectPath = m_folder / projectFileName(generation);
  const fs::path modelPath = m_folder / modelFileName(generation);
  try {
    saveProject(project, projectPath);
    if (model) saveModel(*model, modelPath);
  } catch (...) {  // the manifest still names the previous generation, which stays whole
    std::error_code ec;
    fs::remove(projectPath, ec);
    fs::remove(modelPath, ec);
    throw;
  }
  // Not inside the clean-up above: writeFileAtomic can throw after its rename (the folder fsync failed), when the
  // manifest on disk already names this generation, whose files must then stay. A failure before the rename leaves
  // the previous manifest, and the next save() writes these names again.
  writeFileAtomic(m_folder / kManifestName, manifestText(m_id, generation, meta, model != nullptr));
  // The new generation is the one offered now; the old one's files go.
  if (m_generation > 0) {
    std::error_code ec;
    fs::remove(m_folder / projectFileName(m_generation), ec);
    if (m_hadModel) fs::remove(m_folder / modelFileName(m_generation), ec);
  }
  m_generation = generation;
  m_hadModel = model != nullptr;
}

bool AutosaveSession::discard() noexcept {
  if (!ownedHere() || m_generation == 0) return true;
  std::error_code ec;
  fs::remove(m_folder / kManifestName, ec);
  if (ec) return false;  // still offered: keep the files it names
  bool ok = true;
  fs::remove(m_folder / projectFileName(m_generation), ec);
  if (ec) ok = false;
  if (m_hadModel) {
    fs::remove(m_folder / modelFileName(m_generation), ec);
    if (ec) ok = false;
  }
  m_generation = 0;
  m_hadModel = false;
  return ok;
}

// ---------------------------------------------------------------------------------------------------------------
// AutosaveStore

fs::path AutosaveStore::defaultFolder() {
  return xdgBaseFolder("XDG_STATE_HOME", fs::path(".local") / "state") / "fishmodel";
}

AutosaveStore::AutosaveStore(fs::path folder) : m_folder(std::move(folder)) {}

AutosaveSession AutosaveStore::begin() {
  const fs::path sessions = sessionsDir();
  makeDirs(sessions);
  const std::string id = std::to_string(::getpid()) + "-" + randomHex16();
  const fs::path building = sessions / (kNewPrefix + id);
  const fs::path folder = sessions / id;
  auto fail = [&](const std::string& what, int err) -> Error {
    std::error_code ec;
    fs::remove_all(building, ec);
    return Error(ExitCode::CantCreate, "autosave: " + what + ": " + sysError(err));
  };
  if (::mkdir(building.c_str(), 0700) != 0) throw fail("cannot create " + displayPath(building), errno);
  const fs::path lockPath = building / kLockName;
  LockFd lock(::open(lockPath.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600));
  if (lock.get() < 0) throw fail("cannot create " + displayPath(lockPath), errno);
  if (::flock(lock.get(), LOCK_EX | LOCK_NB) != 0) throw fail("cannot lock " + displayPath(lockPath), errno);
  const std::string text = "pid " + std::to_string(::getpid()) + "\nstarted " + std::to_string(unixNow()) + "\n";
  if (::write(lock.get(), text.data(), text.size()) != static_cast<ssize_t>(text.size()))
    throw fail("cannot write " + displayPath(lockPath), errno);
  if (::rename(building.c_str(), folder.c_str()) != 0) throw fail("cannot rename " + displayPath(building), errno);
  AutosaveSession s;
  s.m_fd = lock.release();
  s.m_id = id;
  s.m_folder = folder;
  s.m_ownerPid = ::getpid();
  return s;
}

std::vector<Recoverable> AutosaveStore::recoverable(std::vector<std::string>* messages) const {
  std::vector<Recoverable> out;
  auto note = [&](const std::string& m) {
    if (messages) messages->push_back(detail::sanitizeLine(m));
  };
  const fs::path sessions = sessionsDir();
  std::error_code ec;
  if (!fs::exists(sessions, ec)) return out;
  std::vector<fs::path> entries;
  for (fs::directory_iterator it(sessions, ec), end; !ec && it != end; it.increment(ec)) entries.push_back(it->path());
  if (ec) {
    note("autosave: cannot list " + displayPath(sessions) + ": " + ec.message());
    return out;
  }
  for (const fs::path& folder : entries) {
    const std::string id = folder.filename().string();
    try {
      if (!fs::is_directory(folder, ec) || ec) continue;  // not ours
      LockFd lock;
      std::string err;
      const LockState state = tryLock(folder, lock, err);
      if (state == LockState::Busy) continue;  // a live instance
      if (state == LockState::Failed) {
        note("autosave: " + err);
        continue;
      }
      if (id.rfind(kNewPrefix, 0) == 0) {
        // A session that died while being built: never saved anything. Left alone while young (see kNewFolderGrace).
        const auto age = fs::file_time_type::clock::now() - fs::last_write_time(folder, ec);
        if (state == LockState::Taken && !ec && age > kNewFolderGrace && onlyLockInside(folder))
          removeSessionFolder(folder, lock);
        continue;
      }
      const bool hasManifest = fs::exists(folder / kManifestName, ec);
      if (!hasManifest) {
        if (state == LockState::Taken && onlyLockInside(folder)) {
          removeSessionFolder(folder, lock);  // a session that ended without ever saving (or was discarded)
          continue;
        }
        if (state == LockState::Missing && onlyLockInside(folder)) continue;  // being tidied away right now
      }
      Recoverable r;
      r.session = id;
      r.folder = folder;
      if (!hasManifest) {
        r.error = "incomplete autosave (the editor stopped before its manifest was written)";
      } else {
        try {
          const Manifest m = readManifest(folder, id);
          r.meta = m.meta;
          r.savedAtUnix = m.savedAtUnix;
          r.pid = m.pid;
          r.hasModel = !m.modelFile.empty();
        } catch (const Error& e) {
          r.error = detail::sanitizeLine(e.what());
        }
      }
      struct stat st {};
      if (r.savedAtUnix == 0 && ::stat(folder.c_str(), &st) == 0)
        r.savedAtUnix = st.st_mtime;  // for a broken set: when its folder last changed
      out.push_back(std::move(r));
    } catch (const std::exception& e) {
      note("autosave: " + displayPath(folder) + ": " + e.what());
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Recoverable& a, const Recoverable& b) {
    return a.savedAtUnix != b.savedAtUnix ? a.savedAtUnix > b.savedAtUnix : a.session < b.session;
  });
  return out;
}

namespace {

// Loads the set in `folder` whose lock the caller holds (or which has no lock file). `generation` receives the
// manifest's generation, `hasModel` whether it has a model.
RecoveredDocument loadSet(const fs::path& folder, const Recoverable& r, std::uint64_t& generation, bool& hasModel) {
  std::error_code ec;
  if (!fs::exists(folder / kManifestName, ec))
    throw Error(ExitCode::DataErr, "autosave " + r.session + ": " + (r.error.empty() ? "no manifest" : r.error));
  Manifest m;
  RecoveredDocument d;
  try {
    m = readManifest(folder, r.session);  // DataErr names the problem
    d.meta = m.meta;
    d.project = loadProject(folder / m.projectFile);
    if (!m.modelFile.empty()) d.model = loadModel(folder / m.modelFile);
  } catch (const Error& e) {
    throw Error(ExitCode::DataErr, "autosave " + r.session + ": " + e.what());
  }
  generation = m.generation;
  hasModel = !m.modelFile.empty();
  return d;
}

}  // namespace

RecoveredDocument AutosaveStore::load(const Recoverable& r) const {
  const fs::path folder = folderOf(sessionsDir(), r.session);
  LockFd lock = lockForUse(folder, r.session);
  std::uint64_t generation = 0;
  bool hasModel = false;
  return loadSet(folder, r, generation, hasModel);
}

std::pair<AutosaveSession, RecoveredDocument> AutosaveStore::resume(const Recoverable& r) const {
  const fs::path folder = folderOf(sessionsDir(), r.session);
  LockFd lock = lockForUse(folder, r.session);
  if (lock.get() < 0) {
    // A set without a lock file (never written by this code, but harmless): give it one.
    const fs::path lockPath = folder / kLockName;
    lock = LockFd(::open(lockPath.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC | O_NOFOLLOW, 0600));
    if (lock.get() < 0 || ::flock(lock.get(), LOCK_EX | LOCK_NB) != 0)
      throw Error(ExitCode::Unavailable, "autosave " + r.session + ": cannot take its lock: " + sysError(errno));
  }
  std::uint64_t generation = 0;
  bool hasModel = false;
  RecoveredDocument d = loadSet(folder, r, generation, hasModel);
  AutosaveSession s;
  s.m_fd = lock.release();
  s.m_id = r.session;
  s.m_folder = folder;
  s.m_generation = generation;
  s.m_hadModel = hasModel;
  s.m_ownerPid = ::getpid();
  return {std::move(s), std::move(d)};
}

void AutosaveStore::discard(const Recoverable& r) const {
  const fs::path folder = folderOf(sessionsDir(), r.session);
  std::error_code ec;
  if (!fs::exists(folder, ec)) return;  // already gone
  LockFd lock = lockForUse(folder, r.session);
  if (!removeSessionFolder(folder, lock))
    throw Error(ExitCode::IoErr, "autosave " + r.session + ": cannot remove every file of " + displayPath(folder));
}

}  // namespace fish::io
