#pragma once
// Autosave glue between the editor's Document and io::AutosaveStore (no GL, no ImGui: tests drive it with an
// injected clock).
//
// At construction it lists what the store offers for recovery (sets of processes that are gone) and begins this
// process's session (lock held until the controller is destroyed). Each frame tick() autosaves the document when
// there is something to save and the interval has passed since there last was nothing pending:
//   - "something to save": the document has a photo, is modified() (differs from its file) and its revision() is
//     not the one autosaved last;
//   - a document that is not modified (just opened, saved, or undone back to its file) has its autosave removed:
//     its file holds the same.
// A failed autosave (disk full, ...) is reported by lastError() and retried one interval later; it never throws.
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "editor/command.h"
#include "io/autosave.h"

namespace fish::editor {

class Document;

// A recovered autosave as the Document's state: the project and model, Save going to the project file (and Save
// model to the .glb) the document had when it was autosaved. Put it in with
//   doc.execute(std::make_unique<ReplaceProjectCommand>(recoveredState(std::move(d)), "Recover autosave"));
// which leaves the document modified (its files do not hold the recovered edits): it keeps being autosaved, and
// the title bar and the quit prompt treat it as unsaved work.
EditableState recoveredState(io::RecoveredDocument d);

class AutosaveController {
 public:
  using Clock = std::chrono::steady_clock;

  // interval 0 = autosave off (a non-modified document's autosave is still removed). Never throws: when the
  // session cannot be begun (the state folder is not writable, ...) autosave is off and lastError() says why.
  AutosaveController(io::AutosaveStore& store, std::chrono::seconds interval, Clock::time_point now = Clock::now());
  AutosaveController(const AutosaveController&) = delete;
  AutosaveController& operator=(const AutosaveController&) = delete;
  // Releases the session. An autosave still present (no onCleanExit) stays and is offered by the next start.
  ~AutosaveController();

  void setInterval(std::chrono::seconds interval) { m_interval = interval; }
  std::chrono::seconds interval() const { return m_interval; }

  // Call once per frame. Returns true when it wrote an autosave this call.
  bool tick(const Document& doc, Clock::time_point now);
  // After a manual save (project or model): removes the autosave when the document is no longer modified().
  void onSaved(const Document& doc);
  // Clean exit (the user saved or chose to discard the changes): removes the autosave and ends the session.
  void onCleanExit();

  // --- recovery, offered at start
  // The sets found at construction, newest first; entries with a non-empty `error` are broken (show the error and
  // offer Discard only). Entries leave the list when recovered or discarded through this controller.
  const std::vector<io::Recoverable>& recoveryOffered() const { return m_offered; }
  // Folders the store could not look at (one line each), for the status bar or a log.
  const std::vector<std::string>& recoveryMessages() const { return m_messages; }
  // Loads `r` and makes its set this process's session (its lock held from now on; our own empty session is
  // dropped). The caller puts the result into the Document (as a modified document); the set stays on disk until
  // the next autosave replaces it or onSaved / onCleanExit removes it, so a crash meanwhile loses nothing. Throws
  // fish::Error as io::AutosaveStore::resume (DataErr for a broken set, Unavailable when another instance has it).
  io::RecoveredDocument recover(const io::Recoverable& r);
  // Deletes `r` for good (the user chose Discard). Throws fish::Error as io::AutosaveStore::discard.
  void discardOffered(const io::Recoverable& r);
  // The user closed the dialog without choosing: the sets stay on disk and are offered again next start.
  void dismissOffered() { m_offered.clear(); }

  // --- state, for the status bar
  bool active() const { return m_session.valid(); }
  bool hasAutosave() const { return m_session.hasAutosave(); }
  std::uint64_t saveCount() const { return m_saveCount; }
  const std::string& lastError() const { return m_lastError; }
  const io::AutosaveSession& session() const { return m_session; }

 private:
  void forget(const io::Recoverable& r);
  void discardOwn();

  io::AutosaveStore& m_store;
  io::AutosaveSession m_session;
  std::chrono::seconds m_interval;
  Clock::time_point m_since;                    // the interval counts from here
  std::optional<std::uint64_t> m_savedRevision;  // Document::revision() of the autosave on disk
  std::uint64_t m_saveCount = 0;
  std::string m_lastError;
  std::vector<io::Recoverable> m_offered;
  std::vector<std::string> m_messages;
};

}  // namespace fish::editor
