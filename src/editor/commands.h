#pragma once
// The concrete commands of the segmentation stage. Each is constructed with the new value only; the old value is
// captured in apply(), so a command can be built before it is known whether it will be applied.
#include <memory>
#include <string>
#include <vector>

#include "editor/command.h"
#include "geom/contour.h"
#include "geom/image.h"
#include "geom/part.h"
#include "geom/strokes.h"

namespace fish::editor {

// Approximate heap bytes of project data (for history accounting).
std::size_t approxBytes(const PartState& s);
std::size_t approxBytes(const Project& p);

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

// Replaces the whole project and its file path: "Open photo", "Open project".
class ReplaceProjectCommand final : public Command {
 public:
  ReplaceProjectCommand(Project project, std::filesystem::path filePath, std::string label);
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

}  // namespace fish::editor
