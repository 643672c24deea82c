#pragma once
// The model stage of the editor: the tool panel (build, parameters, fit errors, display, fins), the 3D viewport
// (gl::ModelRenderer into its own gl::RenderTarget, shown with ImGui::Image) and the 2D cross-section panel whose
// control points are dragged with the mouse.
//
// The drag path: while a control point (or a fin slider) is held, the editor works on ModelView::preview, a copy
// of the Document's model taken at the press; each mouse motion edits the preview (fish::moveSectionControlPoint),
// re-lofts only the body (fish::BodyLoft keeps the mesh topology) and overwrites the renderer's body buffers in
// place, before the viewport renders in the same frame. The release pushes one command with the preview's sections
// (Document::commitSectionEdit), so the whole drag is one undo step and the Document never sees the in-between
// states.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec4.hpp>

#include "editor/panel.h"
#include "geom/fish_model.h"
#include "geom/model_builder.h"
#include "gl/camera.h"
#include "gl/render_target.h"

namespace fish::gl {
class ModelRenderer;
}

namespace fish::editor {

class Document;
class EditorApp;

// What the viewport shows, between Document revisions: the drag preview and what was uploaded to the renderer.
struct ModelView {
  // SectionDrag, FinSlider: a drag in the model stage (undo waits for its end). Blend: the blend stage's live result
  // of the weight sliders, not yet applied (a whole new model, uploaded with setModel; undo simply drops it).
  enum class Owner : std::uint8_t { None, SectionDrag, FinSlider, Blend };
  std::optional<FishModel> preview;  // the model being dragged (nullopt: the Document's model is shown)
  Owner owner = Owner::None;
  bool bodyDirty = false;            // preview body changed since the last upload
  bool finsDirty = false;            // preview fins changed since the last upload
  bool modelDirty = false;           // the whole preview changed (Owner::Blend) since the last upload
  BodyLoft loft;                     // incremental loft for the drag path
  std::optional<std::uint64_t> uploadedRevision;  // Document::modelRevision() last given to setModel
  std::uint64_t uploads = 0;         // grows with every upload to the renderer (the viewport re-renders then)

  const FishModel* shown(const Document& doc) const;  // preview, else the Document's model, else nullptr
  // Starts a preview as a copy of the Document's model (no-op when one is running). False without a model.
  bool begin(const Document& doc, Owner by);
  void end();  // drops the preview; the Document's model is uploaded again
  // Shows `model` instead of the Document's (Owner::Blend); replaces a blend preview, ends a drag preview.
  void showBlend(FishModel model);
  // A drag preview is running (the Document must not change under it); a blend preview does not count.
  bool dragging() const { return preview.has_value() && owner != Owner::Blend; }
  // Brings the renderer up to date: preview body/fins in place while previewing, else setModel on a revision change.
  void sync(const Document& doc, gl::ModelRenderer& renderer);
};

// Left-hand panel of the model stage.
class ModelPanel final : public Panel {
 public:
  // Screen rectangle (min x, min y, max x, max y) of a widget in the last frame, by name: the parameter sliders by
  // label ("Sections K", "Depth scale", ...), the fin headers by part name ("caudal") and a fin's sliders as
  // "caudal/Along" etc. (tests drive them with the mouse). nullopt when it was not drawn.
  std::optional<glm::vec4> itemRect(const std::string& name) const;

 protected:
  const char* windowName() const override { return "##model_tools"; }
  void drawContent(EditorApp& app) override;

