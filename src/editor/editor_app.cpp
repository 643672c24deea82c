#include "editor/editor_app.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <exception>
#include <utility>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include "geom/error.h"
#include "geom/model_builder.h"
#include "gl/gl.h"
#include "gl/model_renderer.h"
#include "io/file_util.h"

namespace fish::editor {

namespace fs = std::filesystem;

namespace {

constexpr float kToolPanelWidth = 330.0f;
constexpr const char* kQuitTitle = "Unsaved changes";
constexpr const char* kRecoveryTitle = "Recover unsaved work";

// The glfw backend fills io.KeyMap with GLFW key codes; the headless path uses the same codes, so tests and
// shortcuts can name keys as GLFW_KEY_* either way.
void mapKeysLikeGlfwBackend(ImGuiIO& io) {
  io.KeyMap[ImGuiKey_Tab] = GLFW_KEY_TAB;
  io.KeyMap[ImGuiKey_LeftArrow] = GLFW_KEY_LEFT;
  io.KeyMap[ImGuiKey_RightArrow] = GLFW_KEY_RIGHT;
  io.KeyMap[ImGuiKey_UpArrow] = GLFW_KEY_UP;
  io.KeyMap[ImGuiKey_DownArrow] = GLFW_KEY_DOWN;
  io.KeyMap[ImGuiKey_PageUp] = GLFW_KEY_PAGE_UP;
  io.KeyMap[ImGuiKey_PageDown] = GLFW_KEY_PAGE_DOWN;
  io.KeyMap[ImGuiKey_Home] = GLFW_KEY_HOME;
  io.KeyMap[ImGuiKey_End] = GLFW_KEY_END;
  io.KeyMap[ImGuiKey_Insert] = GLFW_KEY_INSERT;
  io.KeyMap[ImGuiKey_Delete] = GLFW_KEY_DELETE;
  io.KeyMap[ImGuiKey_Backspace] = GLFW_KEY_BACKSPACE;
  io.KeyMap[ImGuiKey_Space] = GLFW_KEY_SPACE;
  io.KeyMap[ImGuiKey_Enter] = GLFW_KEY_ENTER;
  io.KeyMap[ImGuiKey_Escape] = GLFW_KEY_ESCAPE;
  io.KeyMap[ImGuiKey_KeyPadEnter] = GLFW_KEY_KP_ENTER;
  io.KeyMap[ImGuiKey_A] = GLFW_KEY_A;
  io.KeyMap[ImGuiKey_C] = GLFW_KEY_C;
  io.KeyMap[ImGuiKey_V] = GLFW_KEY_V;
  io.KeyMap[ImGuiKey_X] = GLFW_KEY_X;
  io.KeyMap[ImGuiKey_Y] = GLFW_KEY_Y;
  io.KeyMap[ImGuiKey_Z] = GLFW_KEY_Z;
}

bool pressed(int glfwKey, bool repeat = false) { return ImGui::IsKeyPressed(glfwKey, repeat); }

bool anyInput(const ImGuiIO& io) {
  if (io.MouseDelta.x != 0.0f || io.MouseDelta.y != 0.0f || io.MouseWheel != 0.0f || io.MouseWheelH != 0.0f)
    return true;
  if (io.InputQueueCharacters.Size > 0) return true;
  for (bool b : io.MouseDown)
    if (b) return true;
  for (bool b : io.KeysDown)
    if (b) return true;
  return false;
}

// Folder to suggest in path dialogs: the project's, else the photo's, else the working folder.
fs::path suggestFolder(const Document& doc) {
  if (!doc.filePath().empty()) return doc.filePath().parent_path();
  if (!doc.project().photoPath.empty()) return fs::path(doc.project().photoPath).parent_path();
  std::error_code ec;
  return fs::current_path(ec);
}

}  // namespace

EditorApp::EditorApp(Document document, GLFWwindow* window) : m_document(std::move(document)), m_window(window) {
  IMGUI_CHECKVERSION();
  ImGuiContext* previous = ImGui::GetCurrentContext();
  m_imgui = ImGui::CreateContext();
  ImGui::SetCurrentContext(m_imgui);
  bool glfwUp = false;
  try {
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // fixed layout: nothing to remember, and no imgui.ini left in the working folder
    io.LogFilename = nullptr;
    ImGui::StyleColorsDark();
    ImGui::GetStyle().WindowRounding = 0.0f;
    if (m_window != nullptr) {
      if (!ImGui_ImplGlfw_InitForOpenGL(m_window, true))
        throw Error(ExitCode::Software, "ImGui: the GLFW backend failed to initialise");
      glfwUp = true;
      // Our key callback sits in front of the backend's (see m_deferredKeyReleases) and forwards to it.
      glfwSetWindowUserPointer(m_window, this);
      glfwSetKeyCallback(m_window, &EditorApp::onGlfwKey);
    } else {
      mapKeysLikeGlfwBackend(io);
    }
    // The opengl3 backend loads its GL entry points itself (imgui_impl_opengl3_loader.h, via libGL.so.1); it works
    // on the EGL context too, because glvnd dispatches by the thread's current context.
    if (!ImGui_ImplOpenGL3_Init("#version 450 core"))
      throw Error(ExitCode::Software, "ImGui: the OpenGL 3 backend failed to initialise (no GL 4.5 context?)");
    try {
      m_renderer = std::make_unique<gl::CanvasRenderer>();
    } catch (...) {
      ImGui_ImplOpenGL3_Shutdown();
      throw;
    }
  } catch (...) {
    if (glfwUp) ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext(m_imgui);
    ImGui::SetCurrentContext(previous);
    throw;
  }
}

EditorApp::~EditorApp() {
  m_job.cancel();
  m_job.wait();
  ImGui::SetCurrentContext(m_imgui);
  ImGui_ImplOpenGL3_Shutdown();
  if (m_window != nullptr) {
    ImGui_ImplGlfw_Shutdown();  // also puts back the callbacks from before the backend, replacing ours
    glfwSetWindowUserPointer(m_window, nullptr);
  }
  ImGui::DestroyContext(m_imgui);
}

void EditorApp::onGlfwKey(GLFWwindow* window, int key, int scancode, int action, int mods) {
  auto* app = static_cast<EditorApp*>(glfwGetWindowUserPointer(window));
  if (app == nullptr) return;
  ImGui::SetCurrentContext(app->m_imgui);
  auto& deferred = app->m_deferredKeyReleases;
  if (action == GLFW_RELEASE && app->m_keyPressedSinceFrame) {
    deferred.push_back({key, scancode, mods});
    return;
  }
  if (action == GLFW_PRESS) {
    app->m_keyPressedSinceFrame = true;
    // Pressed again before its held-back release was delivered: it is down now, so drop that release.
    std::erase_if(deferred, [key](const KeyEvent& e) { return e.key == key; });
  }
  ImGui_ImplGlfw_KeyCallback(window, key, scancode, action, mods);
}

void EditorApp::flushDeferredKeyReleases() {
  m_keyPressedSinceFrame = false;
  for (const KeyEvent& e : m_deferredKeyReleases)
    ImGui_ImplGlfw_KeyCallback(m_window, e.key, e.scancode, GLFW_RELEASE, e.mods);
  m_deferredKeyReleases.clear();
}

void EditorApp::setMessage(std::string text, bool error) {
  m_message = std::move(text);
  m_messageIsError = error;
}

void EditorApp::reportError(const std::exception& e) { setMessage(e.what(), true); }

std::string EditorApp::windowTitle() const {
  std::string t = "fishmodel - " + m_document.displayName();
  if (m_document.modified()) t += " *";
  return t;
}

const char* EditorApp::openDialogTitle() const {
  if (m_pathDialog.isOpen()) return PathDialog::title(m_pathDialog.purpose());
  if (m_quitAsk) return kQuitTitle;
  if (m_persistence && m_persistence->autosave() && !m_persistence->autosave()->recoveryOffered().empty())
    return kRecoveryTitle;
  return "";
}

// --- frame

void EditorApp::frame(glm::ivec2 displaySize, float dt) {
  ImGui::SetCurrentContext(m_imgui);
  GLint target = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &target);

