#include "editor/panel.h"

#include <cstdint>

#include <imgui.h>

#include "gl/gl.h"

namespace fish::editor {

namespace {

// Runs in the opengl3 backend between draw commands; the ResetRenderState command after the image restores the
// backend's state (blending on) for what follows.
void disableBlending(const ImDrawList*, const ImDrawCmd*) { glDisable(GL_BLEND); }

}  // namespace

void Panel::opaqueImage(unsigned texture, glm::vec2 size) {
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddCallback(&disableBlending, nullptr);
  ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::uintptr_t>(texture)), ImVec2(size.x, size.y));
  dl->AddCallback(ImDrawCallback_ResetRenderState, nullptr);
}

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
  flags |= ImGuiWindowFlags_NoBackground;
  const bool visible = ImGui::Begin(windowName(), nullptr, flags);
  ImGui::PopStyleVar(2);
  if (visible) drawContent(app);
  ImGui::End();
}

}  // namespace fish::editor