 private:
  void drawBuild(EditorApp& app);
  void drawParams(EditorApp& app);
  void drawDisplay(EditorApp& app);
  void drawSectionTools(EditorApp& app);
  void drawFins(EditorApp& app);
  // A slider over a document value (doubles; ints are rounded): shows the held value while dragging and returns
  // true once, when the drag ends with a change (ImGui::IsItemDeactivatedAfterEdit), with the value in `out`.
  bool heldSlider(const char* label, double current, double lo, double hi, const char* format, double& out,
                  bool isInt = false);
  void recordItem(const std::string& name);
  unsigned m_heldId = 0;  // ImGuiID of the slider being dragged, 0 when none
  double m_held = 0.0;
  std::string m_rectPrefix;  // "caudal/" while drawing that fin's sliders
  std::vector<std::pair<std::string, glm::vec4>> m_rects;
};

// The 3D viewport: orbit (left drag), pan (middle drag), zoom (wheel); a left click without a drag on the body picks
// the nearest section (fish::sectionAt of the point where the ray meets the photo plane z = 0). Renders only when the
// view, the style, the size or the uploaded meshes changed, at half resolution while a drag changes the picture
// every frame.
class ViewportPanel final : public Panel {
 public:
  void requestPreset(gl::ViewPreset p) { m_pendingPreset = p; }
  glm::vec2 screenMin() const { return m_min; }
  glm::vec2 screenSize() const { return m_size; }
  const gl::ViewParams& viewParams() const { return m_view; }
  // The target shown in the last frame: full resolution, or the reduced one during an interaction.
  const gl::RenderTarget& target() const { return m_shownFast ? m_fastTarget : m_target; }
  int renderCount() const { return m_renders; }

 protected:
  const char* windowName() const override { return "##viewport"; }
  glm::vec2 padding() const override { return {0.0f, 0.0f}; }
  bool scrollable() const override { return false; }
  void drawContent(EditorApp& app) override;

 private:
  struct RenderKey {
    glm::ivec2 size{0};
    gl::ViewParams view;
    bool textured = false, wireframe = false, curves = false;
    int highlight = -1;
    std::uint64_t uploads = 0;
    bool operator==(const RenderKey&) const = default;
  };
  void handleInput(EditorApp& app, bool hovered, bool activated);
  void pickSection(EditorApp& app, glm::vec2 mouse);
  glm::ivec2 fullResolution() const;  // render target size for the panel, pixels

  glm::vec2 m_min{0.0f}, m_size{0.0f};
  gl::RenderTarget m_target;      // full resolution
  gl::RenderTarget m_fastTarget;  // reduced resolution, while interacting
  bool m_shownFast = false;
  gl::ViewParams m_view = gl::ViewParams::fromOrbit({});
  std::optional<gl::ViewPreset> m_pendingPreset = gl::ViewPreset::Side;
  std::optional<RenderKey> m_rendered;
  int m_renders = 0;
  enum class Drag { None, Orbit, Pan } m_drag = Drag::None;
  int m_dragButton = 0;
  glm::vec2 m_pressPos{0.0f};
  bool m_dragMoved = false;
};

// The 2D panel of the current cross-section: its spline (sampled) and control points in section-local (u up,
// v = depth to the right, scaled by the global depth scale), drawn with ImDrawList; left-drag a control point.
class SectionPanel final : public Panel {
 public:
  // Screen position of control point j of the current section in the last frame (tests press on it); (-1, -1)
  // when not drawn.
  glm::vec2 controlPointScreen(int j) const;
  bool dragging() const { return m_dragPoint >= 0; }
  float pixelsPerUnit() const { return m_scale; }

 protected:
  const char* windowName() const override { return "##section"; }
  bool scrollable() const override { return false; }
  void drawContent(EditorApp& app) override;

 private:
  glm::vec2 toScreen(glm::dvec2 uv) const;
  glm::dvec2 toSection(glm::vec2 screen) const;
  glm::vec2 m_center{0.0f};
  float m_scale = 1.0f;       // screen px per section unit
  double m_depthScale = 1.0;  // v is drawn times this (world depth)
  std::vector<glm::vec2> m_points;
  int m_dragPoint = -1;
  int m_dragSection = -1;
  glm::dvec2 m_grabOffset{0.0};
};

}  // namespace fish::editor