  ImGuiIO& io = ImGui::GetIO();
  if (m_window != nullptr) {
    ImGui_ImplGlfw_NewFrame();  // display size, framebuffer scale, time step, mouse, keys
  } else {
    io.DisplaySize = ImVec2(static_cast<float>(displaySize.x), static_cast<float>(displaySize.y));
    io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
    io.DeltaTime = dt > 0.0f ? dt : 1.0f / 60.0f;
  }
  ImGui_ImplOpenGL3_NewFrame();
  ImGui::NewFrame();
  m_sawInput = anyInput(io);

  pollJob();
  m_blend.pollFit(*this);  // in every stage, so a fit that ends while another stage is shown is reported
  if (m_persistence) {
    if (std::string err = m_persistence->tick(m_document); !err.empty()) setMessage(std::move(err), true);
  }
  handleShortcuts();
  drawLayout(glm::vec2(io.DisplaySize.x, io.DisplaySize.y));
  dispatchPathDialog();
  drawQuitConfirm();
  drawRecoveryDialog();
  ImGui::Render();

  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, static_cast<GLuint>(target));
  glViewport(0, 0, displaySize.x, displaySize.y);
  glDisable(GL_SCISSOR_TEST);
  // The panels draw no background of their own (see Panel::draw): the clear colour is the window colour.
  const ImVec4 bg = ImGui::GetStyleColorVec4(ImGuiCol_WindowBg);
  glClearColor(bg.x, bg.y, bg.z, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  if (m_window != nullptr) flushDeferredKeyReleases();  // this frame has seen them down
  ++m_frames;
}

