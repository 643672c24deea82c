#pragma once
// The small panels of the editor shell. Each draws from the Document (through EditorApp) once per frame and turns
// clicks into EditorApp actions or Document commands; none holds document state of its own, only transient
// widget state (a slider value while it is being dragged).
#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

#include "editor/panel.h"

namespace fish::editor {

class EditorApp;

// Main menu bar: File, Edit, View. Returns its height in pixels.
class MainMenu {
 public:
  float draw(EditorApp& app);
};

// Left-hand tool panel of the segmentation stage.
class ToolPanel final : public Panel {
 public:
  // Screen rectangle (min x, min y, max x, max y) of the iterations slider in the last frame (tests drag it).
  glm::vec4 iterationsSliderRect() const { return m_iterationsRect; }

 protected:
  const char* windowName() const override { return "##tools"; }
  void drawContent(EditorApp& app) override;

 private:
  void drawParts(EditorApp& app);
  void drawBrush(EditorApp& app);
  void drawSegmentation(EditorApp& app);
  void drawOverlay(EditorApp& app);
  // GrabCut iterations while the slider is held: the command is pushed only when the drag ends
  // (ImGui::IsItemDeactivatedAfterEdit), so one drag is one undo step.
  int m_iterationsEdit = 0;
  bool m_iterationsEditing = false;
  glm::vec4 m_iterationsRect{0.0f};
};

// Bottom status bar: cursor pixel, zoom, job state, last message.
class StatusBar final : public Panel {
 public:
  static float height();

 protected:
  const char* windowName() const override { return "##status"; }
  glm::vec2 padding() const override { return {8.0f, 2.0f}; }
  bool scrollable() const override { return false; }
  void drawContent(EditorApp& app) override;
};

}  // namespace fish::editor
