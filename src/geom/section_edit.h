#pragma once
// Cross-section editing math for the editor: dragging one control point of a section spline, optionally with its
// mirror image and a smooth falloff onto neighbouring sections. Pure functions on FishModel (no undo, no UI).
#include <glm/vec2.hpp>

#include "fish_model.h"

namespace fish {

// Mirror partner of control point j of an M-point section (mirror v -> -v about the u axis): (M - j) % M.
// Built sections place point j at angle 2 pi j / M from the top (see BodySection), so e.g. for M = 8:
// 0 <-> 0 (top), 1 <-> 7, 2 <-> 6, 3 <-> 5, 4 <-> 4 (bottom). Points on the u axis are their own partners.
int mirrorControlPoint(int point, int controlPoints);

// Weight of the displacement a section `distance` sections away from the dragged one receives: a raised cosine,
// 1 at distance 0, 0.5 (1 + cos(pi d / (F + 1))) for d <= F, 0 beyond (smooth, reaches 0 just past F).
double falloffWeight(int distance, int falloffSections);

// Inclusive range of sections changed by an edit (first > last when nothing changed).
struct SectionRange {
  int first = 0;
  int last = -1;
  bool operator==(const SectionRange&) const = default;
};

// Moves control point `point` of section `section` to `newUV` (section-local, see fish_model.h) and applies the
// same displacement d = newUV - old:
//  - symmetric: the mirror partner moves by (d.x, -d.y), so a mirror-symmetric section stays symmetric; a point
//    that is its own partner (on the u axis) moves by (d.x, 0);
//  - falloffSections F > 0: sections k +- 1..F get the displacement (and its mirror) times falloffWeight, on the
//    same control point indices.
// Then refreshes the paired fins' depths (updateFinDepths). Throws fish::Error(Usage) for a section or point out
// of range or a non-finite newUV, or a negative falloff. Returns the sections it changed.
SectionRange moveSectionControlPoint(FishModel& model, int section, int point, glm::dvec2 newUV, bool symmetric = true,
                                     int falloffSections = 0);

// Section whose slab contains the photo point's projection on the axis: floor(s * K), clamped to 0..K-1 (the
// sections sit at s = (k + 0.5) / K). -1 for a model without sections.
int sectionAt(const FishModel& model, glm::dvec2 photo);

// Control point of `section` nearest to `uv` (section-local) within `radius`, or -1.
int pickSectionControlPoint(const BodySection& section, glm::dvec2 uv, double radius);

}  // namespace fish
