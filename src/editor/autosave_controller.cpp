// Autosave glue (see autosave_controller.h).
#include "editor/autosave_controller.h"

#include <algorithm>
#include <utility>

#include "editor/document.h"
#include "geom/error.h"

namespace fish::editor {

EditableState recoveredState(io::RecoveredDocument d) {
  EditableState s;
  s.project = std::move(d.project);
  s.filePath = d.meta.projectPath;
  if (d.model) s.modelParams = d.model->params;
  s.model = std::move(d.model);
  s.modelPath = d.meta.modelPath;
  return s;
}

AutosaveController::AutosaveController(io::AutosaveStore& store, std::chrono::seconds interval,
                                       Clock::time_point now)
    : m_store(store), m_interval(interval), m_since(now) {
  m_offered = m_store.recoverable(&m_messages);
  try {
    m_session = m_store.begin();
  } catch (const std::exception& e) {
    m_lastError = std::string("autosave is off: ") + e.what();
  }
}

AutosaveController::~AutosaveController() = default;

void AutosaveController::discardOwn() {
  if (m_session.hasAutosave() && !m_session.discard())
    m_lastError = "autosave: could not remove every autosave file in " + m_session.folder().string();
  m_savedRevision.reset();
}

bool AutosaveController::tick(const Document& doc, Clock::time_point now) {
  if (!m_session.valid()) return false;
  const bool pending = doc.hasPhoto() && doc.modified() && m_savedRevision != doc.revision();
  if (!doc.modified()) discardOwn();  // the document's file holds the same: nothing to recover
  if (!pending || m_interval.count() <= 0) {
    m_since = now;  // the interval counts from the last moment there was nothing to save
    return false;
  }
  if (now - m_since < m_interval) return false;
  m_since = now;  // after a failure, retry one interval later rather than every frame
  try {
    const io::AutosaveMeta meta{doc.displayName(), doc.filePath(), doc.modelPath()};
    m_session.save(doc.project(), doc.model() ? &*doc.model() : nullptr, meta);
  } catch (const std::exception& e) {
    m_lastError = std::string("autosave failed: ") + e.what();
    return false;
  }
  m_savedRevision = doc.revision();
  m_lastError.clear();
  ++m_saveCount;
  return true;
}

void AutosaveController::onSaved(const Document& doc) {
  if (!doc.modified()) discardOwn();
}

void AutosaveController::onCleanExit() {
  discardOwn();
  m_session = io::AutosaveSession{};  // releases the lock and tidies the (now empty) session folder away
}

void AutosaveController::forget(const io::Recoverable& r) {
  m_offered.erase(std::remove_if(m_offered.begin(), m_offered.end(),
                                 [&](const io::Recoverable& o) { return o.session == r.session; }),
                  m_offered.end());
}

io::RecoveredDocument AutosaveController::recover(const io::Recoverable& r) {
  auto [session, loaded] = m_store.resume(r);  // throws; nothing changed then
  // Our own session goes: tidied away when empty, left for a later recovery when it holds an autosave.
  m_session = std::move(session);
  m_savedRevision.reset();  // the document the caller builds from `loaded` will be autosaved into this set
  forget(r);
  return std::move(loaded);
}

void AutosaveController::discardOffered(const io::Recoverable& r) {
  m_store.discard(r);
  forget(r);
}

}  // namespace fish::editor
