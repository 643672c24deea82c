#pragma once
// Leave-one-out data for the blend fit (issue 9): the shared fish built as `fishmodel build` builds them (GrabCut on
// each part's scribble in kAllParts order, then fish::buildModel with the default parameters), their segmented body
// masks (the body is segmented first, so this is `fishmodel segment`'s body_mask.png), and synthetic variants made in
// the canonical frame. For a target fish the database is the other fish plus the variants of those (never of the
// target). Nothing of it is committed: tests and benchmarks build it in-process (about 1 s per fish).
//
// Variants (all keep a valid model: fromCanonical of each passes checkModel, so they can be saved as .glb):
//   taper_tail  heights (section centre offsets, radii u and a, outline y, fin attachments) x (0.75 + 0.5 x): a
//               thinner tail and a deeper head (x = 0 tail, 1 snout)
//   taper_head  heights x (1.25 - 0.5 x): a deeper tail, a thinner head
//   arch        centre line raised by 0.03 sin(pi x) body lengths (an arched back, a flatter belly)
//   sag         centre line lowered by 0.03 sin(pi x)
//   flip        mirrored top to bottom (back and belly swapped; fins dropped: a dorsal fin below the body would
//               be nonsense, and the fit is of the body)
//   deep, slim  heights x 1.15 / x 0.87 (only in the large benchmark database: the fit's aspect term makes them
//               nearly redundant)
// Needs fish_seg (OpenCV GrabCut) and fish_geom, and FISH_DATA_DIR.
#include <cmath>
#include <filesystem>
#include <functional>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include "geom/blend.h"
#include "geom/model_builder.h"
#include "geom/project.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace fish::test {

inline const std::vector<std::string>& looFishNames() {
  static const std::vector<std::string> names = {"clown_loach_01", "clownfish",  "coraltrout",       "dolphinfish",
                                                 "giraffe_cichlid_01", "moonwrasse", "yellow_gourami_01"};
  return names;
}

// The shared photo set's facing: every fish faces right except clown_loach_01 (FISH_DATA_DIR/README.md).
inline bool looHeadRight(const std::string& fish) { return fish != "clown_loach_01"; }

struct SharedFish {
  std::string name;
  FishModel model;
  CanonicalModel canonical;
  Mask body;  // the segmented body mask, photo size
};

// Segments every part with a scribble (kAllParts order) and builds the model with ModelParams{}: `fishmodel build`.
inline SharedFish buildSharedFish(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(FISH_DATA_DIR) / name;
  Project project;
  project.photoPath = (dir / "photo.png").string();
  project.photo = seg::loadPhoto(dir / "photo.png");
  for (Part p : kAllParts) {
    const fs::path s = dir / ("scribble_" + std::string(partName(p)) + ".png");
    std::error_code ec;
    if (!fs::exists(s, ec)) continue;
    project.part(p).baseLabels = seg::loadScribble(s, project.photo.width, project.photo.height);
    seg::segmentProjectPart(project, p, seg::GrabCutOptions{});
  }
  SharedFish f;
  f.name = name;
  f.model = buildModel(project, ModelParams{});
  f.canonical = toCanonical(f.model);
  f.body = project.part(Part::Body).mask;
  return f;
}

// Heights scaled by s(x) > 0 (x along the canonical axis).
template <class F>
CanonicalModel scaleHeights(CanonicalModel c, F s) {
  for (int k = 0; k < kCanonSections; ++k) {
    const double f = s((k + 0.5) / kCanonSections);
    c.sections[k].offset *= f;
    c.sections[k].a *= f;
    for (glm::dvec2& p : c.sections[k].shape) p.x *= f;
  }
  for (glm::dvec2& p : c.outline) p.y *= s(p.x);
  for (CanonicalFin& fin : c.fins) fin.attach.y *= s(fin.attach.x);
  return c;
}

// Centre line raised by g(x) body lengths.
template <class G>
CanonicalModel raiseCentre(CanonicalModel c, G g) {
  for (int k = 0; k < kCanonSections; ++k) c.sections[k].offset += g((k + 0.5) / kCanonSections);
  for (glm::dvec2& p : c.outline) p.y += g(p.x);
  for (CanonicalFin& fin : c.fins) fin.attach.y += g(fin.attach.x);
  return c;
}

// Mirrored top to bottom, keeping the layout's conventions: section control point j stays at angle 2 pi j / M from
// the top (new j = mirrored old M/2 - j), the outline counter-clockwise from the snout-most point, the body texture's
// rows reversed (its height runs from the lower to the upper silhouette point); fins dropped.
inline CanonicalModel flipVertically(CanonicalModel c) {
  constexpr int M = kCanonSectionPoints;
  for (CanonicalSection& s : c.sections) {
    s.offset = -s.offset;
    const auto old = s.shape;
    for (int j = 0; j < M; ++j) {
      const glm::dvec2 p = old[((M / 2 - j) % M + M) % M];
      s.shape[j] = {-p.x, p.y};
    }
  }
  const auto outline = c.outline;
  constexpr int N = kCanonOutlinePoints;
  for (int i = 0; i < N; ++i) c.outline[i] = {outline[(N - i) % N].x, -outline[(N - i) % N].y};
  if (!c.bodyTexture.empty()) {
    Image t = c.bodyTexture;
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x)
        for (int ch = 0; ch < t.channels; ++ch) t.at(x, y)[ch] = c.bodyTexture.at(x, t.height - 1 - y)[ch];
    c.bodyTexture = std::move(t);
  }
  for (CanonicalFin& fin : c.fins) fin = CanonicalFin{};
  return c;
}

struct NamedModel {
  std::string name;
  CanonicalModel model;
};

inline std::vector<NamedModel> looVariants(const std::string& name, const CanonicalModel& c,
                                           bool heightScales = false) {
  const double pi = std::numbers::pi;
  std::vector<NamedModel> v;
  v.push_back({name + "_taper_tail", scaleHeights(c, [](double x) { return 0.75 + 0.5 * x; })});
  v.push_back({name + "_taper_head", scaleHeights(c, [](double x) { return 1.25 - 0.5 * x; })});
  v.push_back({name + "_arch", raiseCentre(c, [pi](double x) { return 0.03 * std::sin(pi * x); })});
  v.push_back({name + "_sag", raiseCentre(c, [pi](double x) { return -0.03 * std::sin(pi * x); })});
  v.push_back({name + "_flip", flipVertically(c)});
  if (heightScales) {
    v.push_back({name + "_deep", scaleHeights(c, [](double) { return 1.15; })});
    v.push_back({name + "_slim", scaleHeights(c, [](double) { return 0.87; })});
  }
  return v;
}

// The database for target `fishes[target]`: every other fish, then the variants of those.
inline std::vector<NamedModel> looDatabase(const std::vector<SharedFish>& fishes, std::size_t target) {
  std::vector<NamedModel> db, variants;
  for (std::size_t i = 0; i < fishes.size(); ++i) {
    if (i == target) continue;
    db.push_back({fishes[i].name, fishes[i].canonical});
    for (NamedModel& v : looVariants(fishes[i].name, fishes[i].canonical)) variants.push_back(std::move(v));
  }
  for (NamedModel& v : variants) db.push_back(std::move(v));
  return db;
}

inline std::vector<const CanonicalModel*> modelPointers(const std::vector<NamedModel>& db) {
  std::vector<const CanonicalModel*> p;
  for (const NamedModel& m : db) p.push_back(&m.model);
  return p;
}

}  // namespace fish::test
