// Settings file + autosave for the editor: see persistence.h.
#include "editor/persistence.h"

#include <exception>
#include <utility>

#include "editor/document.h"

namespace fish::editor {

namespace fs = std::filesystem;

Persistence::Persistence(const fs::path& stateFolder, fs::path settingsFile,
                         std::optional<std::chrono::seconds> interval, std::string startupProblem)
    : m_settingsFile(std::move(settingsFile)) {
  if (!startupProblem.empty()) m_messages.push_back(std::move(startupProblem));
  if (!m_settingsFile.empty()) {
    io::LoadedSettings loaded = io::loadSettings(m_settingsFile);
    m_settings = std::move(loaded.settings);
    if (!loaded.warning.empty()) m_messages.push_back(loaded.warning);
  }
  const std::chrono::seconds seconds = interval ? *interval : std::chrono::seconds(m_settings.autosaveSeconds);
  if (stateFolder.empty()) return;  // autosave off (the problem is in the messages)
  try {
    m_store = std::make_unique<io::AutosaveStore>(stateFolder);
    m_autosave = std::make_unique<AutosaveController>(*m_store, seconds);
    if (!m_autosave->active() && !m_autosave->lastError().empty())
      m_messages.push_back(m_autosave->lastError());  // already "autosave is off: ..."
    for (const std::string& m : m_autosave->recoveryMessages()) m_messages.push_back(m);
  } catch (const std::exception& e) {
    m_autosave.reset();
    m_store.reset();
    m_messages.push_back(std::string("autosave is off: ") + e.what());
  }
}

Persistence::~Persistence() { m_autosave.reset(); }

std::string Persistence::tick(const Document& doc) {
  if (!m_autosave || m_exited) return {};
  m_autosave->tick(doc, AutosaveController::Clock::now());
  const std::string& err = m_autosave->lastError();
  if (err == m_lastError) return {};
  m_lastError = err;
  return err;  // already "autosave failed: ..." (AutosaveController)
}

std::string Persistence::noteFile(const fs::path& path) {
  std::error_code ec;
  const fs::path abs = fs::absolute(path, ec);
  io::addRecentFile(m_settings, ec ? path : abs);
  return saveSettings();
}

void Persistence::onSaved(const Document& doc) {
  if (m_autosave) m_autosave->onSaved(doc);
}

void Persistence::onCleanExit() {
  if (m_exited) return;
  m_exited = true;
  if (m_autosave) m_autosave->onCleanExit();
  saveSettings();
}

std::string Persistence::saveSettings() {
  if (m_settingsFile.empty()) return {};
  try {
    io::saveSettings(m_settings, m_settingsFile);
    return {};
  } catch (const std::exception& e) {
    return std::string("settings not saved: ") + e.what();
  }
}

}  // namespace fish::editor