void EditorApp::drawLayout(glm::vec2 display) {
  const float menuHeight = m_menu.draw(*this);
  const float statusHeight = StatusBar::height();
  const float panelWidth = std::min(kToolPanelWidth, std::max(0.0f, display.x * 0.45f));
  const float bodyHeight = std::max(0.0f, display.y - menuHeight - statusHeight);
  const float rightWidth = std::max(0.0f, display.x - panelWidth);
  if (stage() == Stage::Segmentation) {
    m_tools.draw(*this, {0.0f, menuHeight}, {panelWidth, bodyHeight});
    m_canvas.draw(*this, {panelWidth, menuHeight}, {rightWidth, bodyHeight});
  } else if (stage() == Stage::Blend) {
    // Database | blend sliders on the left; 3D viewport on top right, the fit panel below it. The blend panel is drawn
    // before the viewport, so a slider's new blend is uploaded and rendered in the same frame.
    const float dbHeight = std::floor(bodyHeight * 0.5f);
    const float viewHeight = std::floor(bodyHeight * 0.6f);
    m_databasePanel.draw(*this, {0.0f, menuHeight}, {panelWidth, dbHeight});
    m_blendPanel.draw(*this, {0.0f, menuHeight + dbHeight}, {panelWidth, bodyHeight - dbHeight});
    m_viewport.draw(*this, {panelWidth, menuHeight}, {rightWidth, viewHeight});
    m_fitPanel.draw(*this, {panelWidth, menuHeight + viewHeight}, {rightWidth, bodyHeight - viewHeight});
  } else {
    // Tools | 3D viewport on top; the section panel and the photo canvas below it. Drawn in this order so a
    // control-point drag (section panel) reaches the renderer before the viewport renders in the same frame.
    const float viewHeight = std::floor(bodyHeight * 0.6f);
    const float lowHeight = bodyHeight - viewHeight;
    const float sectionWidth = std::floor(std::min(rightWidth * 0.4f, lowHeight * 1.4f));
    m_modelTools.draw(*this, {0.0f, menuHeight}, {panelWidth, bodyHeight});
    m_section.draw(*this, {panelWidth, menuHeight + viewHeight}, {sectionWidth, lowHeight});
    m_viewport.draw(*this, {panelWidth, menuHeight}, {rightWidth, viewHeight});
    m_canvas.draw(*this, {panelWidth + sectionWidth, menuHeight + viewHeight},
                  {std::max(0.0f, rightWidth - sectionWidth), lowHeight});
  }
  m_status.draw(*this, {0.0f, display.y - statusHeight}, {display.x, statusHeight});
}

