#include "editor/blend_panels.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <set>

#include <imgui.h>

#include "editor/editor_app.h"
#include "geom/error.h"
#include "gl/model_renderer.h"
#include "io/file_util.h"
#include "io/model_file.h"
#include "io/morph_export.h"

namespace fish::editor {

namespace fs = std::filesystem;

namespace {

const ImVec4 kErrorColor(1.0f, 0.45f, 0.4f, 1.0f);

template <std::size_t N>
void copyTo(char (&buf)[N], const std::string& s) {
  std::snprintf(buf, N, "%s", s.c_str());
}

void wrappedError(const std::string& text) {
  if (text.empty()) return;
  ImGui::PushStyleColor(ImGuiCol_Text, kErrorColor);
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextUnformatted(text.c_str());
  ImGui::PopTextWrapPos();
  ImGui::PopStyleColor();
}

void wrappedHint(const char* text) {
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextDisabled("%s", text);
  ImGui::PopTextWrapPos();
}

}  // namespace

// --- ItemRects

void ItemRects::record(const std::string& name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  m_rects.emplace_back(name, glm::vec4(a.x, a.y, b.x, b.y));
}

std::optional<glm::vec4> ItemRects::find(const std::string& name) const {
  for (const auto& [n, r] : m_rects)
    if (n == name) return r;
  return std::nullopt;
}

// --- BlendStage: database

BlendStage::BlendStage() = default;
BlendStage::~BlendStage() = default;  // m_fit joins first (declared last), then the GL objects go

bool BlendStage::openDatabase(EditorApp& app, const fs::path& folder, bool create) {
  try {
    m_catalog.open(folder, create);
    m_dbError.clear();
    m_weights.prune(m_catalog);
    app.setMessage("Opened model database " + io::displayPath(m_catalog.folder()) + " (" +
                       std::to_string(m_catalog.entries().size()) + " models)",
                   false);
    return true;
  } catch (const std::exception& e) {
    m_dbError = e.what();
    app.setMessage(e.what(), true);
    return false;
  }
}

void BlendStage::openDefaultOnce(EditorApp& app) {
  if (m_catalog.isOpen() || m_triedDefault) return;
  m_triedDefault = true;
  try {
    openDatabase(app, io::defaultDatabasePath(), /*create=*/true);
  } catch (const std::exception& e) {  // defaultDatabasePath: neither XDG_DATA_HOME nor HOME
    m_dbError = e.what();
    app.setMessage(e.what(), true);
  }
}

bool BlendStage::addCurrentModel(EditorApp& app, const std::string& name) {
  if (!app.document().hasModel()) {
    app.setMessage("no model to add: build or open one first", true);
    return false;
  }
  return saveToDatabase(app, *app.document().model(), name, "model");
}

bool BlendStage::saveToDatabase(EditorApp& app, const FishModel& model, const std::string& name, const char* what) {
  try {
    const std::string used = m_catalog.add(model, name);
    app.setMessage(std::string("Added ") + what + " '" + used + "' to the database", false);
    return true;
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
}

bool BlendStage::removeModel(EditorApp& app, const std::string& name) {
  try {
    m_catalog.remove(name);
    m_weights.choose(name, false);
    app.setMessage("Removed '" + name + "' from the database", false);
    return true;
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
}

bool BlendStage::renameModel(EditorApp& app, const std::string& from, const std::string& to) {
  try {
    m_catalog.rename(from, to);
    m_weights.renamed(from, to);
    app.setMessage("Renamed '" + from + "' to '" + to + "'", false);
    return true;
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
}

const gl::RenderTarget* BlendStage::thumbnail(const io::ModelEntry& entry) const {
  const auto it = m_thumbnails.find(entry.sha256);
  return it == m_thumbnails.end() ? nullptr : &it->second;
}

int BlendStage::renderThumbnails(EditorApp& app, int budget) {
  if (!m_catalog.isOpen()) return 0;
  // Changes made outside the editor are picked up within a second; the stage's own add/remove/rename reload at once.
  // (A refresh lists the folder and stats every file: not something to do in every frame.)
  const auto now = std::chrono::steady_clock::now();
  if (now - m_lastRefresh >= std::chrono::seconds(1)) {
    m_lastRefresh = now;
    try {
      m_catalog.refresh();
    } catch (const std::exception& e) {
      m_dbError = e.what();
      return 0;
    }
  }
  std::set<std::string> listed;
  for (const io::ModelEntry& e : m_catalog.entries()) listed.insert(e.sha256);
  std::erase_if(m_thumbnails, [&](const auto& kv) { return !listed.contains(kv.first); });
  if (m_thumbRendererFailed) return 0;
  int rendered = 0;
  for (const io::ModelEntry& e : m_catalog.entries()) {
    if (rendered >= budget) break;
    if (e.broken || m_thumbnails.contains(e.sha256)) continue;
    try {
      if (!m_thumbRenderer) m_thumbRenderer = std::make_unique<gl::ModelRenderer>();
      m_thumbRenderer->setModel(m_catalog.load(e));
      gl::RenderTarget target = gl::RenderTarget::create(kThumbnailSize);
      m_thumbRenderer->render(target, m_thumbRenderer->presetView(gl::ViewPreset::Side, kThumbnailSize, false),
                              gl::RenderStyle{});
      m_thumbnails.emplace(e.sha256, std::move(target));
      ++m_thumbnailRenders;
    } catch (const std::exception& ex) {
      // A file that passed the index but does not render (or no renderer): say so once; the entry stays listed.
      if (!m_thumbRenderer) m_thumbRendererFailed = true;
      m_thumbnails.emplace(e.sha256, gl::RenderTarget());
      app.setMessage("thumbnail of '" + e.name + "': " + ex.what(), true);
    }
    ++rendered;
  }
  return rendered;
}

// --- BlendStage: blend

bool BlendStage::updatePreview(EditorApp& app) {
  const PreviewKey key = currentKey();
  if (m_previewKey == key) return false;
  ModelView& mv = app.modelView();
  if (mv.dragging()) return false;  // still pending: shown once the drag ends
  m_previewKey = key;
  m_blended.reset();
  if (m_weights.weights.empty()) {
    m_blendError.clear();
    if (mv.owner == ModelView::Owner::Blend) mv.end();
    return false;
  }
  try {
    m_blended = blendChosen(gatherBlend(m_catalog, m_weights), m_weights.normalise);
    m_blendError.clear();
    const bool first = mv.shown(app.document()) == nullptr;
    mv.showBlend(*m_blended);
    if (first) app.requestViewPreset(gl::ViewPreset::ThreeQuarter);
    return true;
  } catch (const std::exception& e) {
    m_blendError = e.what();
    if (mv.owner == ModelView::Owner::Blend) mv.end();
    return false;
  }
}

bool BlendStage::applyBlend(EditorApp& app) {
  updatePreview(app);
  if (!m_blended) {
    app.setMessage(m_blendError.empty() ? "nothing to apply: choose models and set their weights" : m_blendError,
                   true);
    return false;
  }
  if (app.busy() || app.modelView().dragging()) return false;
  try {
    app.document().setModel(*m_blended, "Apply blend");
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
  app.modelView().end();  // the document now holds what the preview showed
  app.setMessage("Applied the blend of " + std::to_string(m_weights.weights.size()) + " models", false);
  return true;
}

bool BlendStage::saveBlend(EditorApp& app, const std::string& name) {
  updatePreview(app);
  if (!m_blended) {
    app.setMessage(m_blendError.empty() ? "nothing to save: choose models and set their weights" : m_blendError, true);
    return false;
  }
  return saveToDatabase(app, *m_blended, name, "blend");
}

bool BlendStage::exportBlend(EditorApp& app, const fs::path& path, bool morphTargets) {
  updatePreview(app);
  if (!m_blended) {
    app.setMessage(m_blendError.empty() ? "nothing to export: choose models and set their weights" : m_blendError,
                   true);
    return false;
  }
  if (path.empty()) {
    app.setMessage("export: enter a file name", true);
    return false;
  }
  try {
    if (morphTargets) {
      const BlendInputs in = gatherBlend(m_catalog, m_weights);
      io::exportMorphTargets(in.models, in.names, in.weights, path);
    } else {
      io::saveModel(*m_blended, path);
    }
    app.setMessage("Exported " + std::string(morphTargets ? "morph-target blend to " : "blend to ") +
                       io::displayPath(path),
                   false);
    return true;
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
}

// --- BlendStage: fit

std::string BlendStage::fitBlocker(EditorApp& app) {
  if (m_fit.busy()) return "a fit is running";
  if (!app.document().project().part(Part::Body).segmented())
    return "No body mask: segment the body in the segmentation stage first.";
  if (!m_catalog.isOpen()) return "No model database is open.";
  std::size_t usable = 0;
  for (const io::ModelEntry& e : m_catalog.entries()) usable += e.broken ? 0 : 1;
  if (usable == 0) return "The database is empty: add models first (Add current model).";
  if (usable < 2) return "The database has one model: fitting blend weights needs at least 2.";
  std::size_t ticked = 0;
  for (const io::ModelEntry& e : m_catalog.entries()) ticked += !e.broken && m_weights.chosen(e.name) ? 1 : 0;
  if (ticked == 1) return "One model is ticked: tick at least 2 to fit among them, or none to fit among all.";
  return {};
}

bool BlendStage::startFit(EditorApp& app) {
  const std::string blocker = fitBlocker(app);
  if (!blocker.empty()) {
    app.setMessage(blocker, true);
    return false;
  }
  const FitSettings& s = m_fitSettings;
  FitRequest req;
  try {
    if (s.paper && (!(s.eps > 0.0) || !std::isfinite(s.eps)))
      throw Error(ExitCode::Usage, "fit: eps must be a number > 0");
    if (s.paper && (!(s.step > 0.0) || !std::isfinite(s.step)))
      throw Error(ExitCode::Usage, "fit: step must be a number > 0");
    const int iterations = s.paper ? s.iterations : s.simplexIterations;
    if (iterations < 0 || iterations > 100000) throw Error(ExitCode::Usage, "fit: iterations must be 0..100000");
    const Mask& body = app.document().project().part(Part::Body).mask;
    req.target = fitTarget(app.document().project(), s.size);
    req.masksRevision = app.document().masksRevision();
    req.photoSize = {body.width, body.height};
    // The ticked models (all when none is ticked), the document's facing.
    for (const io::ModelEntry& e : m_catalog.entries()) {
      if (e.broken) continue;
      if (m_weights.chosen(e.name)) req.options.chosen.push_back(req.names.size());
      req.names.push_back(e.name);
      req.models.push_back(m_catalog.canonical(e));
    }
    req.options.facing = fitFacing(app.document().model(), app.document().modelParams());
    req.options.method = s.paper ? FitMethod::Paper : FitMethod::Simplex;
    req.options.eps = s.eps;
    req.options.step = s.step;
    req.options.iterations = s.paper ? s.iterations : (s.simplexIterations > 0 ? s.simplexIterations : -1);
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
  const std::size_t n = req.names.size();
  if (!m_fit.start(std::move(req))) return false;
  m_fitOutcome.reset();
  app.setMessage("Fitting " + std::to_string(n) + " models to the body mask...", false);
  return true;
}

void BlendStage::finishFit(EditorApp& app, FitOutcome outcome) {
  app.setMessage(outcome.message, !outcome.ok);
  m_fitOutcome = std::move(outcome);
}

void BlendStage::pollFit(EditorApp& app) {
  if (std::optional<FitOutcome> out = m_fit.takeFinished()) finishFit(app, std::move(*out));
}

void BlendStage::waitForFit(EditorApp& app) {
  if (std::optional<FitOutcome> out = m_fit.wait()) finishFit(app, std::move(*out));
}

bool BlendStage::applyFit(EditorApp& app) {
  if (!m_fitOutcome || !m_fitOutcome->ok || !m_fitOutcome->model) {
    app.setMessage("no fit result to apply: run a fit first", true);
    return false;
  }
  if (app.busy() || app.modelView().dragging()) return false;
  if (m_fitOutcome->masksRevision != app.document().masksRevision()) {
    app.setMessage("the segmentation changed since this fit ran: fit again to apply", true);
    return false;
  }
  try {
    app.document().setModel(*m_fitOutcome->model, "Apply fit");
  } catch (const std::exception& e) {
    app.setMessage(e.what(), true);
    return false;
  }
  // The fitted weights drive the blend panel from now on (clamped: the paper's method may leave [0, 1]).
  BlendWeights w;
  w.normalise = true;
  for (std::size_t i = 0; i < m_fitOutcome->names.size(); ++i)
    w.set(m_fitOutcome->names[i], m_fitOutcome->result.weights[i]);
  m_weights = std::move(w);
  m_previewKey = currentKey();  // the document shows the placed fit; no preview of the same weights over it
  m_blended.reset();
  app.modelView().end();
  app.setMessage("Applied the fitted blend (IoU " + std::to_string(m_fitOutcome->result.iou) + ")", false);
  return true;
}

bool BlendStage::saveFit(EditorApp& app, const std::string& name) {
  if (!m_fitOutcome || !m_fitOutcome->ok || !m_fitOutcome->model) {
    app.setMessage("no fit result to save: run a fit first", true);
    return false;
  }
  return saveToDatabase(app, *m_fitOutcome->model, name, "fit");
}

}  // namespace fish::editor

namespace fish::editor {

// --- DatabasePanel

void DatabasePanel::drawContent(EditorApp& app) {
  BlendStage& stage = app.blendStage();
  m_rects.clear();
  stage.openDefaultOnce(app);
  stage.renderThumbnails(app, kThumbnailsPerFrame);
  ImGui::TextUnformatted("Model database");
  ImGui::Separator();
  drawFolder(app, stage);
  if (!stage.catalog().isOpen()) return;
  ImGui::Spacing();
  drawEntries(app, stage);
  drawRemoveConfirm(app, stage);
}

void DatabasePanel::drawFolder(EditorApp& app, BlendStage& stage) {
  if (!m_folderInitialised && stage.catalog().isOpen()) {
    copyTo(m_folder, stage.catalog().folder().string());
    m_folderInitialised = true;
  }
  ImGui::SetNextItemWidth(-60.0f);
  ImGui::InputText("##db_folder", m_folder, sizeof m_folder);
  m_rects.record("folder");
  ImGui::SameLine();
  if (ImGui::Button("Open")) {
    if (stage.openDatabase(app, fs::path(m_folder), /*create=*/false)) m_selected.clear();
  }
  m_rects.record("Open");
  if (!stage.catalog().isOpen()) wrappedError(stage.databaseError());
}

void DatabasePanel::drawEntries(EditorApp& app, BlendStage& stage) {
  const auto& entries = stage.catalog().entries();
  if (entries.empty()) wrappedHint("No models yet: build a model, then Add current model.");
  const float rowHeight = static_cast<float>(kThumbnailSize.y);
  if (ImGui::BeginTable("##db_models", 2, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg)) {
    ImGui::TableSetupColumn("thumb", ImGuiTableColumnFlags_WidthFixed, static_cast<float>(kThumbnailSize.x));
    ImGui::TableSetupColumn("name", ImGuiTableColumnFlags_WidthStretch);
    for (const io::ModelEntry& e : entries) {
      ImGui::TableNextRow(ImGuiTableRowFlags_None, rowHeight);
      ImGui::TableNextColumn();
      ImGui::PushID(e.name.c_str());
      const gl::RenderTarget* t = stage.thumbnail(e);
      if (t != nullptr && !t->empty())
        opaqueImage(t->color().id(), glm::vec2(kThumbnailSize));
      else
        ImGui::Dummy(ImVec2(static_cast<float>(kThumbnailSize.x), rowHeight));
      ImGui::TableNextColumn();
      if (ImGui::Selectable(e.name.c_str(), m_selected == e.name)) {
        m_selected = e.name;
        copyTo(m_renameTo, e.name);
      }
      m_rects.record("entry/" + e.name);
      if (e.broken)
        wrappedError("broken: " + e.error);
      else
        ImGui::TextDisabled("%zu fins, %.0f KiB", e.fins.size(), static_cast<double>(e.size) / 1024.0);
      ImGui::PopID();
    }
    ImGui::EndTable();
  }
  ImGui::Spacing();
  ImGui::SetNextItemWidth(-150.0f);
  ImGui::InputText("##add_name", m_addName, sizeof m_addName);
  m_rects.record("add name");
  ImGui::SameLine();
  ImGui::BeginDisabled(!app.document().hasModel());
  if (ImGui::Button("Add current model")) stage.addCurrentModel(app, m_addName);
  m_rects.record("Add current model");
  ImGui::EndDisabled();
  if (m_selected.empty() || stage.catalog().find(m_selected) == nullptr) {
    m_selected.clear();
    return;
  }
  ImGui::SetNextItemWidth(-150.0f);
  ImGui::InputText("##rename_to", m_renameTo, sizeof m_renameTo);
  m_rects.record("rename to");
  ImGui::SameLine();
  if (ImGui::Button("Rename")) {
    if (stage.renameModel(app, m_selected, m_renameTo)) m_selected = m_renameTo;
  }
  m_rects.record("Rename");
  ImGui::SameLine();
  if (ImGui::Button("Remove...")) m_confirmRemove = m_selected;
  m_rects.record("Remove");
}

void DatabasePanel::drawRemoveConfirm(EditorApp& app, BlendStage& stage) {
  if (!m_confirmRemove.empty() && !ImGui::IsPopupOpen(kRemoveTitle)) ImGui::OpenPopup(kRemoveTitle);
  if (!ImGui::BeginPopupModal(kRemoveTitle, nullptr, ImGuiWindowFlags_AlwaysAutoResize)) return;
  ImGui::Text("Delete '%s' from the database folder?", m_confirmRemove.c_str());
  bool close = false;
  if (ImGui::Button("Remove")) {
    if (stage.removeModel(app, m_confirmRemove)) m_selected.clear();
    close = true;
  }
  m_rects.record("confirm remove");
  ImGui::SameLine();
  if (ImGui::Button("Cancel") || ImGui::IsKeyPressed(ImGui::GetKeyIndex(ImGuiKey_Escape), false)) close = true;
  m_rects.record("cancel remove");
  if (close) {
    m_confirmRemove.clear();
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
}

// --- BlendPanel

void BlendPanel::drawContent(EditorApp& app) {
  BlendStage& stage = app.blendStage();
  m_rects.clear();
  ImGui::TextUnformatted("Blend");
  ImGui::Separator();
  BlendWeights& w = stage.weights();
  int usable = 0;
  for (const io::ModelEntry& e : stage.catalog().entries()) {
    if (e.broken) continue;
    ++usable;
    ImGui::PushID(e.name.c_str());
    bool on = w.chosen(e.name);
    if (ImGui::Checkbox("##chosen", &on)) w.choose(e.name, on);
    m_rects.record("choose/" + e.name);
    ImGui::SameLine();
    if (on) {
      double v = w.weight(e.name);
      const double lo = 0.0, hi = 1.0;
      ImGui::SetNextItemWidth(-1.0f);
      const std::string label = e.name + " %.3f";
      if (ImGui::SliderScalar("##weight", ImGuiDataType_Double, &v, &lo, &hi, label.c_str(),
                              ImGuiSliderFlags_AlwaysClamp))
        w.set(e.name, v);  // clamped again: NaN or out-of-range never reach the blend
      m_rects.record("weight/" + e.name);
    } else {
      ImGui::TextDisabled("%s", e.name.c_str());
    }
    ImGui::PopID();
  }
  if (usable == 0) wrappedHint("The database has no models to blend.");
  double sum = 0.0;
  for (const auto& kv : w.weights) sum += kv.second;
  ImGui::Checkbox("Normalise", &w.normalise);
  m_rects.record("Normalise");
  ImGui::SameLine();
  ImGui::TextDisabled("sum %.3f", sum);
  // Blend now, before the viewport (drawn after this panel) renders: the result shows in this frame.
  stage.updatePreview(app);
  wrappedError(stage.blendError());
  const bool have = stage.blended().has_value();
  ImGui::BeginDisabled(!have || app.busy());
  if (ImGui::Button("Apply")) stage.applyBlend(app);
  m_rects.record("Apply");
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::TextDisabled(app.modelView().owner == ModelView::Owner::Blend ? "viewport: blend (not applied)"
                                                                         : "viewport: document model");
  ImGui::BeginDisabled(!have);
  ImGui::SetNextItemWidth(-130.0f);
  ImGui::InputText("##save_name", m_saveName, sizeof m_saveName);
  ImGui::SameLine();
  if (ImGui::Button("Save to database")) stage.saveBlend(app, m_saveName);
  m_rects.record("Save to database");
  if (m_exportPath[0] == '\0') {
    std::error_code ec;
    copyTo(m_exportPath, (fs::current_path(ec) / "blend.glb").string());
  }
  ImGui::SetNextItemWidth(-100.0f);
  ImGui::InputText("##export_path", m_exportPath, sizeof m_exportPath);
  ImGui::SameLine();
  if (ImGui::Button("Export .glb")) stage.exportBlend(app, fs::path(m_exportPath), m_morph);
  m_rects.record("Export .glb");
  ImGui::Checkbox("as morph targets (one mesh, every chosen model a target)", &m_morph);
  ImGui::EndDisabled();
}

// --- FitPanel

void FitPanel::drawContent(EditorApp& app) {
  BlendStage& stage = app.blendStage();
  m_rects.clear();
  FitSettings& s = stage.fitSettings();
  ImGui::TextUnformatted("Fit to photo (body mask)");
  ImGui::Separator();
  const bool running = stage.fitBusy();
  ImGui::BeginDisabled(running);
  int method = s.paper ? 0 : 1;
  const char* methods[] = {"paper (gradient descent)", "simplex (default)"};
  ImGui::SetNextItemWidth(200.0f);
  if (ImGui::Combo("Method", &method, methods, 2)) s.paper = method == 0;
  m_rects.record("Method");
  if (s.paper) {
    ImGui::SetNextItemWidth(120.0f);
    ImGui::InputDouble("eps", &s.eps, 0.0, 0.0, "%.6f");
    ImGui::SameLine();
    ImGui::SetNextItemWidth(120.0f);
    ImGui::InputDouble("step", &s.step, 0.0, 0.0, "%.7f");
    ImGui::SetNextItemWidth(120.0f);
    ImGui::InputInt("iterations", &s.iterations);
  } else {
    ImGui::SetNextItemWidth(120.0f);
    ImGui::InputInt("iterations (0: default)", &s.simplexIterations);
  }
  s.iterations = std::clamp(s.iterations, 0, 100000);
  s.simplexIterations = std::clamp(s.simplexIterations, 0, 100000);
  int size[2] = {s.size.x, s.size.y};
  ImGui::SetNextItemWidth(160.0f);
  if (ImGui::InputInt2("target size", size)) s.size = glm::clamp(glm::ivec2(size[0], size[1]), 1, kMaxFitSide);
  ImGui::EndDisabled();

  const std::string blocker = stage.fitBlocker(app);
  ImGui::BeginDisabled(!blocker.empty());
  if (ImGui::Button("Start")) stage.startFit(app);
  m_rects.record("Start");
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!running);
  if (ImGui::Button("Cancel")) stage.cancelFit();
  m_rects.record("Cancel");
  ImGui::EndDisabled();
  if (!running && !blocker.empty()) {
    ImGui::SameLine();
    wrappedError(blocker);
  }

  const FitProgress p = stage.fitProgress();
  const float fraction = p.maxIterations > 0 ? std::min(1.0f, static_cast<float>(p.iteration) / p.maxIterations)
                                             : (p.running ? 0.0f : 1.0f);
  char overlay[64];
  std::snprintf(overlay, sizeof overlay, "%d / %d", p.iteration, p.maxIterations);
  ImGui::ProgressBar(fraction, ImVec2(-1.0f, 0.0f), overlay);
  if (!p.errors.empty()) {
    const float hi = *std::max_element(p.errors.begin(), p.errors.end());
    char label[64];
    std::snprintf(label, sizeof label, "E %.0f", p.errors.back());
    // The paper's Fig. 9: E (XOR pixels) per iteration, from 0 so the curve's fall reads as a fraction of E(w0).
    ImGui::PlotLines("##error_curve", p.errors.data(), static_cast<int>(p.errors.size()), 0, label, 0.0f,
                     hi * 1.05f + 1.0f, ImVec2(-1.0f, 90.0f));
    m_rects.record("error curve");
  }
  const std::optional<FitOutcome>& out = stage.fitOutcome();
  if (!out || running) return;
  if (!out->ok) {
    wrappedError(out->message);
    return;
  }
  ImGui::Text("IoU %.4f, %d iterations%s, %lld evaluations, %.2f s", out->result.iou, out->result.iterations,
              out->result.cancelled ? " (cancelled)" : "", static_cast<long long>(out->result.evaluations),
              out->result.seconds);
  ImGui::TextDisabled("facing %s, tilt %.1f deg, height x %.3f", out->result.headRight ? "right" : "left",
                      out->result.placement.tiltDegrees, out->result.placement.heightScale);
  for (std::size_t i = 0; i < out->names.size(); ++i) {
    if (i % 3 != 0) ImGui::SameLine();
    ImGui::TextDisabled("%s %.3f", out->names[i].c_str(), out->result.weights[i]);
  }
  ImGui::BeginDisabled(app.busy());
  if (ImGui::Button("Apply fit")) stage.applyFit(app);
  m_rects.record("Apply fit");
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::SetNextItemWidth(-130.0f);
  ImGui::InputText("##fit_name", m_saveName, sizeof m_saveName);
  ImGui::SameLine();
  if (ImGui::Button("Save to database")) stage.saveFit(app, m_saveName);
  m_rects.record("Save fit");
}

}  // namespace fish::editor
