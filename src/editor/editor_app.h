#pragma once
// The editor shell: one Document, the GL canvas renderer, the GrabCut job runner and the panels, drawn as one
// Dear ImGui frame per frame() call. Three stages (Stage): segmentation, model, and blend (blend_panels.h: the model
// database, weight sliders, fit to photo). Works in two set-ups:
// - desktop: constructed with a GLFW window; the glfw backend feeds input and display size;
// - headless (tests): constructed without a window on any current GL 4.5 context (gl::createHeadlessContext());
//   the caller sets ImGui::GetIO().MousePos / MouseDown[] / KeysDown[] (GLFW key codes) before each frame().
// Either way the opengl3 backend draws into whatever framebuffer is bound when frame() is called.
//
// Needs a current GL context for its whole life. Creates (and destroys) its own ImGui context.
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>

#include "editor/blend_panels.h"
#include "editor/canvas_panel.h"
#include "editor/document.h"
#include "editor/model_panels.h"
#include "editor/panels.h"
#include "editor/path_dialog.h"
#include "editor/persistence.h"
#include "editor/segmentation_job.h"
#include "gl/canvas_renderer.h"

struct GLFWwindow;
struct ImGuiContext;

namespace fish::gl {
class ModelRenderer;
}

namespace fish::editor {

class EditorApp {
 public:
  // window == nullptr: headless (no platform backend).
  explicit EditorApp(Document document = Document{}, GLFWwindow* window = nullptr);
  ~EditorApp();
  EditorApp(const EditorApp&) = delete;
  EditorApp& operator=(const EditorApp&) = delete;

  // One UI frame: ImGui::NewFrame, panels (the canvas renders into its own framebuffer), ImGui::Render, then the
  // opengl3 backend draws into the framebuffer bound on entry, with a viewport of `displaySize` pixels. Also
  // applies a finished segmentation job. dt in seconds. Headless, displaySize is also io.DisplaySize.
  void frame(glm::ivec2 displaySize, float dt);

  Document& document() { return m_document; }
  const Document& document() const { return m_document; }

  // --- actions (what menu items, buttons and shortcuts call). Failures go to the status bar and leave the
  // document unchanged; each returns true on success.
  bool openFile(const std::filesystem::path& path);  // photo; project (.fishproj); model (.glb)
  bool openPhoto(const std::filesystem::path& path);
  bool openProject(const std::filesystem::path& path);
  bool saveProject(const std::filesystem::path& path);
  bool save();  // to document().filePath(); opens Save As when there is none
  bool importScribble(const std::filesystem::path& path);  // into the current part
  bool exportScribble(const std::filesystem::path& path);  // of the current part
  bool undo();
  bool redo();
  bool clearCurrentPart();  // its marks
  bool clearCurrentMask();  // its segmentation result (mask, contour, texture)
  bool segmentCurrentPart();  // starts the job; the result arrives in a later frame()
  bool segmentAll();
  void cancelSegmentation();
  // --- model stage
  bool buildModel();  // "Build 3D model" from the segmented project; switches to the model stage
  bool openModel(const std::filesystem::path& path);  // a .glb, editable (see Document::openModelFile)
  bool saveModel(const std::filesystem::path& path);
  bool saveModelAs();  // to document().modelPath(), else opens the Save model dialog
  bool setModelParams(const ModelParams& params, const std::string& label);
  bool setFinSettings(int fin, const FinSettings& settings);
  void setStage(Stage stage);
  Stage stage() const { return m_document.settings.stage; }
  void requestViewPreset(gl::ViewPreset p) { m_viewport.requestPreset(p); }
  ModelView& modelView() { return m_modelView; }
  // The 3D renderer, created on first use (shader compilation); nullptr after a failure, which is in message().
  gl::ModelRenderer* modelRenderer();
  const ViewportPanel& viewport() const { return m_viewport; }
  const SectionPanel& sectionPanel() const { return m_section; }
  const ModelPanel& modelTools() const { return m_modelTools; }
  // --- blend stage
  BlendStage& blendStage() { return m_blend; }
  const DatabasePanel& databasePanel() const { return m_databasePanel; }
  const BlendPanel& blendPanel() const { return m_blendPanel; }
  const FitPanel& fitPanel() const { return m_fitPanel; }
  // Blocks until a running job is done and applies its outcome now, as frame() would (tests).
  void waitForJob();
  // Quit: asks first when there are unsaved changes (unless `force`, or setConfirmQuit(false)).
  void requestQuit(bool force = false);
  void setConfirmQuit(bool ask) { m_confirmQuit = ask; }
  bool quitConfirmed() const { return m_quitConfirmed; }
  void fitToWindow() { m_canvas.requestFit(); }

