#pragma once
// The model database: a folder of fishmodel .glb files (io::saveModel) plus an index, index.json, that caches
// what is in the folder. The folder is the truth: the index is rebuilt when it is missing, does not parse, or is
// stale (a .glb added, removed or changed — size or mtime — outside the tool). Written atomically
// (io::writeFileAtomic), so a crash leaves the old index or the new one.
//
// index.json (version 1):
//   { "version": 1, "models": [ { "name": NAME, "file": "NAME.glb", "size": bytes, "mtime_ns": integer,
//                                 "sha256": hex, "fins": ["dorsal", ...], "error": null | message }, ... ] }
// sorted by name. A model's name is its file name without ".glb". Names: 1..64 characters of [A-Za-z0-9_.-],
// not starting with '.' or '-' (so never a path, never hidden, never an option).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "geom/blend.h"
#include "geom/fish_model.h"
#include "geom/part.h"

namespace fish::io {

struct ModelEntry {
  std::string name;                 // file name without .glb
  std::filesystem::path file;       // absolute path of the .glb
  std::uint64_t size = 0;           // bytes
  std::int64_t mtimeNs = 0;         // last write time, ns since the filesystem clock's epoch
  std::string sha256;               // lower-case hex of the file's bytes
  std::vector<Part> fins;           // fin kinds the model has (empty when broken)
  bool broken = false;              // the file did not load (loadModel threw)
  std::string error;                // its one-line message when broken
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

  // Re-scans the folder when the index is stale (cheap when it is not: a directory listing and stat calls); broken
  // files are listed, not fatal. Called by every operation below.
  void refresh();

  // Entries sorted by name.
  const std::vector<ModelEntry>& list();

  // Copies a .glb into the folder as NAME.glb (atomic write) after loading it (loadModel: DataErr/NoInput when it is
  // not a valid model: nothing is added). name: the given one (must be valid: Usage) or, when empty, the sanitised
  // file stem. When taken: with an explicit name Usage ("already exists"); with a derived one "-2", "-3", ... is
  // appended. Returns the name used.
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
  void writeIndex();
  bool indexMatchesFolder();
  void rebuild();
  std::string uniqueName(const std::string& base, bool explicitName);

  std::filesystem::path m_folder;
  std::vector<ModelEntry> m_entries;
  bool m_loaded = false;
};

}  // namespace fish::io
