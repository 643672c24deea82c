#pragma once
// Draws the 3D fish (the lofted body and the flat fins, textured from the photo) into an offscreen RenderTarget:
// the editor's viewport shows target.color() with ImGui::Image, `fishmodel render` and the tests read it back.
// Needs a current GL 4.5 context for its whole life.
//
// Frames (geom/fish_model.h, gl/camera.h): meshes are in world units (photo pixels; x right, y up, z towards the
// side-view camera); texture coordinates have (0, 0) at the top-left of the photo-size texture. Rendered images are
// stored top row first: read-back row 0 (RenderTarget::readRgba(false), readSilhouette) is the picture's top row,
// and ImGui::Image(target.color().id(), size) with the default uv0 = (0, 0), uv1 = (1, 1) shows it upright.
//
// Uploads are incremental: each setter compares with what it uploaded last and skips unchanged data, so calling
// setModel() again after an edit re-uploads only what the edit changed, and updateBodyMesh() on a control-point drag
// overwrites the body's buffers in place (glNamedBufferSubData) while its vertex and index counts stay the same.
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "geom/fish_model.h"
#include "geom/image.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"
#include "geom/part.h"
#include "gl/camera.h"
#include "gl/render_target.h"

namespace fish::gl {

struct RenderStyle {
  // Binary coverage instead of shading: every colour channel 1.0 (255) where the model covers a pixel centre, 0
  // elsewhere; no antialiasing, no lighting, no overlays. Fins are alpha-tested against the nearest texel of their
  // texture (alpha < 0.5 = outside), so a side-view silhouette at photo size is the union of the body mesh and the
  // fin meshes cut by the fins' masks.
  bool silhouette = false;
  bool bodyOnly = false;         // leave the fins out
  bool textured = true;          // false: flat `albedo` instead of the photo textures
  bool wireframe = false;        // triangle edges over the shaded model (each edge once, hidden ones hidden)
  bool sectionCurves = false;    // each body cross-section's curve as a line loop (setSectionCurves)
  int highlightSection = -1;     // index of a section curve drawn in `highlightColor` (-1: none)
  // Lighting: Lambert diffuse + Blinn-Phong specular (Schlick's approximation of the power; the viewer at infinity
  // along the view direction) from one directional light, plus ambient; linear 0..1 values. lightDirection points
  // towards the light; in view space (x right, y up, z towards the viewer) when lightFollowsCamera, else in world
  // space. Fins are lit on the side the viewer sees (the back face with the normal flipped).
  glm::vec3 lightDirection{-0.35f, 0.5f, 1.0f};
  bool lightFollowsCamera = true;
  glm::vec3 lightColor{0.75f};
  glm::vec3 ambient{0.35f};
  float specular = 0.15f;
  float shininess = 32.0f;
  glm::vec3 albedo{0.8f, 0.8f, 0.8f};
  glm::vec4 background{0.16f, 0.16f, 0.18f, 1.0f};  // cleared colour (shaded mode; a silhouette clears to 0)
  glm::vec3 wireColor{0.05f, 0.05f, 0.05f};
  glm::vec3 sectionColor{1.0f, 0.85f, 0.1f};
  glm::vec3 highlightColor{1.0f, 0.2f, 0.2f};
};

class ModelRenderer {
 public:
  ModelRenderer();  // compiles the shaders (throws fish::Error(Software) with the driver's log on failure)
  ~ModelRenderer();
  ModelRenderer(const ModelRenderer&) = delete;
  ModelRenderer& operator=(const ModelRenderer&) = delete;

  // Everything of `model`: photo frame, fish::bodyMesh, fish::finMeshes, fish::eyeMeshes, the body and fin textures, the section
  // curves and the body axis (for presetView). Throws fish::Error(DataErr) for meshes that are inconsistent (see
  // setBodyMesh) and whatever geom throws.
  void setModel(const FishModel& model);

