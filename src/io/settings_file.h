#pragma once
// The editor's UI settings, kept between runs as JSON in $XDG_CONFIG_HOME/fishmodel/settings.json (else
// ~/.config/fishmodel/settings.json). No GL, no ImGui.
//
// Format (version 1), every field optional (missing = default):
//   { "format": "fishmodel-settings", "version": 1, "autosave_seconds": int, "recent_files": [str, ...],
//     "last_database_folder": str, "brush_radius": number, "overlay_opacity": number }
// Loading is forgiving: a settings file must never stop the editor. A missing file gives the defaults; a file
// that cannot be read or parsed gives the defaults and a warning; a field of the wrong type or out of range gives
// that field's default (numbers out of range are clamped) and a warning; unknown fields are ignored (a newer
// version may add some). The file itself is never changed by loading: a broken one stays as it is until the next
// save replaces it.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace fish::io {

inline constexpr int kSettingsVersion = 1;
inline constexpr int kDefaultAutosaveSeconds = 60;
inline constexpr int kMinAutosaveSeconds = 5;      // a non-zero interval is clamped to this range
inline constexpr int kMaxAutosaveSeconds = 3600;
inline constexpr std::size_t kMaxRecentFiles = 10;
// The editor's own ranges (editor::kMinBrushRadius .. kMaxBrushRadius and the overlay's 0..1).
inline constexpr float kSettingsMinBrushRadius = 0.5f;
inline constexpr float kSettingsMaxBrushRadius = 60.0f;

struct Settings {
  int autosaveSeconds = kDefaultAutosaveSeconds;       // 0 = autosave off
  std::vector<std::filesystem::path> recentFiles;      // most recent first, at most kMaxRecentFiles, no repeats
  std::filesystem::path lastDatabaseFolder;            // empty when none
  float brushRadius = 4.0f;
  float overlayOpacity = 0.45f;
  bool operator==(const Settings&) const = default;
};

struct LoadedSettings {
  Settings settings;
  std::string warning;  // empty when the file was fine or missing; otherwise one line naming the file and problem
};


// $XDG_CONFIG_HOME/fishmodel/settings.json when XDG_CONFIG_HOME is an absolute path, else
// $HOME/.config/fishmodel/settings.json (HOME from the password database when unset). Throws
// fish::Error(CantCreate) when neither can be found.
std::filesystem::path defaultSettingsPath();

// An interval as it is stored: 0 stays 0 (off), negative becomes 0, others are clamped to
// kMinAutosaveSeconds..kMaxAutosaveSeconds.
int clampAutosaveSeconds(long long seconds);

// Puts `path` first in s.recentFiles (removing an equal entry further down) and drops what is past
// kMaxRecentFiles.
void addRecentFile(Settings& s, const std::filesystem::path& path);

// Never throws for a bad or unreadable file (see above); only std::bad_alloc can escape.
LoadedSettings loadSettings(const std::filesystem::path& path);

// Writes the settings atomically (writeFileAtomic), creating the folder when missing. Values are clamped as on
// loading. Throws fish::Error(CantCreate / IoErr); the old file is then untouched.
void saveSettings(const Settings& settings, const std::filesystem::path& path);

// The JSON text saveSettings writes.
std::string serializeSettings(const Settings& settings);

}  // namespace fish::io
