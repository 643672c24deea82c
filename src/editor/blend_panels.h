#pragma once
// The blend stage of the editor (the paper's blendshapes): the model database with thumbnails, weight sliders whose
// textured blend shows live in the 3D viewport, and "Fit to photo", which fits the weights to the document's body
// mask on a worker thread.
//
// BlendStage holds the stage's state and its actions (what the buttons call; tests call them too); the three panels
// only draw it. Failures of the actions go to the status bar (EditorApp::setMessage(..., true)) and leave the
// database and the document unchanged.
// - Database: ModelCatalog (blend_model.h) over io::ModelDatabase, opened lazily at io::defaultDatabasePath() the
//   first time the stage is drawn (so the other stages never create that folder). Thumbnails: each entry's model
//   drawn small (kThumbnailSize, side view) by a ModelRenderer of its own (the viewport's keeps its uploads) into a
//   gl::RenderTarget per sha256, at most kThumbnailsPerFrame per frame so a large database does not stall a frame;
//   a hash seen once is never drawn again, and thumbnails of hashes no longer listed are freed.
// - Blend: the weights (BlendWeights, always finite and in [0, 1]) are blended whenever they changed
//   (blendChosen) and shown through ModelView::showBlend: the viewport uploads the result with setModel in the same
//   frame. The Document does not see the preview; Apply stores it as one ReplaceModelCommand (Document::setModel),
//   so one undo brings back the previous model.
// - Fit: FitJob (own GL context on its thread); the panel plots E per iteration live and shows progress and IoU.
//   Apply copies the fitted weights into the blend weights and stores the fitted blend, placed on the photo, as one
//   command.
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

#include "editor/blend_model.h"
#include "editor/fit_job.h"
#include "editor/panel.h"
#include "gl/render_target.h"

namespace fish::gl {
class ModelRenderer;
}

namespace fish::editor {

class EditorApp;

inline constexpr glm::ivec2 kThumbnailSize{96, 64};
inline constexpr int kThumbnailsPerFrame = 2;

// The fit panel's settings (fields of the panel).
struct FitSettings {
  bool paper = false;  // method: paper (central differences + fixed step), else simplex (the default)
  double eps = 0.001, step = 0.00002;
  int iterations = 315;  // paper's; simplex uses its own default unless simplexIterations > 0
  int simplexIterations = 0;
  glm::ivec2 size = kPaperFitSize;
};

class BlendStage {
 public:
  BlendStage();
  ~BlendStage();  // cancels and joins a running fit; frees the thumbnails (the GL context must be current)
  BlendStage(const BlendStage&) = delete;
  BlendStage& operator=(const BlendStage&) = delete;

  // --- database
  ModelCatalog& catalog() { return m_catalog; }
  // Opens a database folder (`create`: make it when missing). False + status message on failure.
  bool openDatabase(EditorApp& app, const std::filesystem::path& folder, bool create);
  // Opens io::defaultDatabasePath() unless a database is open or that already failed (then its reason is shown).
  void openDefaultOnce(EditorApp& app);
  const std::string& databaseError() const { return m_dbError; }
  bool addCurrentModel(EditorApp& app, const std::string& name);  // the document's model
  bool removeModel(EditorApp& app, const std::string& name);
  bool renameModel(EditorApp& app, const std::string& from, const std::string& to);
  // Renders up to `budget` missing thumbnails; returns how many it rendered. Re-reads the folder first.
  int renderThumbnails(EditorApp& app, int budget);
  // The thumbnail of an entry (by its sha256); nullptr while not rendered or for a broken entry.
  const gl::RenderTarget* thumbnail(const io::ModelEntry& entry) const;
  std::size_t thumbnailCount() const { return m_thumbnails.size(); }
  std::uint64_t thumbnailRenders() const { return m_thumbnailRenders; }

  // --- blend
  BlendWeights& weights() { return m_weights; }
  const BlendWeights& weights() const { return m_weights; }
  // Re-blends when the weights or the database changed since the last call and shows the result in the viewport.
  // Returns true when it blended. The error of the last attempt (e.g. the weights sum to 0) is in blendError().
  bool updatePreview(EditorApp& app);
  void invalidatePreview() { m_previewKey.reset(); }
  const std::string& blendError() const { return m_blendError; }
  const std::optional<FishModel>& blended() const { return m_blended; }
  bool applyBlend(EditorApp& app);  // the current blend becomes the document's model (one undo step)
  bool saveBlend(EditorApp& app, const std::string& name);  // into the database
  // io::saveModel of the blend, or with morphTargets io::exportMorphTargets of the chosen models.
  bool exportBlend(EditorApp& app, const std::filesystem::path& path, bool morphTargets);