  // Lower level, for callers that build meshes themselves (the editor on a drag, tests).
  // Photo frame size (pixels) for ViewParams::Kind::PhotoFrame.
  void setPhotoFrame(glm::ivec2 size);
  // Body mesh; throws fish::Error(DataErr) unless normals and uvs have one entry per position, the index count is a
  // multiple of 3 and every index is in range. An empty mesh draws nothing.
  void setBodyMesh(const MeshData& mesh);
  // The same, for a mesh that changes every frame: overwrites the buffers in place when the vertex and index counts
  // are those of the current body mesh (indices only when they differ), else reallocates like setBodyMesh.
  void updateBodyMesh(const MeshData& mesh) { setBodyMesh(mesh); }
  // Fin meshes; each draws with the texture of its FinMesh::fin (setFinTexture). Checked like setBodyMesh.
  void setFinMeshes(std::span<const FinMesh> fins);
  // Eye meshes (fish::eyeMeshes): closed solids drawn like the body, with the body texture. Checked like setBodyMesh.
  void setEyeMeshes(std::span<const MeshData> eyes);
  // RGBA textures (4 channels; 3-channel RGB is taken as opaque), any size, usually the photo's. An empty image means
  // "no texture": the body then shades with `albedo`, a fin with `albedo` and no alpha test. Re-uploaded only when
  // the pixels differ from the last upload. Throws fish::Error(DataErr) for other channel counts or a size mismatch.
  void setBodyTexture(const Image& rgba);
  // Texture of fin `fin` (index into FishModel::fins, as FinMesh::fin); a twin uses its fin's texture.
  void setFinTexture(std::size_t fin, const Image& rgba);
  // Drops the textures of fins with index >= count (a model with fewer fins).
  void setFinTextureCount(std::size_t count);
  // Section curves as world-space closed polylines (one per section), e.g. sectionCurves(model).
  void setSectionCurves(const std::vector<std::vector<glm::vec3>>& curves);
  // Unit world vector from tail to snout, for presetView (default +x).
  void setSnoutDirection(const glm::vec3& dir) { m_snoutDirection = dir; }

  // Draws into `target` (its whole size; shaded mode needs its depth attachment): clears it, then the body, the fins
  // and the overlays. Throws fish::Error(Software) for an empty target, a shaded render into a target without a
  // depth attachment, or a view that cameraMatrices() refuses. Changes the texture binding of unit 0 only while
  // drawing; every other piece of state it touches (framebuffer, viewport, program, vertex array, capabilities,
  // depth/colour masks, polygon mode and offset, front face, clip control, line width, texture unit 0) is restored.
  void render(RenderTarget& target, const ViewParams& view, const RenderStyle& style);

  // A preset camera fitted to the current meshes for an output of `size` pixels (see gl::presetCamera).
  ViewParams presetView(ViewPreset preset, glm::ivec2 size, bool perspective) const;

  Bounds3 bounds(bool bodyOnly = false) const;  // of the uploaded meshes, world units
  glm::ivec2 photoFrame() const { return m_photoFrame; }
  std::size_t bodyVertexCount() const;
  std::size_t bodyTriangleCount() const;
  std::size_t finCount() const;
  // How many times texture pixels were sent to GL since construction (tests check that unchanged ones are not).
  std::size_t textureUploads() const;
  // How many times the body's buffers were reallocated (vs overwritten in place) since construction.
  std::size_t bodyReallocations() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
  glm::ivec2 m_photoFrame{0, 0};
  glm::vec3 m_snoutDirection{1.0f, 0.0f, 0.0f};
};

// World-space curve of every body cross-section of `model` (fish::sectionCurveWorld: `samplesPerSection` points
// each, the loop closed implicitly), as the body mesh is lofted.
std::vector<std::vector<glm::vec3>> sectionCurves(const FishModel& model, int samplesPerSection = 64);

// Unit world vector from the tail to the snout of `model` (photo y flipped).
glm::vec3 snoutDirection(const FishModel& model);

// Binary mask (255 where channel 0 >= 128) of a silhouette render, top row first, target size.
Mask readSilhouette(const RenderTarget& target);

}  // namespace fish::gl
