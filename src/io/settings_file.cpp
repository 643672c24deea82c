// UI settings file (see settings_file.h).
#include "io/settings_file.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <system_error>

#include <nlohmann/json.hpp>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/json_util.h"

namespace fish::io {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kFormat = "fishmodel-settings";
constexpr std::uint64_t kMaxSettingsBytes = std::uint64_t{1} << 20;
constexpr float kMinOverlayOpacity = 0.0f;
constexpr float kMaxOverlayOpacity = 1.0f;

float clampFloat(double v, float lo, float hi) {
  return static_cast<float>(std::clamp(v, static_cast<double>(lo), static_cast<double>(hi)));
}

Settings clamped(Settings s) {
  s.autosaveSeconds = clampAutosaveSeconds(s.autosaveSeconds);
  s.brushRadius = std::isfinite(s.brushRadius)
                      ? clampFloat(s.brushRadius, kSettingsMinBrushRadius, kSettingsMaxBrushRadius)
                      : Settings{}.brushRadius;
  s.overlayOpacity = std::isfinite(s.overlayOpacity)
                         ? clampFloat(s.overlayOpacity, kMinOverlayOpacity, kMaxOverlayOpacity)
                         : Settings{}.overlayOpacity;
  std::vector<fs::path> recent;
  for (const fs::path& p : s.recentFiles)
    if (!p.empty() && std::find(recent.begin(), recent.end(), p) == recent.end() && recent.size() < kMaxRecentFiles)
      recent.push_back(p);
  s.recentFiles = std::move(recent);
  return s;
}

// Reads the fields of a parsed settings document into `s`, one warning per field it could not take.
void readFields(const json& doc, Settings& s, std::vector<std::string>& problems) {
  auto bad = [&](const char* key, const std::string& what) { problems.push_back(std::string(key) + " " + what); };
  if (auto it = doc.find("format"); it != doc.end() && !(it->is_string() && *it == kFormat))
    bad("format", "is not \"" + std::string(kFormat) + "\"");
  if (auto it = doc.find("version"); it != doc.end() && !it->is_number())
    bad("version", "is not a number");
  if (auto it = doc.find("autosave_seconds"); it != doc.end()) {
    if (it->is_number() && std::isfinite(it->get<double>()))
      s.autosaveSeconds = clampAutosaveSeconds(std::llround(std::clamp(it->get<double>(), -1e9, 1e9)));
    else
      bad("autosave_seconds", "is not a number (" + detail::describe(*it) + ")");
  }
  if (auto it = doc.find("recent_files"); it != doc.end()) {
    if (!it->is_array()) {
      bad("recent_files", "is not an array (" + detail::describe(*it) + ")");
    } else {
      std::vector<fs::path> recent;
      for (const json& e : *it)
        if (e.is_string())
          recent.emplace_back(e.get<std::string>());
        else
          bad("recent_files", "has an entry that is not a string (" + detail::describe(e) + ")");
      s.recentFiles = std::move(recent);
    }
  }
  if (auto it = doc.find("last_database_folder"); it != doc.end()) {
    if (it->is_string())
      s.lastDatabaseFolder = it->get<std::string>();
    else
      bad("last_database_folder", "is not a string (" + detail::describe(*it) + ")");
  }
  auto number = [&](const char* key, float& out) {
    if (auto it = doc.find(key); it != doc.end()) {
      if (it->is_number())
        out = static_cast<float>(std::clamp(it->get<double>(), -1e30, 1e30));
      else
        bad(key, "is not a number (" + detail::describe(*it) + ")");
    }
  };
  number("brush_radius", s.brushRadius);
  number("overlay_opacity", s.overlayOpacity);
}

}  // namespace

fs::path defaultSettingsPath() {
  return xdgBaseFolder("XDG_CONFIG_HOME", ".config") / "fishmodel" / "settings.json";
}

int clampAutosaveSeconds(long long seconds) {
  if (seconds <= 0) return 0;
  return static_cast<int>(std::clamp<long long>(seconds, kMinAutosaveSeconds, kMaxAutosaveSeconds));
}

void addRecentFile(Settings& s, const fs::path& path) {
  if (path.empty()) return;
  s.recentFiles.erase(std::remove(s.recentFiles.begin(), s.recentFiles.end(), path), s.recentFiles.end());
  s.recentFiles.insert(s.recentFiles.begin(), path);
  if (s.recentFiles.size() > kMaxRecentFiles) s.recentFiles.resize(kMaxRecentFiles);
}

LoadedSettings loadSettings(const fs::path& path) {
  LoadedSettings out;
  const std::string what = displayPath(path);
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (st.type() == fs::file_type::not_found) return out;  // first run
  std::string text;
  try {
    text = readFileLimited(path, kMaxSettingsBytes);
  } catch (const Error& e) {
    out.warning = detail::sanitizeLine(std::string(e.what()) + "; using the default settings");
    return out;
  }
  json doc;
  detail::JsonParseError perr;
  if (!detail::parseJsonTracked(text, doc, perr, {32, 100000}) || !doc.is_object()) {
    const std::string problem = !perr.message.empty() ? (perr.where.empty() ? "" : perr.where + ": ") + perr.message
                                                      : std::string("is not a JSON object");
    out.warning = detail::sanitizeLine(what + ": " + problem + "; using the default settings");
    return out;
  }
  std::vector<std::string> problems;
  readFields(doc, out.settings, problems);
  out.settings = clamped(std::move(out.settings));
  if (!problems.empty()) {
    std::string w = what + ": ";
    for (std::size_t i = 0; i < problems.size(); ++i) w += (i ? "; " : "") + problems[i];
    out.warning = detail::sanitizeLine(w + "; using the defaults for those");
  }
  return out;
}

std::string serializeSettings(const Settings& in) {
  const Settings s = clamped(in);
  json doc = json::object();
  doc["format"] = kFormat;
  doc["version"] = kSettingsVersion;
  doc["autosave_seconds"] = s.autosaveSeconds;
  json recent = json::array();
  for (const fs::path& p : s.recentFiles) recent.push_back(p.string());
  doc["recent_files"] = std::move(recent);
  doc["last_database_folder"] = s.lastDatabaseFolder.string();
  doc["brush_radius"] = s.brushRadius;
  doc["overlay_opacity"] = s.overlayOpacity;
  // Paths that are not UTF-8 get U+FFFD replacements rather than failing the save.
  return doc.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

void saveSettings(const Settings& settings, const fs::path& path) {
  const std::string text = serializeSettings(settings);
  const fs::path dir = path.parent_path();
  std::error_code ec;
  if (!dir.empty() && !fs::is_directory(dir, ec)) {
    fs::create_directories(dir, ec);
    if (ec) throw Error(ExitCode::CantCreate, "cannot create folder " + displayPath(dir) + ": " + ec.message());
  }
  writeFileAtomic(path, text);
}

}  // namespace fish::io
