#pragma once
// Base of the editor's docked panels (ImHex's model: a panel overrides only drawContent()). draw() places the panel
// as a fixed, undecorated window over a rectangle the shell computed, so layout lives in one place (EditorApp) and
// each panel only draws from the Document.
#include <glm/vec2.hpp>

namespace fish::editor {

class EditorApp;

class Panel {
 public:
  virtual ~Panel() = default;
  // Draws the panel as a window covering [pos, pos + size) in ImGui screen coordinates. Panels have no background
  // quad: they tile the screen, and EditorApp::frame clears it to the style's window colour first (on llvmpipe the
  // blended full-screen pass of the backgrounds cost about a third of an idle frame).
  void draw(EditorApp& app, glm::vec2 pos, glm::vec2 size);

 protected:
  virtual const char* windowName() const = 0;  // unique ImGui window name ("##canvas")
  virtual glm::vec2 padding() const { return {8.0f, 8.0f}; }
  virtual bool scrollable() const { return true; }
  virtual void drawContent(EditorApp& app) = 0;
  // ImGui::Image of an opaque offscreen picture (the canvas, the 3D viewport), drawn with blending off: the
  // backend blends every draw, and on llvmpipe the read-modify-write of a panel-sized image is milliseconds a frame.
  // `texture` is a GL texture name; default UVs (its row 0 at the top).
  static void opaqueImage(unsigned texture, glm::vec2 size);
};

}  // namespace fish::editor
