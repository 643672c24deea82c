#include "section_edit.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

#include "error.h"
#include "model_builder.h"

namespace fish {

int mirrorControlPoint(int point, int controlPoints) {
  if (controlPoints <= 0) return point;
  return (controlPoints - point % controlPoints) % controlPoints;
}

double falloffWeight(int distance, int falloffSections) {
  distance = std::abs(distance);
  if (distance == 0) return 1.0;
  if (falloffSections <= 0 || distance > falloffSections) return 0.0;
  return 0.5 * (1.0 + std::cos(std::numbers::pi * distance / (falloffSections + 1)));
}

SectionRange moveSectionControlPoint(FishModel& model, int section, int point, glm::dvec2 newUV, bool symmetric,
                                     int falloffSections) {
  const int K = static_cast<int>(model.sections.size());
  if (section < 0 || section >= K)
    throw Error(ExitCode::Usage, "section " + std::to_string(section) + " out of range (0.." + std::to_string(K - 1) + ")");
  BodySection& sec = model.sections[section];
  const int M = sec.shape.size();
  if (point < 0 || point >= M)
    throw Error(ExitCode::Usage, "control point " + std::to_string(point) + " out of range (0.." + std::to_string(M - 1) + ")");
  if (!std::isfinite(newUV.x) || !std::isfinite(newUV.y)) throw Error(ExitCode::Usage, "control point position is not finite");
  if (falloffSections < 0) throw Error(ExitCode::Usage, "negative falloff");

  const glm::dvec2 d = newUV - sec.shape.control[point];
  const int partner = mirrorControlPoint(point, M);
  SectionRange range{std::max(0, section - falloffSections), std::min(K - 1, section + falloffSections)};
  for (int k = range.first; k <= range.last; ++k) {
    const double w = falloffWeight(k - section, falloffSections);
    std::vector<glm::dvec2>& c = model.sections[k].shape.control;
    if (static_cast<int>(c.size()) != M) continue;  // a neighbour with another point count has no matching point
    if (symmetric && partner == point) {
      c[point] += w * glm::dvec2(d.x, 0.0);
    } else {
      c[point] += w * d;
      if (symmetric) c[partner] += w * glm::dvec2(d.x, -d.y);
    }
  }
  // Exactly the requested position on the dragged point (no rounding drift through the displacement).
  if (!(symmetric && partner == point)) sec.shape.control[point] = newUV;
  updateFinDepths(model);
  return range;
}

int sectionAt(const FishModel& model, glm::dvec2 photo) {
  const int K = static_cast<int>(model.sections.size());
  if (K == 0) return -1;
  const double s = model.axis.param(photo);
  if (!std::isfinite(s)) return 0;
  return std::clamp(static_cast<int>(std::floor(s * K)), 0, K - 1);
}

int pickSectionControlPoint(const BodySection& section, glm::dvec2 uv, double radius) {
  int best = -1;
  double bestD = radius;
  for (int j = 0; j < section.shape.size(); ++j) {
    const double dist = glm::length(section.shape.control[j] - uv);
    if (dist <= bestD) {
      bestD = dist;
      best = j;
    }
  }
  return best;
}

}  // namespace fish
