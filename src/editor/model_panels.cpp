#include "editor/model_panels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/mat4x4.hpp>
#include <glm/matrix.hpp>
#include <imgui.h>

#include "editor/document.h"
#include "editor/editor_app.h"
#include "geom/section_edit.h"
#include "gl/model_renderer.h"

namespace fish::editor {

namespace {

constexpr float kWheelZoomStep = 1.15f;     // zoom factor per wheel notch
constexpr float kOrbitDegreesPerPixel = 0.4f;
constexpr float kClickSlopPixels = 3.0f;    // a press that moves less than this is a click (pick), not a drag
constexpr float kPointPickRadius = 9.0f;    // screen px around a section control point that grab it
constexpr int kSectionCurveSamples = 96;
constexpr float kInteractiveScale = 0.5f;   // viewport resolution while the picture changes every frame

ImVec2 toIm(glm::vec2 v) { return ImVec2(v.x, v.y); }
glm::vec2 toGlm(ImVec2 v) { return glm::vec2(v.x, v.y); }

ImU32 partColorU32(Part p, int alpha = 255) {
  const auto c = partColor(p);
  return IM_COL32(c[0], c[1], c[2], alpha);
}

int clampSection(const FishModel& m, int k) {
  return std::clamp(k, 0, std::max(0, static_cast<int>(m.sections.size()) - 1));
}

}  // namespace

// --- ModelView

const FishModel* ModelView::shown(const Document& doc) const {
  if (preview) return &*preview;
  return doc.model() ? &*doc.model() : nullptr;
}

bool ModelView::begin(const Document& doc, Owner by) {
  if (preview) return owner == by;
  if (!doc.hasModel()) return false;
  preview = *doc.model();
  owner = by;
  bodyDirty = finsDirty = false;
  return true;
}

void ModelView::end() {
  if (!preview) return;
  preview.reset();
  owner = Owner::None;
  bodyDirty = finsDirty = modelDirty = false;
  uploadedRevision.reset();  // the renderer holds the preview's meshes: upload the Document's model again
}

void ModelView::showBlend(FishModel model) {
  preview = std::move(model);
  owner = Owner::Blend;
  bodyDirty = finsDirty = false;
  modelDirty = true;
  uploadedRevision.reset();
}

void ModelView::sync(const Document& doc, gl::ModelRenderer& renderer) {
  if (preview) {
    if (modelDirty) {
      renderer.setModel(*preview);  // incremental: only what differs from the last upload is sent
      modelDirty = false;
      ++uploads;
    }
    if (bodyDirty) {
      renderer.updateBodyMesh(loft.build(*preview));  // in place: K and S do not change under a drag
      renderer.setSectionCurves(gl::sectionCurves(*preview));
      bodyDirty = false;
      ++uploads;
    }
    if (finsDirty) {
      renderer.setFinMeshes(finMeshes(*preview));
      finsDirty = false;
      ++uploads;
    }
    return;
  }
  if (doc.hasModel() && uploadedRevision != doc.modelRevision()) {
    renderer.setModel(*doc.model());
    uploadedRevision = doc.modelRevision();
    ++uploads;
  }
}

// --- ModelPanel

std::optional<glm::vec4> ModelPanel::itemRect(const std::string& name) const {
  for (const auto& [n, r] : m_rects)
    if (n == name) return r;
  return std::nullopt;
}

void ModelPanel::recordItem(const std::string& name) {
  const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
  m_rects.emplace_back(m_rectPrefix + name, glm::vec4(a.x, a.y, b.x, b.y));
}

bool ModelPanel::heldSlider(const char* label, double current, double lo, double hi, const char* format, double& out,
                            bool isInt) {
  const ImGuiID id = ImGui::GetID(label);
  double v = m_heldId == id ? m_held : current;
  ImGui::SetNextItemWidth(-110.0f);
  bool changed;
  if (isInt) {
    int i = static_cast<int>(std::lround(v));
    changed = ImGui::SliderInt(label, &i, static_cast<int>(lo), static_cast<int>(hi), format,
                               ImGuiSliderFlags_AlwaysClamp);
    v = i;
  } else {
    changed = ImGui::SliderScalar(label, ImGuiDataType_Double, &v, &lo, &hi, format, ImGuiSliderFlags_AlwaysClamp);
  }
  recordItem(label);
  if (changed) {
    m_heldId = id;
    m_held = v;
  }
  if (ImGui::IsItemDeactivatedAfterEdit() && m_heldId == id) {
    m_heldId = 0;
    out = m_held;
    return out != current;
  }
  if (!ImGui::IsItemActive() && m_heldId == id) m_heldId = 0;
  return false;
}

void ModelPanel::drawContent(EditorApp& app) {
  m_rects.clear();
  m_rectPrefix.clear();
  ImGui::TextUnformatted("Model");
  ImGui::Separator();
  drawBuild(app);
  if (!app.document().hasModel()) return;
  ImGui::Spacing();
  drawParams(app);
  ImGui::Spacing();
  drawDisplay(app);
  ImGui::Spacing();
  drawSectionTools(app);
  ImGui::Spacing();
  drawFins(app);
  ImGui::Spacing();
  ImGui::Separator();
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextDisabled(
      "Viewport: left drag orbits, middle drag pans, wheel zooms, click the body to pick a section. Section panel: "
      "drag the control points. Photo: click to pick a section. Ctrl+Z / Ctrl+Y: undo / redo.");
  ImGui::PopTextWrapPos();
}

void ModelPanel::drawBuild(EditorApp& app) {
  Document& doc = app.document();
  ImGui::BeginDisabled(app.busy() || !doc.project().part(Part::Body).segmented());
  if (ImGui::Button(doc.hasModel() ? "Rebuild model" : "Build 3D model")) app.buildModel();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!doc.hasModel());
  if (ImGui::Button("Save .glb...")) app.saveModelAs();
  ImGui::EndDisabled();
  ImGui::SameLine();
  if (ImGui::Button("Open .glb...")) app.showPathDialog(PathDialog::Purpose::OpenModel);
  if (!doc.hasModel()) {
    ImGui::PushTextWrapPos(0.0f);
    ImGui::TextDisabled("Segment the body (and any fins) in the segmentation stage, then build the model.");
    ImGui::PopTextWrapPos();
    return;
  }
  const FishModel& m = *doc.model();
  // Fit errors of the least-squares outline splines (section 1 of the design: mean / max pixel-to-curve distance).
  if (ImGui::BeginTable("##fit", 3, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg)) {
    ImGui::TableSetupColumn("spline", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableSetupColumn("mean px", ImGuiTableColumnFlags_WidthFixed, 60.0f);
    ImGui::TableSetupColumn("max px", ImGuiTableColumnFlags_WidthFixed, 60.0f);
    ImGui::TableHeadersRow();
    auto row = [](const std::string& name, int points, double mean, double max) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::Text("%s (%d pts)", name.c_str(), points);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", mean);
      ImGui::TableNextColumn();
      ImGui::Text("%.2f", max);
    };
    row("body", m.bodyOutline.size(), m.fitMeanError, m.fitMaxError);
    for (const FinModel& f : m.fins) row(std::string(partName(f.kind)), f.outline.size(), f.fitMeanError, f.fitMaxError);
    ImGui::EndTable();
  }
  ImGui::TextDisabled("head %s, tilt %.1f deg, axis %.0f px", m.axis.headRight ? "right" : "left",
                      m.axis.tiltDegrees, m.axis.length());
}

