#include "editor/panels.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include <imgui.h>

#include "editor/editor_app.h"

namespace fish::editor {

namespace {

ImVec4 partColorVec(Part p, float alpha = 1.0f) {
  const auto c = partColor(p);
  return ImVec4(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, alpha);
}

std::string withLabel(const char* verb, const std::string& label) {
  return label.empty() ? std::string(verb) : std::string(verb) + " " + label;
}

}  // namespace

// --- MainMenu

float MainMenu::draw(EditorApp& app) {
  Document& doc = app.document();
  const bool busy = app.busy();
  float height = 0.0f;
  if (!ImGui::BeginMainMenuBar()) return height;
  height = ImGui::GetWindowSize().y;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open photo...", "Ctrl+O", false, !busy)) app.showPathDialog(PathDialog::Purpose::OpenPhoto);
    if (ImGui::MenuItem("Open project...", "Ctrl+Shift+O", false, !busy))
      app.showPathDialog(PathDialog::Purpose::OpenProject);
    if (ImGui::MenuItem("Open model...", nullptr, false, !busy)) app.showPathDialog(PathDialog::Purpose::OpenModel);
    ImGui::Separator();
    if (ImGui::MenuItem("Save", "Ctrl+S", false, doc.hasPhoto())) app.save();
    if (ImGui::MenuItem("Save As...", "Ctrl+Shift+S", false, doc.hasPhoto()))
      app.showPathDialog(PathDialog::Purpose::SaveProject);
    if (ImGui::MenuItem("Save model...", "Ctrl+M", false, doc.hasModel())) app.saveModelAs();
    ImGui::Separator();
    const std::string part(partName(doc.settings.currentPart));
    if (ImGui::MenuItem(("Import scribble for " + part + "...").c_str(), "Ctrl+I", false, doc.hasPhoto() && !busy))
      app.showPathDialog(PathDialog::Purpose::ImportScribble);
    if (ImGui::MenuItem(("Export scribble of " + part + "...").c_str(), "Ctrl+E", false, doc.hasPhoto()))
      app.showPathDialog(PathDialog::Purpose::ExportScribble);
    ImGui::Separator();
    if (ImGui::MenuItem("Quit", "Ctrl+Q")) app.requestQuit();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("Edit")) {
    if (ImGui::MenuItem(withLabel("Undo", doc.undoLabel()).c_str(), "Ctrl+Z", false, doc.canUndo() && !busy))
      app.undo();
    if (ImGui::MenuItem(withLabel("Redo", doc.redoLabel()).c_str(), "Ctrl+Y", false, doc.canRedo() && !busy))
      app.redo();
    ImGui::Separator();
    if (ImGui::MenuItem("Clear part marks", nullptr, false, doc.hasPhoto() && !busy)) app.clearCurrentPart();
    if (ImGui::MenuItem("Build 3D model", "Ctrl+B", false, doc.project().part(Part::Body).segmented() && !busy))
      app.buildModel();
    ImGui::EndMenu();
  }
  if (ImGui::BeginMenu("View")) {
    if (ImGui::MenuItem("Fit to window", "F", false, doc.hasPhoto())) app.fitToWindow();
    ImGui::Separator();
    ImGui::MenuItem("Part masks", nullptr, &doc.settings.showMasks);
    ImGui::MenuItem("Strokes", nullptr, &doc.settings.showStrokes);
    ImGui::MenuItem("Contours", nullptr, &doc.settings.showContours);
    ImGui::MenuItem("Model splines", nullptr, &doc.settings.showSplines);
    ImGui::Separator();
    if (ImGui::MenuItem("Blend stage (database, blend, fit)", nullptr, app.stage() == Stage::Blend))
      app.setStage(Stage::Blend);
    ImGui::EndMenu();
  }
  // The stages, as two items directly in the bar.
  ImGui::Separator();
  if (ImGui::MenuItem("Segmentation", nullptr, app.stage() == Stage::Segmentation)) app.setStage(Stage::Segmentation);
  if (ImGui::MenuItem("Model", nullptr, app.stage() == Stage::Model)) app.setStage(Stage::Model);
  if (ImGui::MenuItem("Blend", nullptr, app.stage() == Stage::Blend)) app.setStage(Stage::Blend);
  ImGui::EndMainMenuBar();
  return height;
}

// --- ToolPanel

