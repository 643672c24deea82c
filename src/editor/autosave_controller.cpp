// Autosave glue (see autosave_controller.h).
#include "editor/autosave_controller.h"

#include <algorithm>
#include <memory>
#include <optional>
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
                                       Clock::time_point now, Writes writes)
    : m_store(store), m_writes(writes), m_interval(interval), m_since(now) {
  m_offered = m_store.recoverable(&m_messages);
  try {
    m_session = m_store.begin();
  } catch (const std::exception& e) {
    m_lastError = std::string("autosave is off: ") + e.what();
  }
}

AutosaveController::~AutosaveController() { finish(true); }

void AutosaveController::done(const std::string& error, std::uint64_t revision) {
  m_hasAutosave = m_session.hasAutosave();
  if (!error.empty()) {
    m_lastError = "autosave failed: " + error;
    return;
  }
  m_savedRevision = revision;
  m_lastError.clear();
  ++m_saveCount;
}

void AutosaveController::finish(bool wait) {
  if (!m_busy || (!wait && !m_workerDone.load(std::memory_order_acquire))) return;
  m_worker.join();
  m_busy = false;
  done(m_workerError, m_workerRevision);
}

void AutosaveController::waitIdle() { finish(true); }

void AutosaveController::discardOwn() {
  if (m_session.hasAutosave() && !m_session.discard())
    m_lastError = "autosave: could not remove every autosave file in " + m_session.folder().string();
  m_hasAutosave = m_session.hasAutosave();
  m_savedRevision.reset();
}

bool AutosaveController::tick(const Document& doc, Clock::time_point now) {
  finish(false);
  if (m_busy || !m_session.valid()) return false;  // one write at a time; nothing is removed under it
  const bool pending = doc.hasPhoto() && doc.modified() && m_savedRevision != doc.revision();
  if (!doc.modified()) discardOwn();  // the document's file holds the same: nothing to recover
  if (!pending || m_interval.count() <= 0) {
    m_since = now;  // the interval counts from the last moment there was nothing to save
    return false;
  }
  if (now - m_since < m_interval) return false;
  m_since = now;  // after a failure, retry one interval later rather than every frame
  const io::AutosaveMeta meta{doc.displayName(), doc.filePath(), doc.modelPath()};
  if (m_writes == Writes::Inline) {
    std::string error;
    try {
      m_session.save(doc.project(), doc.model() ? &*doc.model() : nullptr, meta);
    } catch (const std::exception& e) {
      error = e.what();
    }
    done(error, doc.revision());
    return error.empty();
  }
  // Copies for the worker: the document changes under it from the next frame on.
  auto project = std::make_shared<const Project>(doc.project());
  auto model = std::make_shared<const std::optional<FishModel>>(doc.model());
  m_workerRevision = doc.revision();
  m_workerError.clear();
  m_workerDone.store(false, std::memory_order_relaxed);
  m_busy = true;
  m_worker = std::thread([this, project, model, meta] {
    try {
      m_session.save(*project, *model ? &**model : nullptr, meta);
    } catch (const std::exception& e) {
      m_workerError = e.what();
      if (m_workerError.empty()) m_workerError = "unknown error";
    } catch (...) {
      m_workerError = "unknown error";
    }
    m_workerDone.store(true, std::memory_order_release);
  });
  return true;
}

void AutosaveController::onSaved(const Document& doc) {
  finish(true);
  if (!doc.modified()) discardOwn();
}

void AutosaveController::onCleanExit() {
  finish(true);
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
  finish(true);
  // Our own session goes: tidied away when empty, left for a later recovery when it holds an autosave.
  m_session = std::move(session);
  m_hasAutosave = m_session.hasAutosave();
  m_savedRevision.reset();  // the document the caller builds from `loaded` will be autosaved into this set
  forget(r);
  return std::move(loaded);
}

void AutosaveController::discardOffered(const io::Recoverable& r) {
  m_store.discard(r);
  forget(r);
}

}  // namespace fish::editor