void EditorApp::handleShortcuts() {
  const ImGuiIO& io = ImGui::GetIO();
  // Keys belong to a text field while one is active, and to a modal while one is open.
  if (io.WantTextInput || m_pathDialog.isOpen() || m_quitAsk ||
      ImGui::IsPopupOpen(nullptr, ImGuiPopupFlags_AnyPopupId))
    return;
  if (io.KeyCtrl) {
    if (pressed(GLFW_KEY_Z, true)) io.KeyShift ? redo() : undo();
    if (pressed(GLFW_KEY_Y, true)) redo();
    if (pressed(GLFW_KEY_O))
      showPathDialog(io.KeyShift ? PathDialog::Purpose::OpenProject : PathDialog::Purpose::OpenPhoto);
    if (pressed(GLFW_KEY_S)) {
      if (io.KeyShift)
        showPathDialog(PathDialog::Purpose::SaveProject);
      else
        save();
    }
    if (pressed(GLFW_KEY_I)) showPathDialog(PathDialog::Purpose::ImportScribble);
    if (pressed(GLFW_KEY_E)) showPathDialog(PathDialog::Purpose::ExportScribble);
    if (pressed(GLFW_KEY_Q)) requestQuit();
    if (pressed(GLFW_KEY_B)) buildModel();
    if (pressed(GLFW_KEY_M)) saveModelAs();
    if (pressed(GLFW_KEY_ENTER) || pressed(GLFW_KEY_KP_ENTER)) io.KeyShift ? segmentAll() : segmentCurrentPart();
    return;
  }
  if (io.KeyAlt || io.KeySuper) return;
  for (int i = 0; i < kPartCount; ++i)
    if (pressed(GLFW_KEY_1 + i)) m_document.settings.currentPart = static_cast<Part>(i);
  if (pressed(GLFW_KEY_F)) fitToWindow();
  if (pressed(GLFW_KEY_ESCAPE) && busy()) cancelSegmentation();
}

void EditorApp::pollJob() {
  if (std::optional<JobOutcome> out = m_job.takeFinished()) {
    const ApplyReport r = applyOutcome(m_document, std::move(*out));
    setMessage(r.message, r.error);
  }
}

void EditorApp::waitForJob() {
  if (std::optional<JobOutcome> out = m_job.wait()) {
    const ApplyReport r = applyOutcome(m_document, std::move(*out));
    setMessage(r.message, r.error);
  }
}

// --- dialogs

void EditorApp::showPathDialog(PathDialog::Purpose purpose) {
  using P = PathDialog::Purpose;
  const bool edits = purpose != P::ExportScribble && purpose != P::SaveProject && purpose != P::SaveModel;
  if (busy() && edits) {
    setMessage("busy: wait for the segmentation to finish or cancel it", true);
    return;
  }
  const bool needsPhoto = purpose == P::SaveProject || purpose == P::ImportScribble || purpose == P::ExportScribble;
  if (needsPhoto && !m_document.hasPhoto()) {
    setMessage("open a photo first", true);
    return;
  }
  const fs::path folder = suggestFolder(m_document);
  const std::string part(partName(m_document.settings.currentPart));
  fs::path initial;
  switch (purpose) {
    case P::OpenPhoto:
    case P::OpenProject: initial = folder.empty() ? fs::path() : folder / ""; break;
    case P::SaveProject:
      if (!m_document.filePath().empty())
        initial = m_document.filePath();
      else
        initial = folder / (fs::path(m_document.project().photoPath).stem().string() + ".fishproj");
      break;
    case P::ImportScribble:
    case P::ExportScribble: initial = folder / ("scribble_" + part + ".png"); break;
    case P::OpenModel: initial = folder.empty() ? fs::path() : folder / ""; break;
    case P::SaveModel: {
      if (!m_document.hasModel()) {
        setMessage("no model to save: build one first", true);
        return;
      }
      if (!m_document.modelPath().empty()) {
        initial = m_document.modelPath();
      } else {
        const std::string stem = fs::path(m_document.project().photoPath).stem().string();
        initial = folder / ((stem.empty() ? std::string("fish") : stem) + ".glb");
      }
      break;
    }
  }
  m_pathDialog.open(purpose, initial);
}

