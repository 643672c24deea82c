#include "project.h"

namespace fish {

LabelMap Project::labels(Part p) const {
  const PartState& s = part(p);
  return rasterizeStrokes(photo.width, photo.height, s.baseLabels, s.strokes);
}

Mask Project::occupiedExcept(Part p) const {
  Mask occ(photo.width, photo.height);
  for (Part q : kAllParts) {
    if (q == p) continue;
    const Mask& m = part(q).mask;
    if (m.width != occ.width || m.height != occ.height) continue;
    for (std::size_t i = 0; i < m.data.size(); ++i)
      if (m.data[i]) occ.data[i] = 255;
  }
  return occ;
}

}  // namespace fish
