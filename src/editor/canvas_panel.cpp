#include "editor/canvas_panel.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <imgui.h>

#include "editor/document.h"
#include "editor/editor_app.h"
#include "editor/view_math.h"
#include "geom/section_edit.h"

namespace fish::editor {

namespace {

constexpr float kWheelZoomStep = 1.15f;  // zoom factor per wheel notch

ImVec2 toIm(glm::vec2 v) { return ImVec2(v.x, v.y); }
glm::vec2 toGlm(ImVec2 v) { return glm::vec2(v.x, v.y); }

ImU32 previewColor(StrokeKind k) {
  switch (k) {
    case StrokeKind::Foreground: return IM_COL32(255, 30, 30, 170);
    case StrokeKind::Background: return IM_COL32(30, 60, 255, 170);
    case StrokeKind::Erase: return IM_COL32(235, 235, 235, 120);
  }
  return IM_COL32_WHITE;
}

StrokeKind kindOf(Tool t) {
  switch (t) {
    case Tool::Foreground: return StrokeKind::Foreground;
    case Tool::Background: return StrokeKind::Background;
    case Tool::Eraser: return StrokeKind::Erase;
  }
  return StrokeKind::Foreground;
}

}  // namespace

glm::vec2 CanvasPanel::photoToScreen(glm::vec2 photo) const { return m_min + photoToCanvas(m_view, photo); }
glm::vec2 CanvasPanel::screenToPhoto(glm::vec2 screen) const { return canvasToPhoto(m_view, screen - m_min); }

void CanvasPanel::syncTextures(const Document& doc, gl::CanvasRenderer& renderer) {
  const Project& project = doc.project();
  if (m_photoRev != doc.photoRevision()) {
    renderer.setPhoto(project.photo);  // also clears the part map and labels on the GPU
    ++m_uploads.photo;
    m_photoRev = doc.photoRevision();
    m_masksRev.reset();
    m_labelsRev.reset();
    m_fitPending = true;
  }
  if (!doc.hasPhoto()) return;

  if (m_masksRev != doc.masksRevision()) {
    const std::size_t n = static_cast<std::size_t>(project.photo.width) * project.photo.height;
    m_owners.assign(n, 0);
    for (Part p : kAllParts) {
      const Mask& m = project.part(p).mask;
      if (m.data.size() != n) continue;
      const auto owner = static_cast<std::uint8_t>(1 + partIndex(p));
      for (std::size_t i = 0; i < n; ++i)
        if (m.data[i] && !m_owners[i]) m_owners[i] = owner;
    }
    renderer.setPartMap(m_owners);
    ++m_uploads.partMap;
    m_masksRev = doc.masksRevision();
  }

  const Part cur = doc.settings.currentPart;
  if (m_labelsPart != partIndex(cur) || m_labelsRev != doc.labelsRevision(cur)) {
    renderer.setLabels(project.labels(cur));
    ++m_uploads.labels;
    m_labelsPart = partIndex(cur);
    m_labelsRev = doc.labelsRevision(cur);
  }
}

void CanvasPanel::drawContent(EditorApp& app) {
  const Document& doc = app.document();
  gl::CanvasRenderer& renderer = app.renderer();
  m_min = toGlm(ImGui::GetCursorScreenPos());
  m_size = glm::max(toGlm(ImGui::GetContentRegionAvail()), glm::vec2(0.0f));
  if (m_size.x < 1.0f || m_size.y < 1.0f) return;

  unsigned texture = 0;
  try {
    syncTextures(doc, renderer);
    if (m_fitPending && doc.hasPhoto()) {
      m_view = fitView({doc.project().photo.width, doc.project().photo.height}, m_size);
      m_fitPending = false;
    }
    // Render at framebuffer resolution (HiDPI: the framebuffer scale is > 1); the view scales with it.
    const glm::vec2 scale = toGlm(ImGui::GetIO().DisplayFramebufferScale);
    const glm::ivec2 px = glm::max(glm::ivec2(glm::round(m_size * scale)), glm::ivec2(1));
    const gl::CanvasView scaled{m_view.offset * scale.x, m_view.zoom * scale.x};
    gl::CanvasStyle style;
    // The model stage shows the plain photo under the splines: masks and marks belong to segmentation.
    const bool segmenting = doc.settings.stage == Stage::Segmentation;
    style.showMasks = doc.settings.showMasks && segmenting;
    style.showStrokes = doc.settings.showStrokes && segmenting;
    style.maskOpacity = doc.settings.overlayOpacity;
    // Render only when something the picture depends on changed (llvmpipe spends milliseconds on a full-canvas
    // pass); otherwise the renderer's target still holds the last picture.
    const RenderKey key{px,
                        scaled.offset,
                        scaled.zoom,
                        style.showMasks,
                        style.showStrokes,
                        style.maskOpacity,
                        m_uploads.photo,
                        m_uploads.partMap,
                        m_uploads.labels};
    if (m_renderedKey != key || m_texture == 0) {
      m_texture = renderer.render(px, scaled, style);
      m_renderedKey = key;
    }
    texture = m_texture;
  } catch (const std::exception& e) {
    // A GL failure (e.g. a photo larger than the driver's texture limit) is shown, not fatal; it is retried next
    // frame since the upload counters did not advance.
    if (app.message() != e.what()) app.setMessage(e.what(), true);
  }
  {
    // The renderer stores the canvas top row first (texture row 0 = top), so the default UVs show it upright.
    if (texture != 0) opaqueImage(texture, m_size);
    // An invisible button over the image takes the mouse, so a drag on the canvas is not also a drag of some
    // other widget and keeps going when it leaves the canvas.
    ImGui::SetCursorScreenPos(toIm(m_min));
    ImGui::InvisibleButton("##canvas_input", toIm(m_size),
                           ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonRight |
                               ImGuiButtonFlags_MouseButtonMiddle);
    const bool hovered = ImGui::IsItemHovered();
    const bool activated = ImGui::IsItemActivated();
    handleInput(app, hovered, activated);
    drawOverlays(app, hovered);
  }
}

void CanvasPanel::handleInput(EditorApp& app, bool hovered, bool activated) {
  Document& doc = app.document();
  const ImGuiIO& io = ImGui::GetIO();
  const glm::vec2 mouse = toGlm(io.MousePos);
  const bool mouseValid = ImGui::IsMousePosValid();

  m_hoverPixel.reset();
  if (hovered && mouseValid && doc.hasPhoto()) {
    const glm::vec2 p = glm::floor(screenToPhoto(mouse));
    if (p.x >= 0 && p.y >= 0 && p.x < doc.project().photo.width && p.y < doc.project().photo.height)
      m_hoverPixel = glm::ivec2(p);
  }

  // Wheel: zoom around the cursor.
  if (hovered && io.MouseWheel != 0.0f && mouseValid)
    m_view = zoomAround(m_view, mouse - m_min, std::pow(kWheelZoomStep, io.MouseWheel));

  if (activated && m_drag == Drag::None) {
    const bool space = ImGui::IsKeyDown(ImGui::GetKeyIndex(ImGuiKey_Space));
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Middle) || (space && ImGui::IsMouseClicked(ImGuiMouseButton_Left))) {
      m_drag = Drag::Pan;
      m_dragButton = ImGui::IsMouseClicked(ImGuiMouseButton_Middle) ? ImGuiMouseButton_Middle : ImGuiMouseButton_Left;
    } else if (doc.settings.stage == Stage::Model) {
      // The model stage's photo is for looking and picking: a left click selects the section under the cursor.
      if (ImGui::IsMouseClicked(ImGuiMouseButton_Left) && doc.hasModel() && mouseValid) {
        const glm::vec2 p = screenToPhoto(mouse) - 0.5f;  // model photo frame: pixel centres at integers
        const FishModel& m = *doc.model();
        const double s = m.axis.param(glm::dvec2(p));
        if (s >= 0.0 && s <= 1.0) doc.settings.currentSection = std::max(0, sectionAt(m, glm::dvec2(p)));
      }
    } else if (doc.hasPhoto() && !app.busy() &&
               (ImGui::IsMouseClicked(ImGuiMouseButton_Left) || ImGui::IsMouseClicked(ImGuiMouseButton_Right))) {
      m_drag = Drag::Paint;
      m_dragButton = ImGui::IsMouseClicked(ImGuiMouseButton_Left) ? ImGuiMouseButton_Left : ImGuiMouseButton_Right;
      m_stroke = Stroke{};
      m_stroke.kind = m_dragButton == ImGuiMouseButton_Left ? kindOf(doc.settings.tool) : StrokeKind::Background;
      m_stroke.radius = std::clamp(doc.settings.brushRadius, kMinBrushRadius, kMaxBrushRadius);
      m_stroke.points.push_back(screenToPhoto(mouse));
    }
  }

  if (m_drag == Drag::Pan) {
    if (io.MouseDown[m_dragButton])
      m_view.offset += toGlm(io.MouseDelta);
    else
      m_drag = Drag::None;
  } else if (m_drag == Drag::Paint) {
    if (mouseValid) {
      // Points closer than half a photo pixel add nothing to the raster; skip them to keep strokes small.
      const glm::vec2 p = screenToPhoto(mouse);
      if (glm::distance(p, m_stroke.points.back()) >= 0.5f) m_stroke.points.push_back(p);
    }
    if (!io.MouseDown[m_dragButton]) {
      m_drag = Drag::None;
      doc.addStroke(doc.settings.currentPart, std::move(m_stroke));  // one undo step per stroke
      m_stroke = Stroke{};
    }
  }
}

