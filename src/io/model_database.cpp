// The model database: a folder of .glb model files and its index.json cache (see model_database.h).
#include "model_database.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <optional>
#include <system_error>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/folder_lock.h"
#include "io/json_util.h"
#include "io/model_file.h"
#include "io/sha256.h"

namespace fish::io {

namespace fs = std::filesystem;

namespace {

constexpr int kIndexVersion = 1;
constexpr const char* kIndexName = "index.json";
constexpr const char* kLockName = ".lock";
constexpr std::uint64_t kMaxIndexBytes = std::uint64_t{64} << 20;
constexpr std::size_t kMaxNameLength = 64;

[[noreturn]] void usage(const std::string& m) { throw Error(ExitCode::Usage, m); }

bool nameChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == '-';
}

// What a directory scan sees of one .glb.
struct FileStat {
  std::string name;
  fs::path file;
  std::uint64_t size = 0;
  std::int64_t mtimeNs = 0;
  std::int64_t ctimeNs = 0;
  std::uint64_t inode = 0;
  bool readable = true;
};

std::int64_t nanoseconds(const timespec& t) { return std::int64_t(t.tv_sec) * 1'000'000'000 + t.tv_nsec; }

std::vector<FileStat> scanFolder(const fs::path& folder) {
  std::vector<FileStat> out;
  std::error_code ec;
  fs::directory_iterator it(folder, ec), end;
  if (ec) throw Error(ExitCode::NoInput, displayPath(folder) + ": cannot list the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw Error(ExitCode::NoInput, displayPath(folder) + ": cannot list the folder: " + ec.message());
    const fs::path p = it->path();
    const std::string fname = p.filename().string();
    // Hidden files include writeFileAtomic's temporaries (".<name>.tmp-...") and the lock file. A name that is not
    // printable UTF-8 could be neither shown on one line nor written as JSON: not a model of the database.
    if (fname.empty() || fname[0] == '.' || p.extension() != ".glb" || !isPrintableUtf8(fname)) continue;
    struct stat st {};
    if (::stat(p.c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;  // vanished meanwhile, or not a file
    FileStat s;
    s.name = p.stem().string();
    s.file = folder / fname;  // the folder is absolute
    s.size = static_cast<std::uint64_t>(st.st_size);
    // The filesystem clock's epoch, as fs::last_write_time gives it (the index of earlier versions holds these).
    const std::chrono::system_clock::time_point written(
        std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(nanoseconds(st.st_mtim))));
    s.mtimeNs = std::chrono::duration_cast<std::chrono::nanoseconds>(
                    fs::file_time_type::clock::from_sys(written).time_since_epoch())
                    .count();
    s.ctimeNs = nanoseconds(st.st_ctim);
    s.inode = static_cast<std::uint64_t>(st.st_ino);
    s.readable = ::access(p.c_str(), R_OK) == 0;
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const FileStat& a, const FileStat& b) { return a.name < b.name; });
  return out;
}

ModelEntry entryOf(const FileStat& s) {
  ModelEntry e;
  e.name = s.name;
  e.file = s.file;
  e.size = s.size;
  e.mtimeNs = s.mtimeNs;
  e.ctimeNs = s.ctimeNs;
  e.inode = s.inode;
  return e;
}

// Reads one file: its bytes, or a broken + unreadable entry with the reader's message.
std::optional<std::string> readModelFile(const FileStat& s, ModelEntry& e) {
  try {
    return readFileLimited(s.file, kMaxModelFileBytes);
  } catch (const Error& err) {
    e.broken = true;
    e.unreadable = err.code() == ExitCode::NoInput;  // too large (DataErr) stays broken until it changes
    e.error = detail::sanitizeLine(err.what());
    e.fins.clear();
    return std::nullopt;
  }
}

// Checks one file's bytes: fins, or broken with the loader's message.
void inspectBytes(const std::string& bytes, ModelEntry& e) {
  const auto span = std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  e.sha256 = sha256Hex(span);
  e.fins.clear();
  e.broken = false;
  e.unreadable = false;
  e.error.clear();
  try {
    const FishModel m = decodeModelGlb(span, displayPath(e.file));
    for (const FinModel& f : m.fins) e.fins.push_back(f.kind);
  } catch (const Error& err) {
    e.broken = true;
    e.error = detail::sanitizeLine(err.what());
    e.fins.clear();
  }
}

ModelEntry inspect(const FileStat& s) {
  ModelEntry e = entryOf(s);
  if (const std::optional<std::string> bytes = readModelFile(s, e)) inspectBytes(*bytes, e);
  return e;
}

// The entry may be kept as the index has it: the same file, unchanged, as readable as it was.
bool unchanged(const ModelEntry& e, const FileStat& s) {
  return e.name == s.name && e.size == s.size && e.mtimeNs == s.mtimeNs && e.ctimeNs == s.ctimeNs &&
         e.inode == s.inode && e.unreadable == !s.readable;
}

nlohmann::json toJson(const std::vector<ModelEntry>& entries) {
  nlohmann::json models = nlohmann::json::array();
  for (const ModelEntry& e : entries) {
    nlohmann::json fins = nlohmann::json::array();
    for (const Part p : e.fins) fins.push_back(std::string(partName(p)));
    models.push_back({{"name", e.name},
                      {"file", e.file.filename().string()},
                      {"size", e.size},
                      {"mtime_ns", e.mtimeNs},
                      {"ctime_ns", e.ctimeNs},
                      {"inode", e.inode},
                      {"sha256", e.sha256},
                      {"fins", fins},
                      {"error", e.broken ? nlohmann::json(e.error) : nlohmann::json(nullptr)},
                      {"unreadable", e.unreadable}});
  }
  return {{"version", kIndexVersion}, {"models", models}};
}

// Parses index.json; false for anything unexpected (the caller rebuilds).
bool fromJson(const std::string& text, const fs::path& folder, std::vector<ModelEntry>& out) {
  nlohmann::json doc;
  detail::JsonParseError err;
  if (!detail::parseJsonTracked(text, doc, err, detail::JsonLimits{16, 1'000'000})) return false;
  try {
    if (!doc.is_object() || doc.value("version", 0) != kIndexVersion || !doc.contains("models") ||
        !doc["models"].is_array())
      return false;
    for (const nlohmann::json& m : doc["models"]) {
      ModelEntry e;
      e.name = m.at("name").get<std::string>();
      const std::string file = m.at("file").get<std::string>();
      if (file != e.name + ".glb" || file.find('/') != std::string::npos) return false;
      e.file = folder / file;  // the folder is absolute
      e.size = m.at("size").get<std::uint64_t>();
      e.mtimeNs = m.at("mtime_ns").get<std::int64_t>();
      // Missing in indexes of earlier versions: 0, so the entry is re-hashed once.
      e.ctimeNs = m.value("ctime_ns", std::int64_t{0});
      e.inode = m.value("inode", std::uint64_t{0});
      e.unreadable = m.value("unreadable", false);
      e.sha256 = m.at("sha256").get<std::string>();
      for (const nlohmann::json& f : m.at("fins")) {
        const auto p = parsePart(f.get<std::string>());
        if (!p || *p == Part::Body) return false;
        e.fins.push_back(*p);
      }
      const nlohmann::json& er = m.at("error");
      if (!er.is_null()) {
        e.broken = true;
        e.error = er.get<std::string>();
      }
      out.push_back(std::move(e));
    }
  } catch (const nlohmann::json::exception&) {
    return false;
  }
  return true;
}

}  // namespace

fs::path defaultDatabasePath() {
  try {
    return xdgBaseFolder("XDG_DATA_HOME", fs::path(".local") / "share") / "fishmodel" / "models";
  } catch (const Error&) {
    usage("no model database folder: set XDG_DATA_HOME or HOME, or pass --db DIR");
  }
}

bool isValidModelName(const std::string& name) {
  if (name.empty() || name.size() > kMaxNameLength || name[0] == '.' || name[0] == '-') return false;
  return std::all_of(name.begin(), name.end(), nameChar);
}

std::string sanitizeModelName(const std::string& text) {
  std::string s;
  for (const char c : text) s += nameChar(c) ? c : '_';
  while (!s.empty() && (s[0] == '.' || s[0] == '-')) s.erase(0, 1);
  if (s.size() > kMaxNameLength) s.resize(kMaxNameLength);
  if (s.empty()) s = "model";
  return s;
}

ModelDatabase::ModelDatabase(fs::path folder, bool create) : m_folder(std::move(folder)) {
  std::error_code ec;
  const std::string shown = displayPath(m_folder);
  struct stat st {};
  if (::stat(m_folder.c_str(), &st) != 0) {
    const int err = errno;
    if (err != ENOENT)
      throw Error(create ? ExitCode::CantCreate : ExitCode::NoInput,
                  shown + ": cannot open the model database folder: " + std::strerror(err));
    if (!create) throw Error(ExitCode::NoInput, shown + ": no such model database folder");
    fs::create_directories(m_folder, ec);
    if (ec) throw Error(ExitCode::CantCreate, shown + ": cannot create the model database folder: " + ec.message());
    if (::stat(m_folder.c_str(), &st) != 0)
      throw Error(ExitCode::CantCreate, shown + ": cannot create the model database folder: " + std::strerror(errno));
  }
  if (!S_ISDIR(st.st_mode)) throw Error(ExitCode::CantCreate, shown + ": not a folder");
  fs::path abs = fs::absolute(m_folder, ec);
  if (ec) throw Error(ExitCode::NoInput, shown + ": cannot open the model database folder: " + ec.message());
  m_folder = std::move(abs);
  refresh();
}

bool ModelDatabase::removeIfEmpty(const fs::path& folder) {
  const fs::path lockFile = folder / kLockName;
  const int fd = ::open(lockFile.c_str(), O_RDWR | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) return false;
  bool removed = false;
  if (::flock(fd, LOCK_EX | LOCK_NB) == 0) {
    std::error_code ec;
    bool onlyOurs = true;
    for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string n = it->path().filename().string();
      if (n != kLockName && n != kIndexName) onlyOurs = false;
    }
    if (!ec && onlyOurs) {
      ::unlink((folder / kIndexName).c_str());
      ::unlink(lockFile.c_str());
      removed = ::rmdir(folder.c_str()) == 0;
    }
  }
  ::close(fd);
  return removed;
}

