#pragma once
// The concrete commands of the segmentation stage. Each is constructed with the new value only; the old value is
// captured in apply(), so a command can be built before it is known whether it will be applied.
#include <memory>
#include <string>
#include <vector>

#include "editor/command.h"
#include "geom/contour.h"
#include "geom/fish_model.h"
#include "geom/image.h"
#include "geom/part.h"
#include "geom/strokes.h"

namespace fish::editor {

// Approximate heap bytes of project data (for history accounting).
std::size_t approxBytes(const PartState& s);
std::size_t approxBytes(const Project& p);
std::size_t approxBytes(const FishModel& m);

// The derived data GrabCut produces for one part (see seg::segmentProjectPart). All photo size, or all empty.
struct SegmentationResult {
  Part part = Part::Body;
  Mask mask;
  Contour contour;
  Image texture;  // RGBA, alpha = mask
  bool operator==(const SegmentationResult&) const = default;
};

// Appends one stroke to a part (one undo step per stroke).
class AddStrokeCommand final : public Command {
 public:
  AddStrokeCommand(Part part, Stroke stroke);
  void apply(EditableState& s) override;
  void revert(EditableState& s) override;
  std::string label() const override;
  std::size_t byteSize() const override;
  Changes changes() const override { return Changes::labelsOf(m_part); }

 private:
  Part m_part;
  Stroke m_stroke;
};

// Replaces a part's marks: base label raster and strokes. Used by "Clear part" (both empty) and by
// "Import scribble" (base = the imported raster, no strokes).
class SetMarksCommand final : public Command {
 public:
  SetMarksCommand(Part part, LabelMap base, std::vector<Stroke> strokes, std::string label);
  void apply(EditableState& s) override;
  void revert(EditableState& s) override;
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override;
  Changes changes() const override { return Changes::labelsOf(m_part); }

 private:
  void swapIn(EditableState& s);
  Part m_part;
  LabelMap m_base;               // the value not currently in the project (new before apply, old after)
  std::vector<Stroke> m_strokes;
  std::string m_label;
};

// Stores GrabCut results (mask, contour, texture) of one or more parts: "Segment part" and "Segment all" are each
// one undo step.
class SetSegmentationCommand final : public Command {
 public:
  SetSegmentationCommand(std::vector<SegmentationResult> results, std::string label);
  void apply(EditableState& s) override;
  void revert(EditableState& s) override;
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override;
  Changes changes() const override { return {0, true, false, false}; }

 private:
  void swapIn(EditableState& s);
  std::vector<SegmentationResult> m_results;  // values not currently in the project
  std::string m_label;
};

// GrabCut iterations (the slider pushes one of these when the drag ends).
class SetIterationsCommand final : public Command {
 public:
  explicit SetIterationsCommand(int iterations);
  void apply(EditableState& s) override;
  void revert(EditableState& s) override;
  std::string label() const override { return "Iterations"; }
  std::size_t byteSize() const override { return sizeof(*this); }
  Changes changes() const override { return {0, false, false, true}; }

 private:
  int m_value;  // the value not currently in the project
};

// Replaces the whole editable state (project, its file path, and the model stage): "Open photo", "Open project"
// (no model, default model parameters), "Open model".
class ReplaceProjectCommand final : public Command {
 public:
  ReplaceProjectCommand(Project project, std::filesystem::path filePath, std::string label);
  ReplaceProjectCommand(EditableState state, std::string label);
  void apply(EditableState& s) override;
  void revert(EditableState& s) override;
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override;
  Changes changes() const override { return Changes::everything(); }

 private:
  void swapIn(EditableState& s);
  EditableState m_other;  // the state not currently in the document
  std::string m_label;
};

// --- model stage

// Replaces the model and the model parameters together: "Build 3D model", each parameter slider (the model is
// rebuilt from the new parameters before the command is made), "Clear model". One undo step each.
class ReplaceModelCommand final : public Command {
 public:
  ReplaceModelCommand(std::optional<FishModel> model, ModelParams params, std::string label);
  void apply(EditableState& s) override { swapIn(s); }
  void revert(EditableState& s) override { swapIn(s); }
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override;
  Changes changes() const override { return Changes::modelOnly(); }

 private:
  void swapIn(EditableState& s);
  std::optional<FishModel> m_model;  // the values not currently in the state
  ModelParams m_params;
  std::string m_label;
};

// Cross-section shapes plus the paired fins' depths that follow them (what fish::moveSectionControlPoint changes):
// one whole control-point drag is one of these. Holds only sections [first, first + sections.size()) and one depth
// per fin, so a drag's undo step is a few KiB, not a copy of the model's textures. Throws fish::Error(Software) on
// apply when the model has no such sections or a different fin count (the history is out of step).
class SetSectionsCommand final : public Command {
 public:
  SetSectionsCommand(int first, std::vector<BodySection> sections, std::vector<double> finDepths, std::string label);
  void apply(EditableState& s) override { swapIn(s); }
  void revert(EditableState& s) override { swapIn(s); }
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override;
  Changes changes() const override { return Changes::modelOnly(); }

 private:
  void swapIn(EditableState& s);
  int m_first;
  std::vector<BodySection> m_sections;  // values not currently in the model
  std::vector<double> m_finDepths;
  std::string m_label;
};

// Placement of one fin (the along / up / opening / tilt sliders; one command per slider drag).
class SetFinSettingsCommand final : public Command {
 public:
  SetFinSettingsCommand(int fin, FinSettings settings, std::string label);
  void apply(EditableState& s) override { swapIn(s); }
  void revert(EditableState& s) override { swapIn(s); }
  std::string label() const override { return m_label; }
  std::size_t byteSize() const override { return sizeof(*this) + m_label.capacity(); }
  Changes changes() const override { return Changes::modelOnly(); }

 private:
  void swapIn(EditableState& s);
  int m_fin;
  FinSettings m_settings;  // the value not currently in the model
  std::string m_label;
};

}  // namespace fish::editor
