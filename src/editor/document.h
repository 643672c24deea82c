#pragma once
// The editor's one Document: a fish::Project (everything that is saved), the file it belongs to, the view/tool
// settings panels draw from, and a linear undo history of Commands. The project changes only through execute(),
// undo() and redo(); every change bumps revision counters so views re-derive data (textures, part maps) only
// when their inputs changed, never every frame.
//
// No GL, no ImGui here: tests drive a Document directly.
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "editor/command.h"
#include "editor/commands.h"
#include "geom/fish_model.h"
#include "geom/project.h"

namespace fish::editor {

// What the left mouse button paints. The right button always paints background.
enum class Tool : std::uint8_t { Foreground, Background, Eraser };

// The editor's stages: painting and GrabCut on the photo, the 3D model, and blending database models (the model
// database, weight sliders, fitting the weights to the body mask).
enum class Stage : std::uint8_t { Segmentation, Model, Blend };

// Non-undoable editor state (not saved in the project file).
struct EditorSettings {
  Stage stage = Stage::Segmentation;
  Part currentPart = Part::Body;
  Tool tool = Tool::Foreground;
  float brushRadius = 4.0f;      // photo pixels, kMinBrushRadius..kMaxBrushRadius
  float overlayOpacity = 0.45f;  // part mask tint, 0..1
  bool showMasks = true;
  bool showStrokes = true;
  bool showContours = true;
  bool showSplines = true;  // the model's fitted outline splines and their control points over the photo
  // --- model stage
  bool textured = true;       // 3D viewport: photo textures (else flat grey)
  bool wireframe = false;
  bool sectionCurves = true;
  int currentSection = 0;     // the section the 2D section panel edits (clamped to the model's K)
  bool symmetricEdit = true;  // a control-point drag moves its mirror partner too
  int falloffSections = 0;    // 0..kMaxFalloffSections neighbours on each side follow a drag
};
inline constexpr int kMaxFalloffSections = 5;
inline constexpr float kMinBrushRadius = 0.5f;
inline constexpr float kMaxBrushRadius = 60.0f;

inline constexpr std::size_t kDefaultHistoryBytes = 512u << 20;  // 512 MiB of undo/redo data

class Document {
 public:
  // historyBudgetBytes bounds the memory held by undo + redo commands: the oldest undo steps are dropped when it is
  // exceeded. The most recent command is always kept, even when it alone is larger than the budget.
  explicit Document(std::size_t historyBudgetBytes = kDefaultHistoryBytes);
  Document(Document&&);
  Document& operator=(Document&&);
  ~Document();

  const Project& project() const { return m_state.project; }
  // The project file (*.fishproj) Save writes to; empty for a photo that was never saved as a project.
  const std::filesystem::path& filePath() const { return m_state.filePath; }
  bool hasPhoto() const { return !m_state.project.photo.empty(); }
  // True when there is work no file holds: the project differs from what was last opened from or saved to
  // filePath(), or there is a model that changed since it was last opened from or saved to a .glb (a .fishproj does
  // not hold the model, so saving only the project leaves a built or edited model unsaved).
  bool modified() const { return currentId() != m_savedId || modelUnsaved(); }
  // A model exists and changed since it was last opened or saved (Save model).
  bool modelUnsaved() const { return hasModel() && m_modelRevision != m_modelSavedRevision; }

  EditorSettings settings;

  // --- history
  // Applies `command` and pushes it on the undo stack; clears the redo stack.
  void execute(std::unique_ptr<Command> command);
  bool canUndo() const { return !m_undo.empty(); }
  bool canRedo() const { return !m_redo.empty(); }
  bool undo();  // false when there is nothing to undo
  bool redo();
  std::string undoLabel() const;  // "" when none
  std::string redoLabel() const;
  std::size_t undoCount() const { return m_undo.size(); }
  std::size_t redoCount() const { return m_redo.size(); }
  std::size_t historyBytes() const { return m_historyBytes; }
  std::size_t historyBudget() const { return m_historyBudget; }

  // --- revisions: each counter grows when the matching data changed (by execute, undo or redo)
  std::uint64_t revision() const { return m_revision; }  // any change to the project
  std::uint64_t photoRevision() const { return m_photoRevision; }
  std::uint64_t labelsRevision(Part p) const { return m_labelsRevision[partIndex(p)]; }
  std::uint64_t masksRevision() const { return m_masksRevision; }
  std::uint64_t modelRevision() const { return m_modelRevision; }  // the model or the model parameters

  // --- model stage
  const std::optional<FishModel>& model() const { return m_state.model; }
  bool hasModel() const { return m_state.model.has_value(); }
  // The parameters "Build 3D model" uses (equal to model()->params while there is a model).
  const ModelParams& modelParams() const { return m_state.modelParams; }
  // The *.glb the model was opened from or saved to; empty when none.
  const std::filesystem::path& modelPath() const { return m_state.modelPath; }