FolderLock ModelDatabase::lock(bool exclusive) const {
  return FolderLock::onFile(m_folder / kLockName, exclusive ? FolderLock::Mode::Exclusive : FolderLock::Mode::Shared);
}

bool ModelDatabase::indexMatchesFolder() {
  const std::vector<FileStat> files = scanFolder(m_folder);
  if (files.size() != m_entries.size()) return false;
  for (std::size_t i = 0; i < files.size(); ++i)
    if (!unchanged(m_entries[i], files[i])) return false;
  return true;
}

void ModelDatabase::rebuild() {
  // Keep what is still valid of the old entries; re-read only what changed.
  std::map<std::string, ModelEntry> old;
  for (ModelEntry& e : m_entries) old.emplace(e.name, std::move(e));
  std::vector<ModelEntry> fresh;
  for (const FileStat& s : scanFolder(m_folder)) {
    const auto it = old.find(s.name);
    if (it == old.end()) {
      fresh.push_back(inspect(s));
      continue;
    }
    ModelEntry& was = it->second;
    if (unchanged(was, s)) {
      was.file = s.file;
      fresh.push_back(std::move(was));
      continue;
    }
    ModelEntry e = entryOf(s);
    const std::optional<std::string> bytes = readModelFile(s, e);
    if (!bytes) {
      fresh.push_back(std::move(e));
      continue;
    }
    // Same size and mtime but a new inode or ctime (replaced in place, mtime put back; a chmod): the content hash
    // decides whether the old entry still describes the file.
    if (!was.unreadable && was.size == s.size && was.mtimeNs == s.mtimeNs &&
        sha256Hex(std::string_view(*bytes)) == was.sha256) {
      e.sha256 = was.sha256;
      e.fins = was.fins;
      e.broken = was.broken;
      e.error = was.error;
    } else {
      inspectBytes(*bytes, e);
    }
    fresh.push_back(std::move(e));
  }
  m_entries = std::move(fresh);
}

