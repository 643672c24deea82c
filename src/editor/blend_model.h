#pragma once
// The blend stage's data, without GL or ImGui (tests drive it directly; the panels in blend_panels.h draw it):
// - ModelCatalog: the model database the stage works on (io::ModelDatabase), with the canonical form of each model
//   (fish::toCanonical) cached by the entry's sha256, so a model file is loaded and resampled once however often the
//   weights change, and a file changed outside the editor (new hash) is loaded again.
// - BlendWeights: which database models are chosen and their weights. Every weight that enters it is clamped to
//   [0, 1] and NaN becomes 0 (clampWeight), so the UI cannot produce a weight fish::blend refuses; a sum of 0 is
//   reported as a fish::Error(DataErr) by blendChosen instead of being blended.
// - The fit's target and facing: the document's body mask resampled to the fit size (fitTarget) and the facing the
//   builder found (fitFacing); the fit (fish::fitBlendToMask) places the blend in the photo's frame
//   (fish::placeBlend), so an applied fit sits on the photo the way `fishmodel fit -o` saves it.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "geom/blend.h"
#include "geom/fit.h"
#include "geom/fish_model.h"
#include "geom/image.h"
#include "geom/project.h"
#include "io/model_database.h"

namespace fish::editor {

// A weight the UI may hold: NaN -> 0, else clamped to [0, 1].
double clampWeight(double w);

class ModelCatalog {
 public:
  // Opens the database at `folder` (io::ModelDatabase; `create` makes missing folders). On failure it throws the
  // database's fish::Error and the catalog keeps the database it had.
  void open(const std::filesystem::path& folder, bool create);
  bool isOpen() const { return m_db.has_value(); }
  const std::filesystem::path& folder() const;  // empty when not open
  // Entries as of the last refresh (sorted by name); empty when not open.
  const std::vector<io::ModelEntry>& entries() const { return m_entries; }
  const io::ModelEntry* find(const std::string& name) const;
  // Re-reads the folder (cheap when nothing changed) and drops cached models whose hash is gone. Grows revision()
  // when the entries changed.
  void refresh();
  std::uint64_t revision() const { return m_revision; }

  // The canonical form of an entry, loaded and cached on first use (key: sha256). Throws the loader's fish::Error
  // for a broken file (the entry is then listed as broken by the database too).
  const CanonicalModel& canonical(const io::ModelEntry& entry);
  FishModel load(const io::ModelEntry& entry);  // the model itself (not cached)

  // Database edits (Usage for a bad or taken name, unknown model; the folder is unchanged on failure).
  std::string add(const FishModel& model, const std::string& name);
  void remove(const std::string& name);
  void rename(const std::string& from, const std::string& to);

  std::size_t cachedModels() const { return m_canonical.size(); }

 private:
  io::ModelDatabase& db();
  void reload();

  std::optional<io::ModelDatabase> m_db;
  std::vector<io::ModelEntry> m_entries;
  std::map<std::string, CanonicalModel> m_canonical;  // by sha256
  std::uint64_t m_revision = 0;
};

// Chosen models and their weights, by database name (kept across renames by renamed()).
struct BlendWeights {
  std::map<std::string, double> weights;  // chosen models only; each in [0, 1]
  bool normalise = true;                  // fish::blend's normalise

  bool chosen(const std::string& name) const { return weights.contains(name); }
  double weight(const std::string& name) const;   // 0 when not chosen
  void choose(const std::string& name, bool on);  // a newly chosen model starts at weight 1
  void set(const std::string& name, double w);    // clampWeight; chooses the model
  void renamed(const std::string& from, const std::string& to);
  // Drops names the catalog no longer lists (or lists as broken).
  void prune(const ModelCatalog& catalog);
  bool operator==(const BlendWeights&) const = default;
};

// The chosen models' canonical forms with their weights, in catalog order.
struct BlendInputs {
  std::vector<std::string> names;
  std::vector<const CanonicalModel*> models;
  std::vector<double> weights;
};
// Throws the loader's error for a chosen model that does not load.
BlendInputs gatherBlend(ModelCatalog& catalog, const BlendWeights& weights);
// fish::fromCanonical(fish::blend(...)). DataErr "no model chosen" / "the weights sum to 0" instead of blending.
FishModel blendChosen(const BlendInputs& inputs, bool normalise);

// ---- fit to photo
inline constexpr glm::ivec2 kPaperFitSize{341, 213};  // the paper's target resolution
inline constexpr int kMaxFitSide = 4096;

// The fit's target: the project's body mask resampled to `size` (1..kMaxFitSide each, else Usage). DataErr without a
// segmented body, or when the mask is empty or all inside (before or after resampling).
Mask fitTarget(const Project& project, glm::ivec2 size);

// The facing the fit is given: the document model's (what the builder found from the caudal fin, the waist and the
// thickness, or what an earlier fit chose), else the model parameters' override, else Facing::Auto (both fitted).
Facing fitFacing(const std::optional<FishModel>& model, const ModelParams& params);

}  // namespace fish::editor