  // --- edits (each is one command; the *File ones throw fish::Error and leave the document unchanged on failure)
  // Adds a stroke to part p. Ignored (returns false) without a photo or for a stroke with no finite point or a
  // radius <= 0.
  bool addStroke(Part p, Stroke stroke);
  // Removes the part's marks (imported raster and strokes). Returns false when it had none.
  bool clearMarks(Part p);
  // Replaces the part's marks with an imported scribble PNG (seg::loadScribble; must have the photo's size).
  void importScribbleFile(Part p, const std::filesystem::path& path);
  // Writes the part's current labels as a scribble PNG (atomically).
  void exportScribbleFile(Part p, const std::filesystem::path& path) const;
  // Stores segmentation results as one undo step. Throws fish::Error(Software) on a result of the wrong size.
  void setSegmentation(std::vector<SegmentationResult> results, std::string label);
  // GrabCut iterations, clamped to 1..100; returns false when unchanged.
  bool setIterations(int iterations);
  // Replaces the project with a new one on the photo at `path` (any format seg::loadPhoto reads). Undoable.
  void openPhotoFile(const std::filesystem::path& path);
  // Replaces the project with the one in `path` (io::loadProject). Undoable; the document is then unmodified.
  void openProjectFile(const std::filesystem::path& path);
  // Opens `path` as a project when it ends in .fishproj, as a model when it ends in .glb, as a photo otherwise.
  void openFile(const std::filesystem::path& path);
  // Saves the project to `path` (io::saveProject, atomic) and makes it the document's file.
  void saveProjectFile(const std::filesystem::path& path);

  // --- model edits (one command each; on failure they throw fish::Error and leave the document unchanged)
  // "Build 3D model": fish::buildModel of the segmented project with modelParams() (fin settings start at zero), and
  // the eye seg::detectEye finds when modelParams().eyes.
  void buildModel();
  // New model parameters (fish::checkParams ranges; Usage otherwise). With a model it is rebuilt: spline point
  // counts refit the outlines from the project's contours (DataErr without a segmented project, e.g. a model opened
  // from a file), K, M, S, depth ratio, head and tilt overrides re-derive the sections (fish::rebuildSections, which
  // discards section edits), the depth scale alone keeps everything; the depth profile re-derives the sections too;
  // the eye is kept, and switching eyes on for a model without one looks for it (seg::detectEye). Returns false when
  // unchanged.
  bool setModelParams(const ModelParams& params, std::string label = "Model parameters");
  // One control-point move as one command (fish::moveSectionControlPoint: symmetric partner, falloff); throws
  // Usage without a model or for a bad index.
  bool moveSectionPoint(int section, int point, glm::dvec2 uv, bool symmetric, int falloffSections);
  // Stores the sections and fin depths of `edited` (a copy of model() changed by moveSectionControlPoint, e.g. the
  // editor's drag preview) as one command holding only the sections that differ. Returns false when none does.
  // Throws Software when `edited` has other section, control-point or fin counts than model().
  bool commitSectionEdit(const FishModel& edited, std::string label = "Drag section point");
  // Placement and thickness of fin `fin` (index into model()->fins; fish::checkFinSettings, Usage otherwise). Returns
  // false when unchanged.
  bool setFinSettings(int fin, const FinSettings& settings, std::string label = "Fin placement");
  // Replaces the whole state with the model in `path` (io::loadModel). There is no project behind it, so the
  // canvas photo is the model's body and fin textures composited over grey (photo size, RGB); the document is then
  // unmodified and Save writes nothing until the user saves the model or a project explicitly.
  void openModelFile(const std::filesystem::path& path);
  // Replaces the model with `model` (a blend of database models, a fit) as one command; the model parameters become
  // model.params. Throws fish::checkModel's DataErr and leaves the document unchanged. The photo, the project and
  // the model's file stay (Save model writes the new model where the old one was opened from).
  void setModel(FishModel model, std::string label);
  // io::saveModel (atomic); makes `path` the model's file. Usage without a model.
  void saveModelFile(const std::filesystem::path& path);

  // Display name for the title bar: the project or photo file name, "untitled" otherwise.
  std::string displayName() const;

 private:
  struct Entry {
    std::unique_ptr<Command> command;
    std::uint64_t id = 0;     // unique, increasing; identifies the state after this command
    std::size_t bytes = 0;    // command->byteSize() when last measured
  };
  std::uint64_t currentId() const { return m_undo.empty() ? m_baseId : m_undo.back().id; }
  void bump(const Changes& c);
  void measure(Entry& e);
  void enforceBudget();

  EditableState m_state;
  std::deque<Entry> m_undo;  // oldest first
  std::vector<Entry> m_redo; // next redo last
  std::uint64_t m_nextId = 1;
  std::uint64_t m_baseId = 0;   // id of the state below the oldest undo entry
  std::uint64_t m_savedId = 0;  // id of the state last opened or saved
  std::uint64_t m_modelSavedRevision = 0;  // modelRevision() when the model was last opened or saved
  std::size_t m_historyBudget;
  std::size_t m_historyBytes = 0;

  std::uint64_t m_revision = 0;
  std::uint64_t m_photoRevision = 0;
  std::array<std::uint64_t, kPartCount> m_labelsRevision{};
  std::uint64_t m_masksRevision = 0;
  std::uint64_t m_modelRevision = 0;
};

}  // namespace fish::editor
