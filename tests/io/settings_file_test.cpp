// The UI settings file: defaults, round trip, clamping, broken files (defaults + a warning, file untouched) and
// interrupted writes (RLIMIT_FSIZE at many sizes: the old or the new file remains and loads).
#include "io/settings_file.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"
#include "io/io_test_util.h"

namespace fish::io {
namespace {

namespace fs = std::filesystem;
using test::listDir;
using test::readText;
using test::runWithFileSizeLimit;
using test::writeText;

// A scratch folder (mkdtemp: unique under ctest -j), removed at the end.
using Scratch = test::ScratchDir;

Settings sample() {
  Settings s;
  s.autosaveSeconds = 300;
  s.recentFiles = {"/home/a/fish one.fishproj", "/home/a/trout.glb", "relative/photo \xc3\xa9.png"};
  s.lastDatabaseFolder = "/home/a/.local/share/fishmodel/models";
  s.brushRadius = 12.5f;
  s.overlayOpacity = 0.8f;
  return s;
}

// Restores an environment variable when it goes out of scope.
class EnvGuard {
 public:
  explicit EnvGuard(const char* name) : m_name(name) {
    if (const char* v = std::getenv(name)) m_old = v;
  }
  ~EnvGuard() { m_old ? ::setenv(m_name, m_old->c_str(), 1) : ::unsetenv(m_name); }
  EnvGuard(const EnvGuard&) = delete;
  EnvGuard& operator=(const EnvGuard&) = delete;

 private:
  const char* m_name;
  std::optional<std::string> m_old;
};

TEST(SettingsFile, DefaultPathFollowsXdgConfigHome) {
  EnvGuard xdg("XDG_CONFIG_HOME"), home("HOME");
  ::setenv("HOME", "/home/fishy", 1);
  ::setenv("XDG_CONFIG_HOME", "/etc/xdg here", 1);
  EXPECT_EQ(defaultSettingsPath(), fs::path("/etc/xdg here/fishmodel/settings.json"));
  ::setenv("XDG_CONFIG_HOME", "not/absolute", 1);
  EXPECT_EQ(defaultSettingsPath(), fs::path("/home/fishy/.config/fishmodel/settings.json"));
  ::unsetenv("XDG_CONFIG_HOME");
  EXPECT_EQ(defaultSettingsPath(), fs::path("/home/fishy/.config/fishmodel/settings.json"));
}

TEST(SettingsFile, MissingFileGivesDefaultsWithoutWarning) {
  Scratch dir;
  const LoadedSettings l = loadSettings(dir / "nope" / "settings.json");
  EXPECT_EQ(l.settings, Settings{});
  EXPECT_EQ(l.warning, "");
  EXPECT_EQ(l.settings.autosaveSeconds, 60);
}

TEST(SettingsFile, RoundTripCreatesTheFolderAndLeavesNoTemporaryFile) {
  Scratch dir;
  const fs::path path = dir / "config" / "fishmodel" / "settings.json";
  saveSettings(sample(), path);
  const LoadedSettings l = loadSettings(path);
  EXPECT_EQ(l.warning, "");
  EXPECT_EQ(l.settings, sample());
  EXPECT_EQ(listDir(path.parent_path()), (std::set<std::string>{"settings.json"}));
  // Saving again gives the same bytes.
  const std::string first = readText(path);
  saveSettings(l.settings, path);
  EXPECT_EQ(readText(path), first);
  EXPECT_NE(first.find("\"autosave_seconds\": 300"), std::string::npos) << first;
}

TEST(SettingsFile, ValuesAreClampedAndRecentFilesCapped) {
  EXPECT_EQ(clampAutosaveSeconds(0), 0);
  EXPECT_EQ(clampAutosaveSeconds(-5), 0);
  EXPECT_EQ(clampAutosaveSeconds(1), kMinAutosaveSeconds);
  EXPECT_EQ(clampAutosaveSeconds(90), 90);
  EXPECT_EQ(clampAutosaveSeconds(1LL << 40), kMaxAutosaveSeconds);

  Scratch dir;
  writeText(dir / "s.json",
            R"({"format": "fishmodel-settings", "version": 1, "autosave_seconds": 1e12, "brush_radius": -3,
                "overlay_opacity": 7.5, "recent_files": ["a", "b", "a", "", "c", "d", "e", "f", "g", "h", "i", "j",
                "k", "l"], "some_future_field": {"x": 1}})");
  const LoadedSettings l = loadSettings(dir / "s.json");
  EXPECT_EQ(l.warning, "");  // clamped and unknown fields are not problems
  EXPECT_EQ(l.settings.autosaveSeconds, kMaxAutosaveSeconds);
  EXPECT_EQ(l.settings.brushRadius, kSettingsMinBrushRadius);
  EXPECT_EQ(l.settings.overlayOpacity, 1.0f);
  EXPECT_EQ(l.settings.recentFiles,
            (std::vector<fs::path>{"a", "b", "c", "d", "e", "f", "g", "h", "i", "j"}));

