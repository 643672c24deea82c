#pragma once
// The bundled sample (data/sample: coral trout photo + scribbles) as a FishModel, built the way `fishmodel build`
// does: each scribbled part segmented in the canonical order (body first), then fish::buildModel with default
// parameters. For the golden images and the render benchmark.
#include <filesystem>
#include <string>

#include "geom/model_builder.h"
#include "geom/project.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace fish::gl::test {

inline FishModel buildSampleModel(const ModelParams& params = {}) {
  const std::filesystem::path dir = std::filesystem::path(FISH_SOURCE_DIR) / "data" / "sample";
  Project project;
  project.photoPath = (dir / "photo.png").string();
  project.photo = seg::loadPhoto(dir / "photo.png");
  for (Part p : kAllParts) {
    const std::filesystem::path s = dir / ("scribble_" + std::string(partName(p)) + ".png");
    if (!std::filesystem::exists(s)) continue;
    project.part(p).baseLabels = seg::loadScribble(s, project.photo.width, project.photo.height);
    seg::segmentProjectPart(project, p, seg::GrabCutOptions{});
  }
  return buildModel(project, params);
}

}  // namespace fish::gl::test