void ToolPanel::drawContent(EditorApp& app) {
  ImGui::TextUnformatted("Segmentation");
  ImGui::Separator();
  drawParts(app);
  ImGui::Spacing();
  drawBrush(app);
  ImGui::Spacing();
  drawSegmentation(app);
  ImGui::Spacing();
  drawOverlay(app);
}

void ToolPanel::drawParts(EditorApp& app) {
  Document& doc = app.document();
  ImGui::TextDisabled("Part (1-7)");
  if (ImGui::BeginTable("##parts", 4, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg)) {
    ImGui::TableSetupColumn("part", ImGuiTableColumnFlags_WidthStretch);
    ImGui::TableSetupColumn("marks", ImGuiTableColumnFlags_WidthFixed, 52.0f);
    ImGui::TableSetupColumn("area px", ImGuiTableColumnFlags_WidthFixed, 56.0f);
    ImGui::TableSetupColumn("contour", ImGuiTableColumnFlags_WidthFixed, 56.0f);
    ImGui::TableHeadersRow();
    for (Part p : kAllParts) {
      const PartState& s = doc.project().part(p);
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::PushID(partIndex(p));
      ImGui::ColorButton("##color", partColorVec(p), ImGuiColorEditFlags_NoTooltip | ImGuiColorEditFlags_NoDragDrop,
                         ImVec2(ImGui::GetTextLineHeight(), ImGui::GetTextLineHeight()));
      ImGui::SameLine();
      const std::string name(partName(p));
      if (ImGui::Selectable(name.c_str(), doc.settings.currentPart == p, ImGuiSelectableFlags_SpanAllColumns))
        doc.settings.currentPart = p;
      ImGui::PopID();
      ImGui::TableNextColumn();
      if (!s.baseLabels.empty())
        ImGui::Text("img+%zu", s.strokes.size());
      else
        ImGui::Text("%zu", s.strokes.size());
      ImGui::TableNextColumn();
      if (s.segmented())
        ImGui::Text("%zu", s.mask.area());
      else
        ImGui::TextDisabled("-");
      ImGui::TableNextColumn();
      if (s.segmented())
        ImGui::Text("%zu", s.contour.size());
      else
        ImGui::TextDisabled("-");
    }
    ImGui::EndTable();
  }
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextDisabled("marks: strokes (img+ = over an imported scribble); contour: points");
  ImGui::PopTextWrapPos();
}

void ToolPanel::drawBrush(EditorApp& app) {
  Document& doc = app.document();
  ImGui::Separator();
  ImGui::TextDisabled("Brush (left: tool, right: background)");
  int tool = static_cast<int>(doc.settings.tool);
  ImGui::RadioButton("Foreground", &tool, static_cast<int>(Tool::Foreground));
  ImGui::SameLine();
  ImGui::RadioButton("Background", &tool, static_cast<int>(Tool::Background));
  ImGui::SameLine();
  ImGui::RadioButton("Eraser", &tool, static_cast<int>(Tool::Eraser));
  doc.settings.tool = static_cast<Tool>(tool);
  ImGui::SetNextItemWidth(-70.0f);
  ImGui::SliderFloat("Radius", &doc.settings.brushRadius, kMinBrushRadius, kMaxBrushRadius, "%.1f px",
                     ImGuiSliderFlags_Logarithmic | ImGuiSliderFlags_AlwaysClamp);
  ImGui::BeginDisabled(!doc.hasPhoto() || app.busy() || !doc.project().part(doc.settings.currentPart).hasMarks());
  if (ImGui::Button("Clear part marks")) app.clearCurrentPart();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!doc.hasPhoto() || app.busy());
  if (ImGui::Button("Import...")) app.showPathDialog(PathDialog::Purpose::ImportScribble);
  ImGui::SameLine();
  if (ImGui::Button("Export...")) app.showPathDialog(PathDialog::Purpose::ExportScribble);
  ImGui::EndDisabled();
}

