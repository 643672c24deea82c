#pragma once
// The central canvas: gl::CanvasRenderer draws the photo, part masks and the current part's labels into its own
// framebuffer at the canvas size; ImGui::Image shows it; ImDrawList adds what changes every frame (the stroke being
// drawn, the brush outline, contours). Mouse: left paints the current tool, right paints background, middle or
// space+left pans, the wheel zooms around the cursor. A stroke is committed on release as one AddStroke command.
//
// Textures are re-uploaded only when the Document's revision counters say their inputs changed.
#include <cstdint>
#include <optional>
#include <vector>

#include <glm/vec2.hpp>

#include "editor/panel.h"
#include "geom/strokes.h"
#include "gl/canvas_renderer.h"

struct ImDrawList;

namespace fish::editor {

class Document;
class EditorApp;

class CanvasPanel final : public Panel {
 public:
  void requestFit() { m_fitPending = true; }

  glm::vec2 screenMin() const { return m_min; }
  glm::vec2 screenSize() const { return m_size; }
  const gl::CanvasView& view() const { return m_view; }
  glm::vec2 photoToScreen(glm::vec2 photo) const;
  glm::vec2 screenToPhoto(glm::vec2 screen) const;
  // Photo pixel under the mouse in the last frame, when the mouse was over the photo.
  std::optional<glm::ivec2> hoveredPixel() const { return m_hoverPixel; }
  bool strokeInProgress() const { return m_drag == Drag::Paint; }
  const Stroke& strokeInProgressData() const { return m_stroke; }

  // How often each texture was uploaded (tests check that idle frames upload nothing).
  struct UploadCounts {
    int photo = 0;
    int partMap = 0;
    int labels = 0;
  };
  const UploadCounts& uploads() const { return m_uploads; }

 protected:
  const char* windowName() const override { return "##canvas"; }
  glm::vec2 padding() const override { return {0.0f, 0.0f}; }
  bool scrollable() const override { return false; }  // the wheel zooms
  void drawContent(EditorApp& app) override;

 private:
  enum class Drag { None, Paint, Pan };
  void syncTextures(const Document& doc, gl::CanvasRenderer& renderer);
  void handleInput(EditorApp& app, bool hovered, bool activated);
  void drawOverlays(const EditorApp& app, bool hovered);
  void drawModelSplines(const Document& doc, ImDrawList& dl) const;

  glm::vec2 m_min{0.0f};
  glm::vec2 m_size{0.0f};
  gl::CanvasView m_view;
  bool m_fitPending = true;

  Drag m_drag = Drag::None;
  int m_dragButton = 0;
  Stroke m_stroke;  // the stroke being drawn (photo pixels)
  std::optional<glm::ivec2> m_hoverPixel;

  // Revisions last uploaded to the renderer; nullopt forces an upload.
  std::optional<std::uint64_t> m_photoRev;
  std::optional<std::uint64_t> m_masksRev;
  std::optional<std::uint64_t> m_labelsRev;
  int m_labelsPart = -1;
  std::vector<std::uint8_t> m_owners;  // scratch buffer for the part map
  UploadCounts m_uploads;

  // What the last render drew; the canvas re-renders only when this changes.
  struct RenderKey {
    glm::ivec2 size{0};
    glm::vec2 offset{0.0f};
    float zoom = 0.0f;
    bool masks = false, strokes = false;
    float maskOpacity = 0.0f;
    int photoUploads = 0, partMapUploads = 0, labelUploads = 0;
    bool operator==(const RenderKey&) const = default;
  };
  std::optional<RenderKey> m_renderedKey;
  unsigned m_texture = 0;
};

}  // namespace fish::editor
