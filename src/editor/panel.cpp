#include "editor/panel.h"

#include <imgui.h>

namespace fish::editor {

void Panel::draw(EditorApp& app, glm::vec2 pos, glm::vec2 size) {
  ImGui::SetNextWindowPos(ImVec2(pos.x, pos.y));
  ImGui::SetNextWindowSize(ImVec2(size.x, size.y));
  const glm::vec2 pad = padding();
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(pad.x, pad.y));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowBorderSize, 0.0f);
  ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings |
                           ImGuiWindowFlags_NoBringToFrontOnFocus;
  // NoDecoration includes NoScrollbar; a scrollable panel gets its scrollbar back.
  if (scrollable())
    flags &= ~ImGuiWindowFlags_NoScrollbar;
  else
    flags |= ImGuiWindowFlags_NoScrollWithMouse;
  const bool visible = ImGui::Begin(windowName(), nullptr, flags);
  ImGui::PopStyleVar(2);
  if (visible) drawContent(app);
  ImGui::End();
}

}  // namespace fish::editor
