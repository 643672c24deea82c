// The model database: a folder of .glb model files and its index.json cache (see model_database.h).
#include "model_database.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <system_error>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/json_util.h"
#include "io/model_file.h"
#include "io/sha256.h"

namespace fish::io {

namespace fs = std::filesystem;

namespace {

constexpr int kIndexVersion = 1;
constexpr const char* kIndexName = "index.json";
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
};

std::vector<FileStat> scanFolder(const fs::path& folder) {
  std::vector<FileStat> out;
  std::error_code ec;
  fs::directory_iterator it(folder, ec), end;
  if (ec) throw Error(ExitCode::NoInput, displayPath(folder) + ": cannot list the folder: " + ec.message());
  for (; it != end; it.increment(ec)) {
    if (ec) throw Error(ExitCode::NoInput, displayPath(folder) + ": cannot list the folder: " + ec.message());
    const fs::path p = it->path();
    const std::string fname = p.filename().string();
    // Hidden files include writeFileAtomic's temporaries (".<name>.tmp-...").
    if (fname.empty() || fname[0] == '.' || p.extension() != ".glb") continue;
    std::error_code e2;
    if (!it->is_regular_file(e2)) continue;
    FileStat s;
    s.name = p.stem().string();
    s.file = fs::absolute(p, e2);
    s.size = it->file_size(e2);
    if (e2) continue;  // vanished meanwhile
    const auto t = it->last_write_time(e2);
    if (e2) continue;
    s.mtimeNs = std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
    out.push_back(std::move(s));
  }
  std::sort(out.begin(), out.end(), [](const FileStat& a, const FileStat& b) { return a.name < b.name; });
  return out;
}

// Reads and checks one file: fins, or broken with the loader's message.
ModelEntry inspect(const FileStat& s) {
  ModelEntry e;
  e.name = s.name;
  e.file = s.file;
  e.size = s.size;
  e.mtimeNs = s.mtimeNs;
  try {
    const std::string bytes = readFileLimited(s.file, kMaxModelFileBytes);
    const auto span = std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    e.sha256 = sha256Hex(span);
    const FishModel m = decodeModelGlb(span, displayPath(s.file));
    for (const FinModel& f : m.fins) e.fins.push_back(f.kind);
  } catch (const Error& err) {
    e.broken = true;
    e.error = detail::sanitizeLine(err.what());
    e.fins.clear();
  }
  return e;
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
                      {"sha256", e.sha256},
                      {"fins", fins},
                      {"error", e.broken ? nlohmann::json(e.error) : nlohmann::json(nullptr)}});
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
      e.file = fs::absolute(folder / file);
      e.size = m.at("size").get<std::uint64_t>();
      e.mtimeNs = m.at("mtime_ns").get<std::int64_t>();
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
  if (!fs::exists(m_folder, ec)) {
    if (!create) throw Error(ExitCode::NoInput, shown + ": no such model database folder");
    fs::create_directories(m_folder, ec);
    if (ec) throw Error(ExitCode::CantCreate, shown + ": cannot create the model database folder: " + ec.message());
  }
  if (!fs::is_directory(m_folder, ec)) throw Error(ExitCode::CantCreate, shown + ": not a folder");
  m_folder = fs::absolute(m_folder, ec);
  refresh();
}

bool ModelDatabase::indexMatchesFolder() {
  const std::vector<FileStat> files = scanFolder(m_folder);
  if (files.size() != m_entries.size()) return false;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const ModelEntry& e = m_entries[i];
    if (files[i].name != e.name || files[i].size != e.size || files[i].mtimeNs != e.mtimeNs) return false;
  }
  return true;
}

void ModelDatabase::rebuild() {
  // Keep what is still valid of the old entries (same file, size, mtime); re-read only what changed.
  std::map<std::string, ModelEntry> old;
  for (ModelEntry& e : m_entries) old.emplace(e.name, std::move(e));
  std::vector<ModelEntry> fresh;
  for (const FileStat& s : scanFolder(m_folder)) {
    const auto it = old.find(s.name);
    if (it != old.end() && it->second.size == s.size && it->second.mtimeNs == s.mtimeNs) {
      it->second.file = s.file;
      fresh.push_back(std::move(it->second));
    } else {
      fresh.push_back(inspect(s));
    }
  }
  m_entries = std::move(fresh);
}

void ModelDatabase::writeIndex() { writeFileAtomic(m_folder / kIndexName, toJson(m_entries).dump(1) + "\n"); }

void ModelDatabase::refresh() {
  if (!m_loaded) {
    m_entries.clear();
    bool parsedOk = false;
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
    if (!parsedOk || !indexMatchesFolder()) {
      rebuild();
      try {
        writeIndex();
      } catch (const Error&) {
        // A read-only database still lists; the index is only a cache.
      }
    }
    return;
  }
  if (!indexMatchesFolder()) {
    rebuild();
    try {
      writeIndex();
    } catch (const Error&) {
    }
  }
}

const std::vector<ModelEntry>& ModelDatabase::list() {
  refresh();
  return m_entries;
}

std::string ModelDatabase::uniqueName(const std::string& base, bool explicitName) {
  auto taken = [&](const std::string& n) {
    std::error_code ec;
    if (fs::exists(m_folder / (n + ".glb"), ec)) return true;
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

std::string ModelDatabase::add(const fs::path& glb, const std::string& name) {
  refresh();
  const std::string bytes = readFileLimited(glb, kMaxModelFileBytes);
  const auto span = std::span(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  (void)decodeModelGlb(span, displayPath(glb));  // refuse what would be listed broken
  const std::string n = name.empty() ? uniqueName(glb.stem().string(), false) : uniqueName(name, true);
  writeFileAtomic(m_folder / (n + ".glb"), span);
  refresh();
  return n;
}

std::string ModelDatabase::addModel(const FishModel& model, const std::string& name) {
  refresh();
  const std::string n = name.empty() ? uniqueName("model", false) : uniqueName(name, true);
  saveModel(model, m_folder / (n + ".glb"));
  refresh();
  return n;
}

void ModelDatabase::remove(const std::string& name) {
  refresh();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == name; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(name) + " in the database");
  std::error_code ec;
  fs::remove(it->file, ec);
  if (ec) throw Error(ExitCode::IoErr, displayPath(it->file) + ": cannot remove: " + ec.message());
  syncFolder(m_folder);  // the unlink survives a crash before the index is rewritten
  refresh();
}

void ModelDatabase::rename(const std::string& from, const std::string& to) {
  refresh();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == from; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(from) + " in the database");
  if (from == to) return;
  const std::string n = uniqueName(to, true);
  const fs::path dest = m_folder / (n + ".glb");
  // RENAME_NOREPLACE: a file that appeared under the new name since uniqueName looked is never overwritten.
  if (::renameat2(AT_FDCWD, it->file.c_str(), AT_FDCWD, dest.c_str(), RENAME_NOREPLACE) != 0) {
    const int err = errno;
    if (err == EEXIST) usage("a model named " + detail::quote(n) + " already exists");
    throw Error(ExitCode::IoErr, displayPath(it->file) + ": cannot rename: " + std::strerror(err));
  }
  syncFolder(m_folder);
  refresh();
}

FishModel ModelDatabase::load(const std::string& name) {
  refresh();
  const auto it = std::find_if(m_entries.begin(), m_entries.end(), [&](const ModelEntry& e) { return e.name == name; });
  if (it == m_entries.end()) usage("no model named " + detail::quote(name) + " in the database");
  return loadModel(it->file);
}

std::vector<ModelDatabase::Loaded> ModelDatabase::loadAll() {
  refresh();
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