void CanvasPanel::drawOverlays(const EditorApp& app, bool hovered) {
  const Document& doc = app.document();
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->PushClipRect(toIm(m_min), toIm(m_min + m_size), true);

  if (doc.settings.showContours) {
    std::vector<ImVec2> pts;
    for (Part p : kAllParts) {
      const Contour& c = doc.project().part(p).contour;
      if (c.empty()) continue;
      const auto rgb = partColor(p);
      const ImU32 col = IM_COL32(rgb[0], rgb[1], rgb[2], 255);
      pts.clear();
      pts.reserve(c.size());
      for (const glm::ivec2 q : c) pts.push_back(toIm(photoToScreen(glm::vec2(q) + 0.5f)));
      if (pts.size() == 1)
        dl->AddCircleFilled(pts[0], 2.0f, col);
      else
        dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), col, ImDrawFlags_Closed, 1.5f);
    }
  }

  if (doc.settings.showSplines && doc.hasModel()) drawModelSplines(doc, *dl);

  if (m_drag == Drag::Paint && !m_stroke.points.empty()) {
    const ImU32 col = previewColor(m_stroke.kind);
    const float r = std::max(1.0f, m_stroke.radius * m_view.zoom);
    std::vector<ImVec2> pts;
    pts.reserve(m_stroke.points.size());
    for (const glm::vec2 q : m_stroke.points) pts.push_back(toIm(photoToScreen(q)));
    if (pts.size() > 1) dl->AddPolyline(pts.data(), static_cast<int>(pts.size()), col, ImDrawFlags_None, 2.0f * r);
    dl->AddCircleFilled(pts.front(), r, col);
    dl->AddCircleFilled(pts.back(), r, col);
  }

  if ((hovered || m_drag == Drag::Paint) && m_drag != Drag::Pan && doc.hasPhoto() && ImGui::IsMousePosValid() &&
      doc.settings.stage == Stage::Segmentation) {
    const float r = std::max(1.0f, doc.settings.brushRadius * m_view.zoom);
    const ImVec2 c = ImGui::GetIO().MousePos;
    dl->AddCircle(c, r + 1.0f, IM_COL32(0, 0, 0, 160), 0, 1.0f);
    dl->AddCircle(c, r, IM_COL32(255, 255, 255, 200), 0, 1.0f);
  }
  dl->PopClipRect();
}

}  // namespace fish::editor