void ModelPanel::drawParams(EditorApp& app) {
  const Document& doc = app.document();
  const ModelParams cur = doc.modelParams();
  ImGui::Separator();
  ImGui::TextDisabled("Parameters (each change is one undo step)");
  const bool enabled = !app.busy() && !app.modelView().preview;
  ImGui::BeginDisabled(!enabled);
  double v = 0.0;
  ModelParams p = cur;
  if (heldSlider("Sections K", cur.sections, 2, 200, "%d", v, true)) {
    p.sections = static_cast<int>(v);
    app.setModelParams(p, "Sections");
  }
  if (heldSlider("Section pts M", cur.sectionPoints, 4, 32, "%d", v, true)) {
    p.sectionPoints = static_cast<int>(v);
    app.setModelParams(p, "Section points");
  }
  if (heldSlider("Body spline N", cur.bodySplinePoints, 8, 128, "%d", v, true)) {
    p.bodySplinePoints = static_cast<int>(v);
    app.setModelParams(p, "Body spline points");
  }
  if (heldSlider("Fin spline N", cur.finSplinePoints, 6, 64, "%d", v, true)) {
    p.finSplinePoints = static_cast<int>(v);
    app.setModelParams(p, "Fin spline points");
  }
  if (heldSlider("Depth ratio", cur.depthRatio, 0.05, 2.0, "%.2f", v)) {
    p.depthRatio = v;
    app.setModelParams(p, "Depth ratio");
  }
  if (heldSlider("Depth scale", cur.depthScale, 0.05, 4.0, "%.2f", v)) {
    p.depthScale = v;
    app.setModelParams(p, "Depth scale");
  }
  // The paper's constant b = depthRatio * a, or thinner towards the tail.
  int profile = cur.depthProfile == DepthProfile::Natural ? 1 : 0;
  ImGui::SetNextItemWidth(-110.0f);
  if (ImGui::Combo("Depth profile", &profile, "paper\0natural\0")) {
    p = cur;
    p.depthProfile = profile == 1 ? DepthProfile::Natural : DepthProfile::Paper;
    app.setModelParams(p, "Depth profile");
  }
  recordItem("Depth profile");
  // The exported .glb's length (viewer frame: +Y up, snout towards +Z); the meshes and the photo frame are unchanged.
  if (heldSlider("Length (m)", cur.lengthMetres, 0.01, 5.0, "%.3f", v)) {
    p.lengthMetres = v;
    app.setModelParams(p, "Export length");
  }
  bool eyes = cur.eyes;
  if (ImGui::Checkbox("Eyes", &eyes)) {
    p = cur;
    p.eyes = eyes;
    app.setModelParams(p, eyes ? "Show eyes" : "Hide eyes");
  }
  recordItem("Eyes");
  if (cur.eyes && doc.model()) {
    ImGui::SameLine();
    if (doc.model()->eye)
      ImGui::TextDisabled("(%.0f, %.0f), r %.1f px", doc.model()->eye->center.x, doc.model()->eye->center.y,
                          doc.model()->eye->radius);
    else
      ImGui::TextDisabled("(none found on the photo)");
  }
  int head = !cur.headRight ? 0 : (*cur.headRight ? 1 : 2);
  ImGui::SetNextItemWidth(-110.0f);
  if (ImGui::Combo("Head", &head, "auto\0right\0left\0")) {
    p = cur;
    p.headRight = head == 0 ? std::nullopt : std::optional<bool>(head == 1);
    app.setModelParams(p, "Head direction");
  }
  bool tiltOverride = cur.tiltDegrees.has_value();
  if (ImGui::Checkbox("Tilt override", &tiltOverride)) {
    p = cur;
    p.tiltDegrees = tiltOverride ? std::optional<double>(doc.model()->axis.tiltDegrees) : std::nullopt;
    app.setModelParams(p, "Tilt override");
  }
  if (cur.tiltDegrees) {
    if (heldSlider("Tilt", *cur.tiltDegrees, -45.0, 45.0, "%.1f deg", v)) {
      p = cur;
      p.tiltDegrees = v;
      app.setModelParams(p, "Tilt");
    }
  }
  ImGui::EndDisabled();
}

