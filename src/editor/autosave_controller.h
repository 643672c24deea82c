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
//
// Writing an autosave of a real project takes about 0.1 s (PNG encoding, three fsync'ed files), too long for one
// frame, so by default tick() only copies the project and model (a few ms) and a worker thread writes them; the
// result is picked up by a later tick(). At most one write runs at a time; onSaved(), onCleanExit(), recover(),
// waitIdle() and the destructor wait for it first.
#include <atomic>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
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

  enum class Writes { Background, Inline };

  // interval 0 = autosave off (a non-modified document's autosave is still removed). Never throws: when the
  // session cannot be begun (the state folder is not writable, ...) autosave is off and lastError() says why.
  // Writes::Inline writes in tick() itself (tests, tools).
  AutosaveController(io::AutosaveStore& store, std::chrono::seconds interval, Clock::time_point now = Clock::now(),
                     Writes writes = Writes::Background);
  AutosaveController(const AutosaveController&) = delete;
  AutosaveController& operator=(const AutosaveController&) = delete;
  // Releases the session. An autosave still present (no onCleanExit) stays and is offered by the next start.
  ~AutosaveController();

  void setInterval(std::chrono::seconds interval) { m_interval = interval; }
  std::chrono::seconds interval() const { return m_interval; }

  // Call once per frame. Returns true when it wrote an autosave this call (Inline) or started writing one
  // (Background; saveCount() and hasAutosave() change once it is done).
  bool tick(const Document& doc, Clock::time_point now);
  // Waits for a background write to finish and takes its result (a no-op when none runs).
  void waitIdle();
  bool writing() const { return m_busy; }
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
  bool hasAutosave() const { return m_hasAutosave; }
  std::uint64_t saveCount() const { return m_saveCount; }
  const std::string& lastError() const { return m_lastError; }
  // For its id() and folder() (do not call its other members while writing()).
  const io::AutosaveSession& session() const { return m_session; }

 private:
  void forget(const io::Recoverable& r);
  void discardOwn();
  void finish(bool wait);  // joins a finished (or, with wait, any) background write and takes its result
  void done(const std::string& error, std::uint64_t revision);


  io::AutosaveStore& m_store;
  io::AutosaveSession m_session;
  Writes m_writes;
  std::chrono::seconds m_interval;
  Clock::time_point m_since;                    // the interval counts from here
  std::optional<std::uint64_t> m_savedRevision;  // Document::revision() of the autosave on disk
  std::uint64_t m_saveCount = 0;
  std::string m_lastError;
  std::vector<io::Recoverable> m_offered;
  std::vector<std::string> m_messages;
  bool m_hasAutosave = false;
  // The background write: the worker touches m_session and m_workerError only; the rest only while !m_busy.
  std::thread m_worker;
  bool m_busy = false;
  std::atomic<bool> m_workerDone{false};
  std::string m_workerError;
  std::uint64_t m_workerRevision = 0;
};

}  // namespace fish::editor