namespace fish::editor {

// The fitted outline splines (sampled) and their control points over the photo, in part colours; in the model
// stage also the current cross-section as a line across the body (its chord in the photo plane).
void CanvasPanel::drawModelSplines(const Document& doc, ImDrawList& dl) const {
  const FishModel& m = *doc.model();
  // The model's photo frame has pixel (i, j)'s centre at (i, j); the canvas's at (i + 0.5, j + 0.5).
  auto modelToScreen = [this](glm::dvec2 q) { return photoToScreen(glm::vec2(q) + 0.5f); };
  std::vector<ImVec2> pts;
  auto drawSpline = [&](const ClosedBSpline& c, ImU32 col) {
    if (c.size() < 3) return;
    pts.clear();
    for (const glm::dvec2& q : c.sample(std::max(64, 8 * c.size()))) pts.push_back(toIm(modelToScreen(q)));
    dl.AddPolyline(pts.data(), static_cast<int>(pts.size()), col, ImDrawFlags_Closed, 1.5f);
    for (const glm::dvec2& q : c.control) {
      const glm::vec2 p = modelToScreen(q);
      dl.AddRectFilled(toIm(p - glm::vec2(2.5f)), toIm(p + glm::vec2(2.5f)), col);
      dl.AddRect(toIm(p - glm::vec2(2.5f)), toIm(p + glm::vec2(2.5f)), IM_COL32(0, 0, 0, 200));
    }
  };
  const auto body = partColor(Part::Body);
  drawSpline(m.bodyOutline, IM_COL32(body[0], body[1], body[2], 255));
  for (const FinModel& f : m.fins) {
    const auto c = partColor(f.kind);
    drawSpline(f.outline, IM_COL32(c[0], c[1], c[2], 255));
  }
  if (doc.settings.stage == Stage::Model && !m.sections.empty()) {
    const int k = std::clamp(doc.settings.currentSection, 0, static_cast<int>(m.sections.size()) - 1);
    const BodySection& sec = m.sections[k];
    const glm::vec2 a = modelToScreen(sectionToPhoto(m, k, {sec.a, 0.0}));
    const glm::vec2 b = modelToScreen(sectionToPhoto(m, k, {-sec.a, 0.0}));
    dl.AddLine(toIm(a), toIm(b), IM_COL32(255, 60, 40, 255), 2.5f);
  }
}

}  // namespace fish::editor