void ModelPanel::drawDisplay(EditorApp& app) {
  EditorSettings& s = app.document().settings;
  ImGui::Separator();
  ImGui::TextDisabled("Display");
  ImGui::Checkbox("Textured", &s.textured);
  ImGui::SameLine();
  ImGui::Checkbox("Wireframe", &s.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("Sections", &s.sectionCurves);
  if (ImGui::Button("Side")) app.requestViewPreset(gl::ViewPreset::Side);
  ImGui::SameLine();
  if (ImGui::Button("Front")) app.requestViewPreset(gl::ViewPreset::Front);
  ImGui::SameLine();
  if (ImGui::Button("Top")) app.requestViewPreset(gl::ViewPreset::Top);
  ImGui::SameLine();
  if (ImGui::Button("3/4")) app.requestViewPreset(gl::ViewPreset::ThreeQuarter);
  ImGui::Checkbox("Splines over photo", &s.showSplines);
}

void ModelPanel::drawSectionTools(EditorApp& app) {
  Document& doc = app.document();
  EditorSettings& s = doc.settings;
  const FishModel& m = *doc.model();
  ImGui::Separator();
  ImGui::TextDisabled("Cross-section editing");
  const int k = static_cast<int>(m.sections.size());
  s.currentSection = clampSection(m, s.currentSection);
  ImGui::SetNextItemWidth(-110.0f);
  ImGui::SliderInt("Section", &s.currentSection, 0, std::max(0, k - 1), "%d", ImGuiSliderFlags_AlwaysClamp);
  ImGui::Checkbox("Symmetric (left/right)", &s.symmetricEdit);
  ImGui::SetNextItemWidth(-110.0f);
  ImGui::SliderInt("Falloff", &s.falloffSections, 0, kMaxFalloffSections, "%d sections", ImGuiSliderFlags_AlwaysClamp);
}

void ModelPanel::drawFins(EditorApp& app) {
  Document& doc = app.document();
  const FishModel& m = *doc.model();
  if (m.fins.empty()) return;
  ImGui::Separator();
  ImGui::TextDisabled("Fins");
  ModelView& mv = app.modelView();
  const bool sectionDrag = mv.owner == ModelView::Owner::SectionDrag;
  ImGui::BeginDisabled(sectionDrag);
  for (int i = 0; i < static_cast<int>(m.fins.size()); ++i) {
    const FinModel& fin = m.fins[i];
    ImGui::PushID(i);
    ImGui::PushStyleColor(ImGuiCol_Text, ImGui::ColorConvertU32ToFloat4(partColorU32(fin.kind)));
    const std::string name(partName(fin.kind));
    const bool open = ImGui::TreeNode(name.c_str());
    ImGui::PopStyleColor();
    recordItem(name);
    if (open) {
      m_rectPrefix = name + "/";
      const FinSettings cur = fin.settings;
      FinSettings next = cur;
      bool commit = false;
      const double reach = std::max(20.0, 0.5 * m.axis.length());
      commit |= heldSlider("Along", cur.along, -reach, reach, "%.1f px", next.along);
      commit |= heldSlider("Up", cur.up, -reach * 0.5, reach * 0.5, "%.1f px", next.up);
      commit |= heldSlider("Opening", cur.openingDegrees, -90.0, 90.0, "%.1f deg", next.openingDegrees);
      commit |= heldSlider("Tilt", cur.tiltDegrees, -90.0, 90.0, "%.1f deg", next.tiltDegrees);
      commit |= heldSlider("Thickness", cur.thicknessPercent, kMinFinThicknessPercent, kMaxFinThicknessPercent,
                           "%.2f %% of length", next.thicknessPercent);
      // Live preview while one of this fin's sliders is held: the fin meshes follow the slider every frame.
      const ImGuiID ids[5] = {ImGui::GetID("Along"), ImGui::GetID("Up"), ImGui::GetID("Opening"),
                              ImGui::GetID("Tilt"), ImGui::GetID("Thickness")};
      const int held = static_cast<int>(std::find(ids, ids + 5, m_heldId) - ids);
      if (held < 5 && mv.begin(doc, ModelView::Owner::FinSlider)) {
        FinSettings live = cur;
        double* fields[5] = {&live.along, &live.up, &live.openingDegrees, &live.tiltDegrees, &live.thicknessPercent};
        *fields[held] = m_held;
        if (mv.preview->fins[i].settings != live) {
          mv.preview->fins[i].settings = live;
          mv.finsDirty = true;
        }
      }
      if (commit) {
        mv.end();
        app.setFinSettings(i, next);  // one command per slider drag
      }
      // This kind's own spline N (0 = the "Fin spline N" above); refits the outline from the contour.
      ModelParams params = doc.modelParams();
      int& kindN = params.finKindSplinePoints[static_cast<std::size_t>(partIndex(fin.kind))];
      double nv = 0.0;
      if (heldSlider("Spline N (0: all fins)", kindN, 0, 64, kindN == 0 ? "default" : "%d", nv, true)) {
        kindN = static_cast<int>(nv) < 6 ? (static_cast<int>(nv) < 3 ? 0 : 6) : static_cast<int>(nv);
        app.setModelParams(params, name + " spline points");
      }
      m_rectPrefix.clear();
      ImGui::TreePop();
    }
    ImGui::PopID();
  }
  ImGui::EndDisabled();
  if (mv.owner == ModelView::Owner::FinSlider && m_heldId == 0) mv.end();  // released without a change
}

// --- ViewportPanel

void ViewportPanel::drawContent(EditorApp& app) {
  Document& doc = app.document();
  m_min = toGlm(ImGui::GetCursorScreenPos());
  m_size = glm::max(toGlm(ImGui::GetContentRegionAvail()), glm::vec2(0.0f));
  if (m_size.x < 1.0f || m_size.y < 1.0f) return;
  ModelView& mv = app.modelView();
  const FishModel* model = mv.shown(doc);
  if (model == nullptr) {
    ImGui::SetCursorScreenPos(toIm(m_min + glm::vec2(16.0f)));
    ImGui::TextDisabled("No model yet: segment the body, then Build 3D model.");
    return;
  }
  gl::ModelRenderer* renderer = app.modelRenderer();
  if (renderer == nullptr) {
    ImGui::SetCursorScreenPos(toIm(m_min + glm::vec2(16.0f)));
    ImGui::TextDisabled("The 3D renderer is unavailable (see the status bar).");
    return;
  }
  const glm::ivec2 px = fullResolution();
  try {
    mv.sync(doc, *renderer);
    if (m_pendingPreset) {
      m_view = renderer->presetView(*m_pendingPreset, px, true);
      m_pendingPreset.reset();
    }
  } catch (const std::exception& e) {
    if (app.message() != e.what()) app.setMessage(e.what(), true);
    return;
  }

  // Input first, so this frame's orbit/pan/zoom shows now; the image is drawn over the button afterwards.
  ImGui::InvisibleButton("##viewport_input", toIm(m_size),
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonMiddle);
  handleInput(app, ImGui::IsItemHovered(), ImGui::IsItemActivated());

  // While the picture changes every frame (an orbit or pan drag, a control-point or fin-slider drag) it renders at
  // kInteractiveScale of the resolution: on llvmpipe the full-size textured render is most of such a frame. The
  // full-size render follows on the first frame after the interaction.
  const bool interactive = (m_drag != Drag::None && m_dragMoved) || mv.dragging();
  gl::RenderTarget& target = interactive ? m_fastTarget : m_target;
  const glm::ivec2 size =
      interactive ? glm::max(glm::ivec2(glm::vec2(px) * kInteractiveScale), glm::ivec2(1)) : px;
  const EditorSettings& s = doc.settings;
  const RenderKey key{size, m_view, s.textured, s.wireframe, s.sectionCurves, clampSection(*model, s.currentSection),
                      mv.uploads};
  try {
    if (target.empty() || target.size() != size) target = gl::RenderTarget::create(size);
    if (m_rendered != key) {
      gl::RenderStyle style;
      style.textured = s.textured;
      style.wireframe = s.wireframe;
      style.sectionCurves = s.sectionCurves;
      style.highlightSection = s.sectionCurves ? key.highlight : -1;
      renderer->render(target, m_view, style);
      m_rendered = key;
      ++m_renders;
    }
    m_shownFast = interactive;
  } catch (const std::exception& e) {
    if (app.message() != e.what()) app.setMessage(e.what(), true);
    return;
  }
  ImGui::SetCursorScreenPos(toIm(m_min));
  opaqueImage(target.color().id(), m_size);
}

glm::ivec2 ViewportPanel::fullResolution() const {
  // Render at framebuffer resolution (HiDPI: the framebuffer scale is > 1).
  const glm::vec2 scale = toGlm(ImGui::GetIO().DisplayFramebufferScale);
  return glm::max(glm::ivec2(glm::round(m_size * scale)), glm::ivec2(1));
}

void ViewportPanel::handleInput(EditorApp& app, bool hovered, bool activated) {
  const ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse = toGlm(io.MousePos);
  if (hovered && io.MouseWheel != 0.0f) {
    m_view.kind = gl::ViewParams::Kind::Orbit;
    m_view.orbit = gl::zoomBy(m_view.orbit, std::pow(kWheelZoomStep, io.MouseWheel));
  }
  if (activated && m_drag == Drag::None) {
    m_dragButton = ImGui::IsMouseClicked(ImGuiMouseButton_Middle) ? ImGuiMouseButton_Middle : ImGuiMouseButton_Left;
    m_drag = m_dragButton == ImGuiMouseButton_Middle ? Drag::Pan : Drag::Orbit;
    m_pressPos = mouse;
    m_dragMoved = false;
  }
  if (m_drag == Drag::None) return;
  if (glm::distance(mouse, m_pressPos) > kClickSlopPixels) m_dragMoved = true;
  const glm::vec2 d = toGlm(io.MouseDelta);
  if (m_dragMoved && (d.x != 0.0f || d.y != 0.0f)) {
    m_view.kind = gl::ViewParams::Kind::Orbit;
    const glm::vec2 scale = toGlm(io.DisplayFramebufferScale);
    if (m_drag == Drag::Orbit)
      m_view.orbit = gl::orbitBy(m_view.orbit, -d.x * kOrbitDegreesPerPixel, d.y * kOrbitDegreesPerPixel);
    else
      m_view.orbit = gl::panBy(m_view.orbit, d * scale, m_size.y * scale.y);
  }
  if (!io.MouseDown[m_dragButton]) {
    if (m_drag == Drag::Orbit && !m_dragMoved) pickSection(app, mouse);
    m_drag = Drag::None;
  }
}

void ViewportPanel::pickSection(EditorApp& app, glm::vec2 mouse) {
  Document& doc = app.document();
  const FishModel* model = app.modelView().shown(doc);
  gl::ModelRenderer* renderer = app.modelRenderer();
  if (model == nullptr || renderer == nullptr) return;
  // Ray through the pixel, met with the photo plane z = 0 (where the side view shows the photo's body).
  const glm::ivec2 size = fullResolution();
  const glm::vec2 pixel = (mouse - m_min) * (glm::vec2(size) / m_size);
  gl::CameraMatrices cm;
  try {
    cm = gl::cameraMatrices(m_view, size, renderer->photoFrame(), renderer->bounds());
  } catch (const std::exception&) {
    return;
  }
  const glm::mat4 inv = glm::inverse(cm.projection * cm.view);
  const glm::vec2 ndc(2.0f * pixel.x / size.x - 1.0f, 1.0f - 2.0f * pixel.y / size.y);
  auto unproject = [&](float z) {
    const glm::vec4 p = inv * glm::vec4(ndc, z, 1.0f);
    return glm::vec3(p) / p.w;
  };
  const glm::vec3 a = unproject(0.0f), b = unproject(0.5f);
  if (std::abs(b.z - a.z) < 1e-6f * glm::distance(a, b)) return;  // the view is edge-on to the photo plane
  const float t = -a.z / (b.z - a.z);
  const glm::vec3 world = a + t * (b - a);
  const glm::dvec2 photo = worldToPhoto(*model, glm::dvec3(world));
  const double s = model->axis.param(photo);
  if (s < 0.0 || s > 1.0) return;  // beyond the snout or the tail: not on the body
  const int k = sectionAt(*model, photo);
  if (k >= 0) doc.settings.currentSection = k;
}

// --- SectionPanel

glm::vec2 SectionPanel::toScreen(glm::dvec2 uv) const {
  return m_center + m_scale * glm::vec2(static_cast<float>(uv.y * m_depthScale), static_cast<float>(-uv.x));
}

glm::dvec2 SectionPanel::toSection(glm::vec2 screen) const {
  const glm::vec2 d = (screen - m_center) / m_scale;
  return {-static_cast<double>(d.y), static_cast<double>(d.x) / m_depthScale};
}

glm::vec2 SectionPanel::controlPointScreen(int j) const {
  if (j < 0 || j >= static_cast<int>(m_points.size())) return glm::vec2(-1.0f);
  return m_points[j];
}

void SectionPanel::drawContent(EditorApp& app) {
  Document& doc = app.document();
  ModelView& mv = app.modelView();
  m_points.clear();
  const FishModel* model = mv.shown(doc);
  if (model == nullptr || model->sections.empty()) {
    ImGui::TextDisabled("Cross-section: no model");
    return;
  }
  EditorSettings& s = doc.settings;
  const int k = clampSection(*model, m_dragPoint >= 0 ? m_dragSection : s.currentSection);
  const BodySection& sec = model->sections[k];
  ImGui::Text("Section %d / %d  (s = %.3f)", k, static_cast<int>(model->sections.size()) - 1, sec.s);
  const glm::vec2 origin = toGlm(ImGui::GetCursorScreenPos());
  const glm::vec2 avail = glm::max(toGlm(ImGui::GetContentRegionAvail()), glm::vec2(1.0f));
  m_depthScale = model->params.depthScale;
  // Scale from the section's built ellipse (edits do not change it), so the picture does not rescale under a drag;
  // the margin leaves room to pull points outward.
  const double extentU = std::max(sec.a, 1.0), extentV = std::max(sec.b * m_depthScale, 1.0);
  m_scale = static_cast<float>(std::min(0.33 * avail.y / extentU, 0.33 * avail.x / extentV));
  m_center = origin + 0.5f * avail;

  ImGui::InvisibleButton("##section_input", toIm(avail), ImGuiButtonFlags_MouseButtonLeft);
  const bool hovered = ImGui::IsItemHovered();
  const bool activated = ImGui::IsItemActivated();
  const ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse = toGlm(io.MousePos);

  // Press on a control point: start the drag on a preview copy of the model.
  if (activated && m_dragPoint < 0 && !app.busy()) {
    const int j = pickSectionControlPoint(sec, toSection(mouse), kPointPickRadius / m_scale);
    if (j >= 0 && mv.begin(doc, ModelView::Owner::SectionDrag)) {
      m_dragPoint = j;
      m_dragSection = k;
      m_grabOffset = sec.shape.control[j] - toSection(mouse);
    }
  }
  if (m_dragPoint >= 0) {
    if (!mv.preview || mv.owner != ModelView::Owner::SectionDrag) {
      m_dragPoint = -1;  // the preview was dropped under us (stage switch)
    } else {
      FishModel& pm = *mv.preview;
      const glm::dvec2 target = toSection(mouse) + m_grabOffset;
      if (std::isfinite(target.x) && std::isfinite(target.y) && target != pm.sections[k].shape.control[m_dragPoint]) {
        moveSectionControlPoint(pm, k, m_dragPoint, target, s.symmetricEdit,
                                std::clamp(s.falloffSections, 0, kMaxFalloffSections));
        mv.bodyDirty = true;  // the viewport, drawn after this panel, re-lofts and renders in this frame
        for (const FinModel& f : pm.fins) mv.finsDirty = mv.finsDirty || f.paired;
      }
      if (!io.MouseDown[ImGuiMouseButton_Left]) {
        const FishModel edited = std::move(pm);
        mv.end();
        m_dragPoint = -1;
        try {
          doc.commitSectionEdit(edited);  // the whole drag: one undo step
        } catch (const std::exception& e) {
          app.setMessage(e.what(), true);
        }
        model = mv.shown(doc);
      }
    }
  }

  // Draw (from the preview while dragging, so the curve follows the mouse in this frame).
  const BodySection& shown = model->sections[k];
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(toIm(origin), toIm(origin + avail), true);
  dl->AddRectFilled(toIm(origin), toIm(origin + avail), IM_COL32(24, 24, 28, 255));
  dl->AddLine(toIm(glm::vec2(origin.x, m_center.y)), toIm(glm::vec2(origin.x + avail.x, m_center.y)),
              IM_COL32(80, 80, 90, 255));
  dl->AddLine(toIm(glm::vec2(m_center.x, origin.y)), toIm(glm::vec2(m_center.x, origin.y + avail.y)),
              IM_COL32(80, 80, 90, 255));
  std::vector<ImVec2> pts;
  pts.reserve(kSectionCurveSamples);
  for (const glm::dvec2& q : shown.shape.sample(kSectionCurveSamples)) pts.push_back(toIm(toScreen(q)));
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(255, 215, 40, 255), ImDrawFlags_Closed, 2.0f);
  pts.clear();
  for (const glm::dvec2& c : shown.shape.control) {
    m_points.push_back(toScreen(c));
    pts.push_back(toIm(m_points.back()));
  }
  dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), IM_COL32(150, 150, 160, 120), ImDrawFlags_Closed, 1.0f);
  int hot = m_dragPoint;
  if (hot < 0 && hovered) hot = pickSectionControlPoint(shown, toSection(mouse), kPointPickRadius / m_scale);
  const int partner = hot >= 0 && s.symmetricEdit ? mirrorControlPoint(hot, shown.shape.size()) : -1;
  for (int j = 0; j < static_cast<int>(m_points.size()); ++j) {
    const ImU32 col = j == hot ? IM_COL32(255, 80, 60, 255) : j == partner ? IM_COL32(255, 160, 120, 255)
                                                                           : IM_COL32(235, 235, 235, 255);
    dl->AddCircleFilled(pts[j], j == hot ? 6.0f : 4.5f, col);
    dl->AddCircle(pts[j], j == hot ? 6.0f : 4.5f, IM_COL32(0, 0, 0, 200));
  }
  dl->AddText(toIm(origin + glm::vec2(4.0f, avail.y - ImGui::GetTextLineHeight() - 2.0f)),
              IM_COL32(140, 140, 150, 255), "up: u   right: depth (near side)");
  dl->PopClipRect();
}

}  // namespace fish::editor