  Settings s;
  for (int i = 0; i < 12; ++i) addRecentFile(s, "f" + std::to_string(i));
  addRecentFile(s, "f5");
  addRecentFile(s, "");
  ASSERT_EQ(s.recentFiles.size(), kMaxRecentFiles);
  EXPECT_EQ(s.recentFiles.front(), fs::path("f5"));
  EXPECT_EQ(s.recentFiles[1], fs::path("f11"));
  EXPECT_EQ(std::count(s.recentFiles.begin(), s.recentFiles.end(), fs::path("f5")), 1);
  EXPECT_EQ(s.recentFiles.back(), fs::path("f2"));  // f5 moved up: nothing more dropped

  // Saving clamps as well: the file always holds what loading would make of it.
  Settings wild;
  wild.autosaveSeconds = 2;
  wild.brushRadius = 1e9f;
  wild.overlayOpacity = std::numeric_limits<float>::quiet_NaN();
  saveSettings(wild, dir / "w.json");
  const LoadedSettings w = loadSettings(dir / "w.json");
  EXPECT_EQ(w.warning, "");
  EXPECT_EQ(w.settings.autosaveSeconds, kMinAutosaveSeconds);
  EXPECT_EQ(w.settings.brushRadius, kSettingsMaxBrushRadius);
  EXPECT_EQ(w.settings.overlayOpacity, Settings{}.overlayOpacity);
}

TEST(SettingsFile, BrokenFilesGiveDefaultsAndAWarningAndStayUntouched) {
  Scratch dir;
  struct Case {
    std::string text;
    std::string needle;
  };
  const std::vector<Case> cases = {
      {"", "settings.json"},
      {"{\"autosave_seconds\": 30,", "settings.json"},
      {"\x89PNG\r\n\x1a\n garbage \x01\x02", "settings.json"},
      {"[1, 2, 3]", "is not a JSON object"},
      {"\"just a string\"", "is not a JSON object"},
      {std::string(100, '['), "settings.json"},
      {"{\"a\": 1} trailing", "settings.json"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.text.substr(0, 40));
    const fs::path path = dir / "settings.json";
    writeText(path, c.text);
    const LoadedSettings l = loadSettings(path);
    EXPECT_EQ(l.settings, Settings{});
    EXPECT_NE(l.warning.find(c.needle), std::string::npos) << l.warning;
    EXPECT_NE(l.warning.find("using the default settings"), std::string::npos) << l.warning;
    EXPECT_EQ(l.warning.find('\n'), std::string::npos) << l.warning;
    EXPECT_EQ(readText(path), c.text);  // left as it is until the next save
  }
  // Fields of the wrong type: those get their defaults, the others are kept, one warning names each.
  writeText(dir / "s.json",
            R"({"autosave_seconds": "often", "recent_files": ["ok.fishproj", 7], "brush_radius": 9,
                "overlay_opacity": null, "last_database_folder": ["x"], "format": "other"})");
  const LoadedSettings l = loadSettings(dir / "s.json");
  EXPECT_EQ(l.settings.autosaveSeconds, 60);
  EXPECT_EQ(l.settings.recentFiles, std::vector<fs::path>{"ok.fishproj"});
  EXPECT_EQ(l.settings.brushRadius, 9.0f);
  EXPECT_EQ(l.settings.overlayOpacity, Settings{}.overlayOpacity);
  EXPECT_EQ(l.settings.lastDatabaseFolder, fs::path());
  for (const char* needle : {"autosave_seconds is not a number", "recent_files has an entry that is not a string",
                             "overlay_opacity is not a number", "last_database_folder is not a string",
                             "format is not"})
    EXPECT_NE(l.warning.find(needle), std::string::npos) << needle << " not in: " << l.warning;
  // A folder where the file should be, and an unreadable size: warnings, not exceptions.
  fs::create_directories(dir / "dir.json");
  EXPECT_NE(loadSettings(dir / "dir.json").warning, "");
  writeText(dir / "huge.json", std::string(2u << 20, ' '));
  const LoadedSettings huge = loadSettings(dir / "huge.json");
  EXPECT_EQ(huge.settings, Settings{});
  EXPECT_NE(huge.warning, "");
  // The next save replaces a broken file.
  writeText(dir / "settings.json", "{{{");
  saveSettings(sample(), dir / "settings.json");
  EXPECT_EQ(loadSettings(dir / "settings.json").settings, sample());
}

