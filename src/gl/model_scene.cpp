// FishModel -> ModelRenderer inputs (meshes, textures, section curves, body axis). Kept apart from
// model_renderer.cpp so the renderer itself links without geom's model builder (synthetic-mesh tests).
#include <cmath>

#include <glm/geometric.hpp>

#include "geom/model_builder.h"
#include "gl/model_renderer.h"

namespace fish::gl {

void ModelRenderer::setModel(const FishModel& model) {
  setPhotoFrame({model.photoWidth, model.photoHeight});
  setBodyMesh(bodyMesh(model));
  const std::vector<FinMesh> fins = finMeshes(model);
  setFinMeshes(fins);
  setEyeMeshes(eyeMeshes(model));
  setBodyTexture(model.bodyTexture);
  setFinTextureCount(model.fins.size());
  for (std::size_t i = 0; i < model.fins.size(); ++i) setFinTexture(i, model.fins[i].texture);
  setSectionCurves(sectionCurves(model));
  setSnoutDirection(snoutDirection(model));
}

std::vector<std::vector<glm::vec3>> sectionCurves(const FishModel& model, int samplesPerSection) {
  std::vector<std::vector<glm::vec3>> curves;
  if (samplesPerSection < 3) return curves;
  for (std::size_t k = 0; k < model.sections.size(); ++k)
    if (model.sections[k].shape.control.size() >= 3)
      curves.push_back(sectionCurveWorld(model, static_cast<int>(k), samplesPerSection));
  return curves;
}

glm::vec3 snoutDirection(const FishModel& model) {
  const glm::dvec2 d = model.axis.snout - model.axis.tail;
  const glm::vec3 w(float(d.x), float(-d.y), 0.0f);  // photo y down -> world y up
  return glm::length(w) > 1e-9f ? glm::normalize(w) : glm::vec3(model.axis.headRight ? 1.0f : -1.0f, 0.0f, 0.0f);
}

}  // namespace fish::gl
