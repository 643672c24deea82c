#pragma once
// Autosave and crash recovery (no GL, no ImGui).
//
// A store is one folder (by default $XDG_STATE_HOME/fishmodel, else ~/.local/state/fishmodel). Every running editor
// owns one session in it, a folder sessions/<id>/ (id = "<pid>-<16 random hex digits>") holding:
//   lock                 opened for the life of the session and held with flock(LOCK_EX | LOCK_NB); its text is
//                        "pid <pid>\nstarted <unix seconds>\n" (for people; the lock itself is the flock)
//   project-<g>.fishproj the project of autosave generation g (io::saveProject)
//   model-<g>.glb        the model of generation g when the document has one (io::saveModel)
//   manifest.json        written last: names generation g and its files, so a half-written generation is never
//                        offered; the files of the previous generation are removed only after it is in place.
// Every file is written with writeFileAtomic. The kernel drops a flock when its process dies however it dies
// (SIGKILL included), so "the lock can be taken" means "the owner is gone": recoverable() offers exactly the
// sessions whose lock is free and which hold a manifest. A second running instance is never mistaken for a crash.
//
// A new session is built as sessions/.new-<id>/ and renamed into place only once its lock is held, so no other
// process can ever see a session folder whose lock is free while its owner lives.
//
// Manifest (version 1): { "format": "fishmodel-autosave", "version": 1, "session": id, "generation": g,
//   "display_name": str, "project_path": str, "model_path": str, "saved_at_unix": seconds, "pid": int,
//   "project": "project-<g>.fishproj", "model": "model-<g>.glb" | null }
// Paths that are not valid UTF-8 are stored with U+FFFD replacements (they are informational).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geom/fish_model.h"
#include "geom/project.h"

namespace fish::io {

inline constexpr int kAutosaveVersion = 1;

// What an autosave remembers besides the data: shown in the recovery dialog and restored with the document.
struct AutosaveMeta {
  std::string displayName;              // Document::displayName()
  std::filesystem::path projectPath;    // the .fishproj the document belongs to; empty when none
  std::filesystem::path modelPath;      // the .glb the model was opened from or saved to; empty when none
  bool operator==(const AutosaveMeta&) const = default;
};

// One autosave set left behind by a process that is gone.
struct Recoverable {
  std::string session;                  // the session id (folder name)
  std::filesystem::path folder;         // sessions/<id>
  AutosaveMeta meta;
  std::int64_t savedAtUnix = 0;         // when it was written (system clock, seconds since 1970)
  std::int64_t pid = 0;                 // the process that wrote it
  bool hasModel = false;
  // Non-empty when the set is broken (unreadable or garbage manifest, a file it names is missing, ...): one line
  // saying what is wrong. load() then throws; discard() still removes it when the user chooses so.
  std::string error;
};

struct RecoveredDocument {
  Project project;
  std::optional<FishModel> model;
  AutosaveMeta meta;
};

class AutosaveStore;

// The autosave session of this process: holds the lock from begin() until it is destroyed (or moved from).
class AutosaveSession {
 public:
  AutosaveSession() = default;  // no session (every call is a no-op; valid() is false)
  AutosaveSession(AutosaveSession&& other) noexcept;
  AutosaveSession& operator=(AutosaveSession&& other) noexcept;
  AutosaveSession(const AutosaveSession&) = delete;
  AutosaveSession& operator=(const AutosaveSession&) = delete;
  // Releases the lock. Without an autosave set (never saved, or discarded) the session folder is removed too;
  // with one, it stays and is offered for recovery by the next start (an exit that did not call discard()).
  ~AutosaveSession();

  bool valid() const { return m_fd >= 0; }
  const std::string& id() const { return m_id; }
  const std::filesystem::path& folder() const { return m_folder; }
  bool hasAutosave() const { return m_generation > 0; }

  // Writes a new generation: project, model (when not null), then the manifest. Throws fish::Error (Software
  // for a project that cannot be saved, e.g. without a photo; CantCreate/IoErr from the writes) and then leaves
  // the previous generation as it was: it is still the one offered.
  void save(const Project& project, const FishModel* model, const AutosaveMeta& meta);
  // Removes the autosave set (manifest first, so a crash in between leaves nothing that is offered). Keeps the
  // session and its lock. Never throws; a file that cannot be removed is left (and reported by the return value).
  bool discard() noexcept;

 private:
  friend class AutosaveStore;
  bool ownedHere() const;  // valid and this is the process that began it (not a forked child)
  void close() noexcept;
  int m_fd = -1;
  std::string m_id;
  std::filesystem::path m_folder;
  std::uint64_t m_generation = 0;  // 0: no autosave set on disk
  bool m_hadModel = false;
  int m_ownerPid = 0;
};

class AutosaveStore {
 public:
  // $XDG_STATE_HOME/fishmodel when XDG_STATE_HOME is set to an absolute path, else $HOME/.local/state/fishmodel
  // (HOME from the password database when unset). Throws fish::Error(CantCreate) when neither can be found.
  static std::filesystem::path defaultFolder();

  explicit AutosaveStore(std::filesystem::path folder);
  const std::filesystem::path& folder() const { return m_folder; }

  // Creates the store folders (mode 0700) and this process's session with its lock held. Throws
  // fish::Error(CantCreate) when the folder cannot be created or the lock cannot be taken.
  AutosaveSession begin();

  // Autosave sets of sessions whose lock is free (their process is gone), newest first. Never throws and never
  // deletes anything a user might want: a broken set is listed with `error`; only folders that hold nothing but a
  // free lock (a session that never saved, a session under construction that died) are tidied away. Sessions of
  // live processes, this one's included, are not listed. `messages` (optional) receives one line per folder that
  // could not be looked at.
  std::vector<Recoverable> recoverable(std::vector<std::string>* messages = nullptr) const;

  // Loads a set (holding its lock meanwhile). Throws fish::Error: DataErr for a broken set (r.error, or the
  // project/model file does not load, with that loader's message); Unavailable when another running process holds
  // it (it is being recovered elsewhere); NoInput when it is gone.
  RecoveredDocument load(const Recoverable& r) const;
  // Takes over a set: loads it like load() and returns it with a session that holds its lock from now on, so no
  // other instance offers it while this one works on it; the next save() replaces its generation, discard()
  // removes it. Same errors as load(); on error nothing is taken.
  std::pair<AutosaveSession, RecoveredDocument> resume(const Recoverable& r) const;
  // Removes the set and its session folder (the user chose to discard it, or it has been recovered). Throws
  // fish::Error: Unavailable when a running process holds it; IoErr when files cannot be removed.
  void discard(const Recoverable& r) const;

 private:
  std::filesystem::path sessionsDir() const { return m_folder / "sessions"; }
  std::filesystem::path m_folder;
};

}  // namespace fish::io
