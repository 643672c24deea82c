#pragma once
// Undoable edits. Every change the user makes to a Document is one Command: apply() does it, revert() undoes it,
// and apply() after revert() redoes it exactly (N undos then N redos give an equal Project). Commands hold only
// what they need to go both ways (a stroke, or the values they swapped out), so the Document can bound the
// history's memory by byteSize().
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include <optional>

#include "geom/fish_model.h"
#include "geom/project.h"

namespace fish::editor {

// What a command touches, so the Document bumps only the matching revision counters (the canvas re-uploads a
// texture only when its counter moved).
struct Changes {
  std::uint32_t labelParts = 0;  // bit partIndex(p): marks (baseLabels or strokes) of part p
  bool masks = false;            // mask, contour or texture of some part
  bool photo = false;            // the photo itself (a new project); implies everything else
  bool params = false;           // segmentation parameters
  bool model = false;            // the 3D model or its parameters

  static Changes labelsOf(Part p) { return {1u << partIndex(p), false, false, false, false}; }
  static Changes modelOnly() { return {0, false, false, false, true}; }
  static Changes everything() { return {(1u << kPartCount) - 1, true, true, true, true}; }
};

// The state commands edit: the project plus the file it belongs to (opening a file is undoable, and undoing it
// must also bring back the path that Save writes to), and the 3D model built from it.
struct EditableState {
  Project project;
  std::filesystem::path filePath;  // the *.fishproj this state was loaded from or saved to; empty when none
  // The model stage. modelParams are what "Build 3D model" uses; once a model exists, model->params == modelParams
  // (every command that changes one changes both).
  std::optional<FishModel> model;
  ModelParams modelParams;
  std::filesystem::path modelPath;  // the *.glb the model was opened from or saved to; empty when none
};

class Command {
 public:
  virtual ~Command() = default;
  virtual void apply(EditableState& state) = 0;
  virtual void revert(EditableState& state) = 0;
  // Short, human-readable: "Stroke (body)", "Segment all". Shown in the Edit menu as "Undo <label>".
  virtual std::string label() const = 0;
  // Approximate heap bytes held by the command (for the history's memory bound).
  virtual std::size_t byteSize() const = 0;
  virtual Changes changes() const = 0;
};

}  // namespace fish::editor