void EditorApp::dispatchPathDialog() {
  const std::optional<fs::path> path = m_pathDialog.draw();
  if (!path) return;
  using P = PathDialog::Purpose;
  switch (m_pathDialog.purpose()) {
    case P::OpenPhoto: openFile(*path); break;  // a .fishproj typed here opens as a project
    case P::OpenProject: openProject(*path); break;
    case P::SaveProject: {
      fs::path p = *path;
      if (p.extension().empty()) p += ".fishproj";
      saveProject(p);
      break;
    }
    case P::ImportScribble: importScribble(*path); break;
    case P::ExportScribble: exportScribble(*path); break;
    case P::OpenModel: openModel(*path); break;
    case P::SaveModel: {
      fs::path p = *path;
      if (p.extension().empty()) p += ".glb";
      saveModel(p);
      break;
    }
  }
}

void EditorApp::requestQuit(bool force) {
  if (force || !m_confirmQuit || !m_document.modified())
    m_quitConfirmed = true;
  else
    m_quitAsk = true;
}

void EditorApp::drawQuitConfirm() {
  constexpr const char* kTitle = kQuitTitle;
  if (m_quitAsk && !ImGui::IsPopupOpen(kTitle)) ImGui::OpenPopup(kTitle);
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (!ImGui::BeginPopupModal(kTitle, nullptr, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings))
    return;
  ImGui::Text("%s has unsaved changes.", m_document.displayName().c_str());
  bool close = false;
  if (!m_document.filePath().empty()) {
    if (ImGui::Button("Save and quit")) {
      close = true;
      if (save()) m_quitConfirmed = true;
    }
    ImGui::SameLine();
  }
  if (ImGui::Button("Quit without saving")) {
    close = true;
    m_quitConfirmed = true;
  }
  ImGui::SameLine();
  if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape), false)) close = true;
  if (close) {
    m_quitAsk = false;
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
}

// --- persistence

void EditorApp::enablePersistence(std::unique_ptr<Persistence> p) {
  m_persistence = std::move(p);
  if (!m_persistence) return;
  const io::Settings& s = m_persistence->settings();
  m_document.settings.brushRadius = std::clamp(s.brushRadius, kMinBrushRadius, kMaxBrushRadius);
  m_document.settings.overlayOpacity = std::clamp(s.overlayOpacity, 0.0f, 1.0f);
  for (std::string& m : m_persistence->takeMessages()) setMessage(std::move(m), true);
}

void EditorApp::noteFile(const fs::path& path) {
  if (!m_persistence) return;
  if (std::string err = m_persistence->noteFile(path); !err.empty()) setMessage(std::move(err), true);
}

void EditorApp::noteSaved() {
  if (m_persistence) m_persistence->onSaved(m_document);
}