TEST(SettingsFile, SaveFailsWithoutTouchingTheOldFile) {
  Scratch dir;
  writeText(dir / "blocker", "a file, not a folder");
  EXPECT_THROW(saveSettings(sample(), dir / "blocker" / "settings.json"), Error);
  EXPECT_EQ(readText(dir / "blocker"), "a file, not a folder");
}

// Writes cut short at every few bytes (RLIMIT_FSIZE in a forked child): the file is the old one or the new one,
// and it loads without a warning. More than 100 interruptions.
TEST(SettingsFile, InterruptedWritesLeaveTheOldOrTheNewFile) {
  Scratch dir;
  const fs::path path = dir / "settings.json";
  Settings old;
  old.autosaveSeconds = 120;
  old.recentFiles = {"/old/one.fishproj"};
  saveSettings(old, path);
  const std::string oldText = readText(path);
  Settings fresh = sample();
  for (int i = 0; i < 10; ++i) addRecentFile(fresh, "/a/rather/long/path/to/recent/file/number/" + std::to_string(i));
  const std::string newText = serializeSettings(fresh);
  int sawOld = 0, sawNew = 0, runs = 0;
  for (rlim_t limit = 0; limit <= newText.size() + 8; limit += 3) {
    SCOPED_TRACE("limit " + std::to_string(limit));
    const int rc = runWithFileSizeLimit(limit, [&] {
      try {
        saveSettings(fresh, path);
        return 0;
      } catch (const Error& e) {
        return e.code() == ExitCode::IoErr ? 1 : 2;
      }
    });
    ++runs;
    ASSERT_TRUE(rc == 0 || rc == 1) << rc;
    const std::string now = readText(path);
    const LoadedSettings l = loadSettings(path);
    EXPECT_EQ(l.warning, "");
    if (now == oldText) {
      ++sawOld;
      EXPECT_EQ(rc, 1);
      EXPECT_EQ(l.settings, old);
    } else {
      ++sawNew;
      EXPECT_EQ(now, newText);
      EXPECT_EQ(rc, 0);
      EXPECT_EQ(l.settings, fresh);
      saveSettings(old, path);  // back to the old file for the next round
    }
    EXPECT_EQ(listDir(dir.path()), (std::set<std::string>{"settings.json"}));  // no temporary file left
  }
  EXPECT_GE(runs, 100);
  EXPECT_GE(sawOld, 100);
  EXPECT_GE(sawNew, 1);
}

}  // namespace
}  // namespace fish::io