void ToolPanel::drawSegmentation(EditorApp& app) {
  Document& doc = app.document();
  ImGui::Separator();
  ImGui::TextDisabled("GrabCut");
  const bool busy = app.busy();
  ImGui::BeginDisabled(busy);
  int iterations = m_iterationsEditing ? m_iterationsEdit : doc.project().segmentation.iterations;
  ImGui::SetNextItemWidth(-70.0f);
  if (ImGui::SliderInt("Iterations", &iterations, 1, 100, "%d", ImGuiSliderFlags_AlwaysClamp)) {
    m_iterationsEdit = iterations;
    m_iterationsEditing = true;
  }
  m_iterationsRect = {ImGui::GetItemRectMin().x, ImGui::GetItemRectMin().y, ImGui::GetItemRectMax().x,
                      ImGui::GetItemRectMax().y};
  if (ImGui::IsItemDeactivatedAfterEdit()) {
    doc.setIterations(m_iterationsEdit);  // one command for the whole drag
    m_iterationsEditing = false;
  } else if (!ImGui::IsItemActive()) {
    m_iterationsEditing = false;
  }
  ImGui::EndDisabled();

  const PartState& cur = doc.project().part(doc.settings.currentPart);
  ImGui::BeginDisabled(busy || !doc.hasPhoto() || !cur.hasMarks());
  if (ImGui::Button("Segment part")) app.segmentCurrentPart();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(busy || !doc.hasPhoto() || partsWithMarks(doc.project()).empty());
  if (ImGui::Button("Segment all")) app.segmentAll();
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(busy || !cur.segmented());
  if (ImGui::Button("Clear mask")) app.clearCurrentMask();
  ImGui::EndDisabled();
  if (busy) {
    const SegmentationJob& job = app.job();
    if (ImGui::Button("Cancel")) app.cancelSegmentation();
    ImGui::SameLine();
    char overlay[96];
    std::snprintf(overlay, sizeof overlay, "%s %s (%d/%d)", job.cancelRequested() ? "Cancelling" : "Segmenting",
                  std::string(partName(job.currentPart())).c_str(), job.currentIndex() + 1, job.partCount());
    ImGui::ProgressBar(job.progress(), ImVec2(-1.0f, 0.0f), overlay);
  } else {
    ImGui::TextDisabled("Ctrl+Enter: segment part");
  }
  ImGui::BeginDisabled(busy || !doc.project().part(Part::Body).segmented());
  if (ImGui::Button(doc.hasModel() ? "Rebuild 3D model" : "Build 3D model")) app.buildModel();
  ImGui::EndDisabled();
}

void ToolPanel::drawOverlay(EditorApp& app) {
  Document& doc = app.document();
  ImGui::Separator();
  ImGui::TextDisabled("Overlay");
  ImGui::SetNextItemWidth(-70.0f);
  ImGui::SliderFloat("Opacity", &doc.settings.overlayOpacity, 0.0f, 1.0f, "%.2f", ImGuiSliderFlags_AlwaysClamp);
  ImGui::Checkbox("Masks", &doc.settings.showMasks);
  ImGui::SameLine();
  ImGui::Checkbox("Strokes", &doc.settings.showStrokes);
  ImGui::SameLine();
  ImGui::Checkbox("Contours", &doc.settings.showContours);
  ImGui::SameLine();
  ImGui::Checkbox("Splines", &doc.settings.showSplines);
  ImGui::BeginDisabled(!doc.hasPhoto());
  if (ImGui::Button("Fit to window")) app.fitToWindow();
  ImGui::EndDisabled();
  ImGui::Spacing();
  ImGui::Separator();
  ImGui::PushTextWrapPos(0.0f);
  ImGui::TextDisabled(
      "Left drag: paint with the tool; right drag: background. Middle or Space+drag: pan; wheel: zoom; F: fit. "
      "Ctrl+Z / Ctrl+Y: undo / redo.");
  ImGui::PopTextWrapPos();
}

// --- StatusBar

float StatusBar::height() { return ImGui::GetFrameHeight() + 2.0f * ImGui::GetStyle().WindowPadding.y - 4.0f; }

void StatusBar::drawContent(EditorApp& app) {
  const Document& doc = app.document();
  if (const auto px = app.canvas().hoveredPixel()) {
    const std::uint8_t* c = doc.project().photo.at(px->x, px->y);
    ImGui::Text("x %4d  y %4d  rgb %3d %3d %3d", px->x, px->y, c[0], c[1], c[2]);
  } else {
    ImGui::TextDisabled("x    -  y    -");
  }
  ImGui::SameLine(260.0f);
  ImGui::Text("zoom %.0f%%", app.view().zoom * 100.0f);
  ImGui::SameLine(360.0f);
  if (app.busy()) {
    ImGui::Text("%s... %.0f%%", app.job().label().c_str(), app.job().progress() * 100.0f);
    ImGui::SameLine();
  }
  if (!app.message().empty()) {
    if (app.messageIsError())
      ImGui::TextColored(ImVec4(1.0f, 0.42f, 0.38f, 1.0f), "%s", app.message().c_str());
    else
      ImGui::TextUnformatted(app.message().c_str());
  }
}

}  // namespace fish::editor