bool EditorApp::recoverAutosave(std::size_t index) {
  AutosaveController* a = m_persistence ? m_persistence->autosave() : nullptr;
  if (a == nullptr || index >= a->recoveryOffered().size() || busy()) return false;
  const io::Recoverable r = a->recoveryOffered()[index];  // a copy: recover() changes the list
  try {
    io::RecoveredDocument d = a->recover(r);
    const bool hasModel = d.model.has_value();
    m_modelView.end();
    m_document.execute(std::make_unique<ReplaceProjectCommand>(recoveredState(std::move(d)), "Recover autosave"));
    a->dismissOffered();  // one document at a time: the others stay on disk for the next start
    if (hasModel) {
      m_document.settings.currentSection = static_cast<int>(m_document.model()->sections.size()) / 2;
      setStage(Stage::Model);
    }
    m_canvas.requestFit();
    setMessage("Recovered " + (r.meta.displayName.empty() ? r.session : r.meta.displayName) +
                   " (unsaved: save it to keep it)",
               false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::discardAutosave(std::size_t index) {
  AutosaveController* a = m_persistence ? m_persistence->autosave() : nullptr;
  if (a == nullptr || index >= a->recoveryOffered().size()) return false;
  const io::Recoverable r = a->recoveryOffered()[index];
  try {
    a->discardOffered(r);
    setMessage("Discarded the autosave of " + (r.meta.displayName.empty() ? r.session : r.meta.displayName), false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

void EditorApp::dismissRecovery() {
  if (m_persistence && m_persistence->autosave()) m_persistence->autosave()->dismissOffered();
}

void EditorApp::cleanExit() {
  if (!m_persistence) return;
  m_persistence->settings().brushRadius = m_document.settings.brushRadius;
  m_persistence->settings().overlayOpacity = m_document.settings.overlayOpacity;
  m_persistence->onCleanExit();
}

void EditorApp::drawRecoveryDialog() {
  AutosaveController* a = m_persistence ? m_persistence->autosave() : nullptr;
  if (a == nullptr || a->recoveryOffered().empty() || m_quitAsk || m_pathDialog.isOpen()) return;
  if (!ImGui::IsPopupOpen(kRecoveryTitle)) ImGui::OpenPopup(kRecoveryTitle);
  const ImGuiViewport* vp = ImGui::GetMainViewport();
  ImGui::SetNextWindowPos(ImVec2(vp->WorkPos.x + vp->WorkSize.x * 0.5f, vp->WorkPos.y + vp->WorkSize.y * 0.5f),
                          ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
  if (!ImGui::BeginPopupModal(kRecoveryTitle, nullptr,
                              ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings))
    return;
  ImGui::TextUnformatted("fishmodel did not exit cleanly last time. Unsaved work was autosaved:");
  ImGui::Separator();
  std::optional<std::size_t> recover, discard;
  const auto& offers = a->recoveryOffered();
  for (std::size_t i = 0; i < offers.size(); ++i) {
    const io::Recoverable& r = offers[i];
    ImGui::PushID(static_cast<int>(i));
    char when[64] = "?";
    const std::time_t t = static_cast<std::time_t>(r.savedAtUnix);
    if (std::tm tm{}; localtime_r(&t, &tm) != nullptr) std::strftime(when, sizeof when, "%Y-%m-%d %H:%M:%S", &tm);
    ImGui::Text("%s  (saved %s%s)", r.meta.displayName.empty() ? r.session.c_str() : r.meta.displayName.c_str(), when,
                r.hasModel ? ", with a 3D model" : "");
    if (!r.meta.projectPath.empty()) ImGui::TextDisabled("project: %s", r.meta.projectPath.string().c_str());
    if (!r.error.empty()) {
      ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "cannot be recovered: %s", r.error.c_str());
    } else if (ImGui::Button("Recover")) {
      recover = i;
    }
    if (r.error.empty()) ImGui::SameLine();
    if (ImGui::Button("Discard")) discard = i;
    ImGui::PopID();
    ImGui::Separator();
  }
  bool later = ImGui::Button("Later") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape), false);
  ImGui::SameLine();
  ImGui::TextDisabled("(Enter recovers the newest; Later keeps them for the next start)");
  if (!recover && !discard && !later && ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Enter), false))
    for (std::size_t i = 0; i < offers.size(); ++i)
      if (offers[i].error.empty()) {
        recover = i;
        break;
      }
  if (recover)
    recoverAutosave(*recover);
  else if (discard)
    discardAutosave(*discard);
  else if (later)
    dismissRecovery();
  if (a->recoveryOffered().empty()) ImGui::CloseCurrentPopup();
  ImGui::EndPopup();
}

// --- actions

bool EditorApp::openFile(const fs::path& path) {
  if (path.extension() == ".glb") return openModel(path);
  return path.extension() == ".fishproj" ? openProject(path) : openPhoto(path);
}

bool EditorApp::openPhoto(const fs::path& path) {
  if (busy()) return false;
  try {
    m_document.openPhotoFile(path);
    noteFile(path);
    const Image& p = m_document.project().photo;
    setMessage("Opened " + io::displayPath(path) + " (" + std::to_string(p.width) + "x" + std::to_string(p.height) +
                   ")",
               false);
    m_canvas.requestFit();
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::openProject(const fs::path& path) {
  if (busy()) return false;
  try {
    m_document.openProjectFile(path);
    noteFile(path);
    setMessage("Opened project " + io::displayPath(path), false);
    m_canvas.requestFit();
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::saveProject(const fs::path& path) {
  try {
    m_document.saveProjectFile(path);
    noteSaved();
    noteFile(path);
    setMessage("Saved " + io::displayPath(path), false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::save() {
  if (!m_document.hasPhoto()) {
    setMessage("nothing to save: open a photo first", true);
    return false;
  }
  if (m_document.filePath().empty()) {
    showPathDialog(PathDialog::Purpose::SaveProject);
    return false;
  }
  if (!saveProject(m_document.filePath())) return false;
  // The project file does not hold the model: save it too (to its file, else ask for one), so Save leaves nothing
  // unsaved and "Save and quit" loses no model edits.
  if (m_document.modelUnsaved()) {
    if (m_document.modelPath().empty()) {
      setMessage("Saved the project; the 3D model is not saved yet: choose a file for it", false);
      showPathDialog(PathDialog::Purpose::SaveModel);
      return false;
    }
    return saveModel(m_document.modelPath());
  }
  return true;
}

bool EditorApp::importScribble(const fs::path& path) {
  if (busy()) return false;
  try {
    const Part p = m_document.settings.currentPart;
    m_document.importScribbleFile(p, path);
    const LabelMap& l = m_document.project().part(p).baseLabels;
    setMessage("Imported " + io::displayPath(path) + " for " + std::string(partName(p)) + ": " +
                   std::to_string(l.count(Label::Foreground)) + " foreground, " +
                   std::to_string(l.count(Label::Background)) + " background px",
               false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::exportScribble(const fs::path& path) {
  try {
    m_document.exportScribbleFile(m_document.settings.currentPart, path);
    setMessage("Exported " + std::string(partName(m_document.settings.currentPart)) + " marks to " +
                   io::displayPath(path),
               false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::undo() {
  if (busy() || m_modelView.dragging()) return false;  // not under a drag: its commit would not match the model
  if (m_modelView.preview) m_modelView.end();  // an unapplied blend preview: show the document's model again
  const std::string label = m_document.undoLabel();
  try {
    if (!m_document.undo()) return false;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
  setMessage("Undo " + label, false);
  return true;
}

bool EditorApp::redo() {
  if (busy() || m_modelView.dragging()) return false;
  if (m_modelView.preview) m_modelView.end();
  const std::string label = m_document.redoLabel();
  try {
    if (!m_document.redo()) return false;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
  setMessage("Redo " + label, false);
  return true;
}

bool EditorApp::clearCurrentPart() {
  if (busy()) return false;
  return m_document.clearMarks(m_document.settings.currentPart);
}

bool EditorApp::clearCurrentMask() {
  const Part p = m_document.settings.currentPart;
  if (busy() || !m_document.project().part(p).segmented()) return false;
  m_document.setSegmentation({SegmentationResult{p, {}, {}, {}}}, "Clear mask (" + std::string(partName(p)) + ")");
  return true;
}

bool EditorApp::segmentCurrentPart() {
  if (busy() || !m_document.hasPhoto()) return false;
  const Part p = m_document.settings.currentPart;
  if (!m_document.project().part(p).hasMarks()) {
    setMessage("no marks for " + std::string(partName(p)) + ": paint foreground (red) and background (blue) first",
               true);
    return false;
  }
  if (!startSegmentation(m_job, m_document, {p}, "Segment " + std::string(partName(p)))) return false;
  setMessage("Segmenting " + std::string(partName(p)) + "...", false);
  return true;
}

bool EditorApp::segmentAll() {
  if (busy() || !m_document.hasPhoto()) return false;
  std::vector<Part> parts = partsWithMarks(m_document.project());
  if (parts.empty()) {
    setMessage("no part has marks yet", true);
    return false;
  }
  if (!startSegmentation(m_job, m_document, std::move(parts), "Segment all")) return false;
  setMessage("Segmenting all marked parts...", false);
  return true;
}

void EditorApp::cancelSegmentation() {
  if (busy()) m_job.cancel();
}

}  // namespace fish::editor

namespace fish::editor {

// --- model stage

gl::ModelRenderer* EditorApp::modelRenderer() {
  if (!m_modelRenderer && !m_modelRendererFailed) {
    try {
      m_modelRenderer = std::make_unique<gl::ModelRenderer>();
    } catch (const std::exception& e) {
      m_modelRendererFailed = true;  // shown once; the viewport then says it is unavailable
      reportError(e);
    }
  }
  return m_modelRenderer.get();
}

void EditorApp::setStage(Stage stage) {
  if (stage == m_document.settings.stage) return;
  m_modelView.end();  // a half-done drag preview belongs to the stage it started in
  m_document.settings.stage = stage;
  if (stage == Stage::Blend) m_blend.invalidatePreview();  // show the chosen blend again
  m_canvas.requestFit();  // the canvas changes size between the stages
}

bool EditorApp::buildModel() {
  if (busy()) return false;
  try {
    m_modelView.end();
    m_document.buildModel();
    const FishModel& m = *m_document.model();
    char buf[160];
    std::snprintf(buf, sizeof buf, "Built model: %d sections x %d points, %zu fins; body fit %.2f / %.2f px",
                  static_cast<int>(m.sections.size()), m.params.sectionPoints, m.fins.size(), m.fitMeanError,
                  m.fitMaxError);
    setMessage(buf, false);
    m_document.settings.currentSection = static_cast<int>(m.sections.size()) / 2;
    setStage(Stage::Model);
    m_viewport.requestPreset(gl::ViewPreset::ThreeQuarter);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::openModel(const fs::path& path) {
  if (busy()) return false;
  try {
    m_modelView.end();
    m_document.openModelFile(path);
    noteFile(path);
    setMessage("Opened model " + io::displayPath(path), false);
    m_document.settings.currentSection = static_cast<int>(m_document.model()->sections.size()) / 2;
    setStage(Stage::Model);
    m_canvas.requestFit();
    m_viewport.requestPreset(gl::ViewPreset::ThreeQuarter);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::saveModel(const fs::path& path) {
  try {
    m_document.saveModelFile(path);
    noteSaved();
    noteFile(path);
    setMessage("Saved model " + io::displayPath(path), false);
    return true;
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::saveModelAs() {
  if (!m_document.hasModel()) {
    setMessage("no model to save: build one first", true);
    return false;
  }
  showPathDialog(PathDialog::Purpose::SaveModel);
  return false;
}

bool EditorApp::setModelParams(const ModelParams& params, const std::string& label) {
  if (busy() || m_modelView.preview) return false;
  try {
    return m_document.setModelParams(params, label);
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

bool EditorApp::setFinSettings(int fin, const FinSettings& settings) {
  try {
    return m_document.setFinSettings(fin, settings);
  } catch (const std::exception& e) {
    reportError(e);
    return false;
  }
}

}  // namespace fish::editor