  // --- fit to photo
  FitSettings& fitSettings() { return m_fitSettings; }
  // Why Start is disabled ("" when it is not): no body mask, fewer than 2 database models, a fit running.
  std::string fitBlocker(EditorApp& app);
  bool startFit(EditorApp& app);
  void cancelFit() { m_fit.cancel(); }
  bool fitBusy() const { return m_fit.busy(); }
  FitProgress fitProgress() const { return m_fit.progress(); }
  void pollFit(EditorApp& app);   // applies a finished fit's outcome to the panel (once per frame)
  void waitForFit(EditorApp& app);  // blocks until the fit ends, then as pollFit (tests)
  const std::optional<FitOutcome>& fitOutcome() const { return m_fitOutcome; }
  bool applyFit(EditorApp& app);
  bool saveFit(EditorApp& app, const std::string& name);

 private:
  struct PreviewKey {
    BlendWeights weights;
    std::uint64_t catalogRevision = 0;
    bool operator==(const PreviewKey&) const = default;
  };
  PreviewKey currentKey() const { return {m_weights, m_catalog.revision()}; }
  void finishFit(EditorApp& app, FitOutcome outcome);
  bool saveToDatabase(EditorApp& app, const FishModel& model, const std::string& name, const char* what);

  ModelCatalog m_catalog;
  bool m_triedDefault = false;
  std::string m_dbError;
  std::unique_ptr<gl::ModelRenderer> m_thumbRenderer;
  bool m_thumbRendererFailed = false;
  std::chrono::steady_clock::time_point m_lastRefresh{};  // of the database folder (renderThumbnails)
  std::map<std::string, gl::RenderTarget> m_thumbnails;  // by sha256
  std::uint64_t m_thumbnailRenders = 0;

  BlendWeights m_weights;
  std::optional<PreviewKey> m_previewKey;  // inputs of the last updatePreview attempt
  std::optional<FishModel> m_blended;      // its result when it succeeded
  std::string m_blendError;

  FitSettings m_fitSettings;
  FitJob m_fit;
  std::optional<FitOutcome> m_fitOutcome;
};

// Screen rectangles of named widgets in the last frame (tests press them with the synthetic mouse).
class ItemRects {
 public:
  void clear() { m_rects.clear(); }
  void record(const std::string& name);  // the last ImGui item
  std::optional<glm::vec4> find(const std::string& name) const;

 private:
  std::vector<std::pair<std::string, glm::vec4>> m_rects;
};

// A panel that records the rectangles of its named widgets each frame (tests find them by name).
class RecordingPanel : public Panel {
 public:
  std::optional<glm::vec4> itemRect(const std::string& name) const { return m_rects.find(name); }

 protected:
  ItemRects m_rects;
};

// Database list with thumbnails, the folder field, Add current model / Rename / Remove (with a confirmation).
class DatabasePanel final : public RecordingPanel {
 public:
  static constexpr const char* kRemoveTitle = "Remove model?";

 protected:
  const char* windowName() const override { return "##database"; }
  void drawContent(EditorApp& app) override;

 private:
  void drawFolder(EditorApp& app, BlendStage& stage);
  void drawEntries(EditorApp& app, BlendStage& stage);
  void drawRemoveConfirm(EditorApp& app, BlendStage& stage);
  char m_folder[1024] = {};
  char m_addName[80] = {};
  char m_renameTo[80] = {};
  std::string m_selected;       // entry the Rename / Remove buttons act on
  std::string m_confirmRemove;  // the entry the confirmation asks about ("" when none)
  bool m_folderInitialised = false;
};

// Checkboxes and weight sliders of the chosen models, Normalise, Apply, Save to database, Export.
class BlendPanel final : public RecordingPanel {
 protected:
  const char* windowName() const override { return "##blend"; }
  void drawContent(EditorApp& app) override;

 private:
  char m_saveName[80] = "blend";
  char m_exportPath[1024] = {};
  bool m_morph = false;
};

// Fit to photo: method and parameters, Start / Cancel, the live error curve, progress, IoU, Apply, Save.
class FitPanel final : public RecordingPanel {
 protected:
  const char* windowName() const override { return "##fit"; }
  void drawContent(EditorApp& app) override;

 private:
  char m_saveName[80] = "fit";
};

}  // namespace fish::editor