void ModelDatabase::writeIndex() {
  writeFileAtomic(m_folder / kIndexName, toJson(m_entries).dump(1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
}

void ModelDatabase::refresh() {
  const FolderLock held = lock(false);
  refreshLocked();
}

void ModelDatabase::refreshLocked() {
  bool parsedOk = true;
  if (!m_loaded) {
    m_entries.clear();
    parsedOk = false;
    try {
      const std::string text = readFileLimited(m_folder / kIndexName, kMaxIndexBytes);
      std::vector<ModelEntry> parsed;
      if (fromJson(text, m_folder, parsed)) {
        std::sort(parsed.begin(), parsed.end(),
                  [](const ModelEntry& a, const ModelEntry& b) { return a.name < b.name; });
        m_entries = std::move(parsed);
        parsedOk = true;
      }
    } catch (const Error&) {
      // Missing or unreadable index: rebuilt below.
    }
    m_loaded = true;
  }
  if (!parsedOk || !indexMatchesFolder()) {
    rebuild();
    try {
      writeIndex();
    } catch (const Error&) {
      // A read-only database still lists; the index is only a cache.
    }
  }
}

const std::vector<ModelEntry>& ModelDatabase::list() {
  refresh();
  return m_entries;
}

std::string ModelDatabase::uniqueName(const std::string& base, bool explicitName) {
  auto taken = [&](const std::string& n) {
    struct stat st {};
    if (::lstat((m_folder / (n + ".glb")).c_str(), &st) == 0) return true;
    return std::any_of(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == n; });
  };
  if (explicitName) {
    if (!isValidModelName(base))
      usage("bad model name " + detail::quote(base) +
            ": use 1..64 of A-Z a-z 0-9 _ . -, not starting with . or -");
    if (taken(base)) usage("a model named " + detail::quote(base) + " already exists");
    return base;
  }
  const std::string b = sanitizeModelName(base);
  if (!taken(b)) return b;
  for (int i = 2;; ++i) {
    std::string suffix = "-" + std::to_string(i);
    std::string n = b.substr(0, kMaxNameLength - suffix.size()) + suffix;
    if (!taken(n)) return n;
  }
}

std::string ModelDatabase::store(std::span<const std::uint8_t> bytes, const std::string& base, bool explicitName) {
  const FolderLock held = lock(true);
  refreshLocked();
  for (;;) {
    const std::string n = uniqueName(base, explicitName);
    // Never over an existing file: one that appeared since uniqueName looked (copied in by hand) keeps its place.
    if (writeFileAtomicNoReplace(m_folder / (n + ".glb"), bytes)) {
      refreshLocked();
      return n;
    }
    if (explicitName) usage("a model named " + detail::quote(n) + " already exists");
  }
}

std::string ModelDatabase::add(const fs::path& glb, const std::string& name) {
  // Read and checked before the lock: other processes wait only for the write.
  const std::string bytes = readFileLimited(glb, kMaxModelFileBytes);
  const auto span = std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  (void)decodeModelGlb(span, displayPath(glb));  // refuse what would be listed broken
  if (!name.empty()) return store(span, name, true);
  return store(span, glb.stem().string(), false);
}

std::string ModelDatabase::addModel(const FishModel& model, const std::string& name) {
  const std::vector<std::uint8_t> bytes = encodeModelGlb(model, bodyMesh(model), finMeshes(model));
  if (!name.empty()) return store(bytes, name, true);
  return store(bytes, "model", false);
}

void ModelDatabase::remove(const std::string& name) {
  const FolderLock held = lock(true);
  refreshLocked();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == name; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(name) + " in the database");
  if (::unlink(it->file.c_str()) != 0 && errno != ENOENT)
    throw Error(ExitCode::IoErr, displayPath(it->file) + ": cannot remove: " + std::strerror(errno));
  syncFolder(m_folder);  // the unlink survives a crash before the index is rewritten
  refreshLocked();
}

