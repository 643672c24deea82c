#pragma once
// The model database: a folder of fishmodel .glb files (io::saveModel) plus an index, index.json, that caches
// what is in the folder. The folder is the truth: the index is rebuilt when it is missing, does not parse, or is
// stale (a .glb added, removed or changed outside the tool). An entry is trusted while the file's size, mtime,
// inode and ctime all match the index and the file is readable; when size and mtime match but the inode or ctime
// changed (a file replaced in place, its mtime put back) the file is hashed again and re-read unless its SHA-256 is
// the indexed one; an unreadable file is listed broken (and checked again on every refresh). The index is written
// atomically (io::writeFileAtomic), so a crash leaves the old index or the new one.
//
// Concurrency: every operation holds a flock on the folder's lock file ".lock" (io::FolderLock): shared to read,
// exclusive to add, remove or rename, so the index always matches the folder between operations. A lock not
// granted within io::lockWaitSeconds() fails with Cancelled (exit 75). A read-only folder is read unlocked.
// New files appear with renameNoReplace, so an add never replaces a model, even one copied in by hand meanwhile.
//
// index.json (version 1):
//   { "version": 1, "models": [ { "name": NAME, "file": "NAME.glb", "size": bytes, "mtime_ns": integer,
//                                 "ctime_ns": integer, "inode": integer, "sha256": hex, "fins": ["dorsal", ...],
//                                 "error": null | message, "unreadable": bool }, ... ] }
// sorted by name (ctime_ns, inode and unreadable may be missing in older indexes: such entries are re-hashed once).
// A model's name is its file name without ".glb". Names given to add/rename: 1..64 characters of [A-Za-z0-9_.-],
// not starting with '.' or '-' (so never a path, never hidden, never an option). Files put there by hand are listed
// under their own names, except names that are not valid UTF-8 or hold control characters, which are skipped
// (they could not be shown or written as JSON), and hidden files (".lock", the index's temporaries).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "geom/blend.h"
#include "geom/fish_model.h"
#include "geom/part.h"
#include "io/folder_lock.h"

namespace fish::io {

struct ModelEntry {
  std::string name;                 // file name without .glb
  std::filesystem::path file;       // absolute path of the .glb
  std::uint64_t size = 0;           // bytes
  std::int64_t mtimeNs = 0;         // last write time, ns since the filesystem clock's epoch
  std::int64_t ctimeNs = 0;         // last status change (ns since 1970): any write, chmod, rename or utimensat
  std::uint64_t inode = 0;          // st_ino: a file replaced by another gets a new one
  std::string sha256;               // lower-case hex of the file's bytes
  std::vector<Part> fins;           // fin kinds the model has (empty when broken)
  bool broken = false;              // the file did not load (loadModel threw)
  std::string error;                // its one-line message when broken
  bool unreadable = false;          // broken because it could not be opened or read (re-checked on every refresh)
  bool operator==(const ModelEntry&) const = default;
};

// $XDG_DATA_HOME/fishmodel/models when XDG_DATA_HOME is set and absolute, else $HOME/.local/share/fishmodel/models
// (HOME from the password database when unset; io::xdgBaseFolder). Throws fish::Error(Usage) when neither gives a path.
std::filesystem::path defaultDatabasePath();

// True for a valid model name (rules above).
bool isValidModelName(const std::string& name);
// A valid name derived from arbitrary text (a file stem): other characters become '_', cut to 64, leading '.'/'-'
// dropped; "model" when nothing is left.
std::string sanitizeModelName(const std::string& text);

class ModelDatabase {
 public:
  // Opens (creating the folder and its parents when `create`) the database at `folder` and syncs the index.
  // NoInput when the folder is missing and !create, CantCreate when it cannot be created or is not a folder.
  explicit ModelDatabase(std::filesystem::path folder, bool create = true);

  const std::filesystem::path& folder() const { return m_folder; }

  // Removes the database folder `folder` when it holds nothing but its index and lock file and no other process
  // holds its lock right now (a failed first `add` takes back the folder it made). True when
  // removed. Never throws.
  static bool removeIfEmpty(const std::filesystem::path& folder);

  // Re-scans the folder when the index is stale (cheap when it is not: a directory listing and stat calls); broken
  // files are listed, not fatal. Called by every operation below.
  void refresh();

  // Entries sorted by name.
  const std::vector<ModelEntry>& list();
  // The entries as the last operation left them (no refresh): after add/remove/rename, the folder as that operation
  // committed it, before any other process changed it.
  const std::vector<ModelEntry>& entries() const { return m_entries; }

  // Copies a .glb into the folder as NAME.glb (atomic write) after loading it (loadModel: DataErr/NoInput when it is
  // not a valid model: nothing is added). name: the given one (must be valid: Usage) or, when empty, the sanitised
  // file stem. When taken: with an explicit name Usage ("already exists"); with a derived one "-2", "-3", ... is
  // appended (a name taken by a file that appears meanwhile, even outside fishmodel, is skipped the same way).
  // Never replaces an existing file. Returns the name used.
  std::string add(const std::filesystem::path& glb, const std::string& name = {});
  // Saves a model (e.g. a blend) under `name` (same rules as add).
  std::string addModel(const FishModel& model, const std::string& name);
  // Usage when `name` is not in the database.
  void remove(const std::string& name);
  // Usage when `from` is missing, `to` is invalid or taken.
  void rename(const std::string& from, const std::string& to);

  // Loads one model (Usage when unknown; the loader's error when broken).
  FishModel load(const std::string& name);
  // Every non-broken model, in list order, with its name.
  struct Loaded {
    std::string name;
    FishModel model;
  };
  std::vector<Loaded> loadAll();
  struct LoadedCanonical {
    std::string name;
    CanonicalModel model;
  };
  std::vector<LoadedCanonical> loadAllCanonical();

 private:
  // The same without taking the lock (the caller holds it).
  void refreshLocked();
  FolderLock lock(bool exclusive) const;
  void writeIndex();
  bool indexMatchesFolder();
  void rebuild();
  std::string uniqueName(const std::string& base, bool explicitName);
  // Writes `bytes` as a new model under `base` (explicit: exactly that name), under the exclusive lock.
  std::string store(std::span<const std::uint8_t> bytes, const std::string& base, bool explicitName);

  std::filesystem::path m_folder;
  std::vector<ModelEntry> m_entries;
  bool m_loaded = false;
};

}  // namespace fish::io