  // --- settings, autosave and crash recovery (off until enabled; runEditor enables it with the user's folders)
  // Takes over `p`: its settings apply (brush radius, overlay opacity), its start-up messages go to the status bar,
  // autosave runs every frame, and while it offers autosaves of crashed sessions the "Recover unsaved work" modal
  // is shown.
  void enablePersistence(std::unique_ptr<Persistence> p);
  Persistence* persistence() { return m_persistence.get(); }
  // The modal's actions, by index into persistence()->autosave()->recoveryOffered() (newest first). Recover puts the
  // autosaved project (and model) into the document as one undoable step; the document stays modified.
  bool recoverAutosave(std::size_t index);
  bool discardAutosave(std::size_t index);
  void dismissRecovery();  // "Later": offered again next start
  // A confirmed quit (the desktop loop calls it when quitConfirmed()): the autosave is removed and the settings are
  // written. Without it (a crash, a kill) the autosave stays for the next start.
  void cleanExit();

  // Opens the path dialog (File menu items and their shortcuts).
  void showPathDialog(PathDialog::Purpose purpose);

  // --- state for panels and tests
  bool busy() const { return m_job.busy(); }
  const SegmentationJob& job() const { return m_job; }
  const std::string& message() const { return m_message; }
  bool messageIsError() const { return m_messageIsError; }
  void setMessage(std::string text, bool error);
  std::string windowTitle() const;  // "fishmodel - name *"
  // Canvas rectangle of the last frame, in ImGui screen coordinates (pixels at framebuffer scale 1, origin
  // top-left of the window), and the photo <-> screen mapping it used.
  glm::vec2 canvasMin() const { return m_canvas.screenMin(); }
  glm::vec2 canvasSize() const { return m_canvas.screenSize(); }
  const gl::CanvasView& view() const { return m_canvas.view(); }
  glm::vec2 photoToScreen(glm::vec2 photo) const { return m_canvas.photoToScreen(photo); }
  glm::vec2 screenToPhoto(glm::vec2 screen) const { return m_canvas.screenToPhoto(screen); }
  const CanvasPanel& canvas() const { return m_canvas; }
  const ToolPanel& tools() const { return m_tools; }
  gl::CanvasRenderer& renderer() { return *m_renderer; }
  // True when the last frame saw user input (mouse motion, buttons, wheel, keys, text); the desktop loop redraws
  // continuously while input keeps coming and sleeps otherwise.
  bool sawInput() const { return m_sawInput; }
  std::uint64_t frameCount() const { return m_frames; }
  // Title of the modal shown in the last frame ("Open photo", "Unsaved changes", ...), "" when none.
  const char* openDialogTitle() const;

 private:
  void drawLayout(glm::vec2 display);
  void handleShortcuts();
  void pollJob();
  void reportError(const std::exception& e);
  void drawQuitConfirm();
  void drawRecoveryDialog();
  void noteFile(const std::filesystem::path& path);  // recent files (with persistence)
  void noteSaved();
  void dispatchPathDialog();
  static void onGlfwKey(GLFWwindow* window, int key, int scancode, int action, int mods);
  void flushDeferredKeyReleases();

  Document m_document;
  GLFWwindow* m_window = nullptr;
  ImGuiContext* m_imgui = nullptr;
  std::unique_ptr<gl::CanvasRenderer> m_renderer;
  std::unique_ptr<gl::ModelRenderer> m_modelRenderer;
  bool m_modelRendererFailed = false;
  ModelView m_modelView;
  SegmentationJob m_job;
  BlendStage m_blend;  // after the renderers: its fit thread is joined and its thumbnails freed first

  MainMenu m_menu;
  ToolPanel m_tools;
  CanvasPanel m_canvas;
  ModelPanel m_modelTools;
  ViewportPanel m_viewport;
  SectionPanel m_section;
  DatabasePanel m_databasePanel;
  BlendPanel m_blendPanel;
  FitPanel m_fitPanel;
  StatusBar m_status;
  PathDialog m_pathDialog;
  std::unique_ptr<Persistence> m_persistence;

  std::string m_message;
  bool m_messageIsError = false;
  bool m_confirmQuit = true;
  bool m_quitAsk = false;        // the "unsaved changes" modal should open
  bool m_quitConfirmed = false;  // the desktop loop should end
  bool m_sawInput = false;
  std::uint64_t m_frames = 0;

  // Workaround: ImGui 1.86 keeps only the current up/down state of each key (io.KeysDown[]), so a press and release
  // that arrive in the same glfwPollEvents batch (xdotool, fast typists, remote desktops) are never seen. Once a key
  // went down since the last frame, releases (of it and of the modifiers held with it) are held back until after
  // the next frame, so that frame sees the whole chord.
  struct KeyEvent {
    int key, scancode, mods;
  };
  bool m_keyPressedSinceFrame = false;
  std::vector<KeyEvent> m_deferredKeyReleases;
};

}  // namespace fish::editor