void ModelDatabase::rename(const std::string& from, const std::string& to) {
  const FolderLock held = lock(true);
  refreshLocked();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == from; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(from) + " in the database");
  if (from == to) return;
  const std::string n = uniqueName(to, true);
  const fs::path dest = m_folder / (n + ".glb");
  // No-replace: a file that appeared under the new name since uniqueName looked is never overwritten.
  if (const int err = renameNoReplace(it->file, dest)) {
    if (err == EEXIST) usage("a model named " + detail::quote(n) + " already exists");
    throw Error(ExitCode::IoErr, displayPath(it->file) + ": cannot rename: " + std::strerror(err));
  }
  syncFolder(m_folder);
  refreshLocked();
}

FishModel ModelDatabase::load(const std::string& name) {
  const FolderLock held = lock(false);
  refreshLocked();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == name; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(name) + " in the database");
  return loadModel(it->file);
}

std::vector<ModelDatabase::Loaded> ModelDatabase::loadAll() {
  const FolderLock held = lock(false);
  refreshLocked();
  std::vector<Loaded> out;
  for (const ModelEntry& e : m_entries) {
    if (e.broken) continue;
    out.push_back({e.name, loadModel(e.file)});
  }
  return out;
}

std::vector<ModelDatabase::LoadedCanonical> ModelDatabase::loadAllCanonical() {
  std::vector<LoadedCanonical> out;
  for (Loaded& l : loadAll()) out.push_back({l.name, toCanonical(l.model)});
  return out;
}

}  // namespace fish::io
