#pragma once
// The editor's persistence between runs: the UI settings file (io::Settings: autosave interval, recent files, brush,
// overlay) and autosave + crash recovery (io::AutosaveStore + AutosaveController). The desktop editor turns it on
// (runEditor); headless tests do when they test it, with their own folders, so no test writes into the user's.
//
// Flow: at start the settings are loaded (a broken file: defaults + a status-bar warning) and the controller lists
// the autosaves of instances that are gone (a crash: their flock is free; a running second instance still holds
// its lock and is not offered). EditorApp shows the "Recover unsaved work" modal while offers remain; every frame
// tick() autosaves a modified document once the interval has passed (written on a worker thread); a manual save
// drops the autosave (onSaved); a confirmed quit ends the session cleanly (onCleanExit) and writes the settings.
#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "editor/autosave_controller.h"
#include "io/autosave.h"
#include "io/settings_file.h"

namespace fish::editor {

class Document;

class Persistence {
 public:
  // stateFolder: the autosave store (io::AutosaveStore::defaultFolder() on the desktop; empty: autosave off);
  // settingsFile: the settings JSON (io::defaultSettingsPath(); empty: defaults, never written). interval: overrides
  // the settings' autosave interval (tests); 0 = off. startupProblem: why a folder is missing (shown). Never throws:
  // problems are in takeMessages() for the status bar and autosave is then off.
  Persistence(const std::filesystem::path& stateFolder, std::filesystem::path settingsFile,
              std::optional<std::chrono::seconds> interval = std::nullopt, std::string startupProblem = {});
  ~Persistence();
  Persistence(const Persistence&) = delete;
  Persistence& operator=(const Persistence&) = delete;

  io::Settings& settings() { return m_settings; }
  const io::Settings& settings() const { return m_settings; }
  AutosaveController* autosave() { return m_autosave.get(); }
  const AutosaveController* autosave() const { return m_autosave.get(); }

  // One frame: autosaves when due. Returns a new autosave error message once (empty otherwise).
  std::string tick(const Document& doc);
  // A file was opened or saved: recent files, settings written. Returns an error message or "".
  std::string noteFile(const std::filesystem::path& path);
  void onSaved(const Document& doc);
  // A confirmed quit: the autosave is removed, the settings written. Idempotent.
  void onCleanExit();
  // Writes the settings file (atomic). Returns an error message or "".
  std::string saveSettings();
  // Messages from start-up (a broken settings file, a state folder that cannot be used), one line each; taken once.
  std::vector<std::string> takeMessages() { return std::exchange(m_messages, {}); }

 private:
  std::filesystem::path m_settingsFile;
  io::Settings m_settings;
  std::unique_ptr<io::AutosaveStore> m_store;
  std::unique_ptr<AutosaveController> m_autosave;  // destroyed before m_store
  std::vector<std::string> m_messages;
  std::string m_lastError;
  bool m_exited = false;
};

}  // namespace fish::editor
