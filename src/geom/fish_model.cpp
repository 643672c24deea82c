#include "fish_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

namespace fish {

glm::dvec2 BodyAxis::direction() const {
  const glm::dvec2 d = snout - tail;
  const double len = glm::length(d);
  if (len > 0.0) return d / len;
  // Degenerate axis (an unbuilt model): the direction the head and tilt describe.
  const double t = tiltDegrees * std::numbers::pi / 180.0;
  return headRight ? glm::dvec2(std::cos(t), std::sin(t)) : glm::dvec2(-std::cos(t), std::sin(t));
}

glm::dvec2 BodyAxis::normalUp() const {
  const glm::dvec2 d = direction();
  const glm::dvec2 n(d.y, -d.x);  // rotated a quarter turn; pick the one pointing up in the photo
  if (n.y < 0.0 || (n.y == 0.0 && n.x > 0.0)) return n;
  return -n;
}

double naturalDepthFactor(double s) {
  const double t = std::clamp(s / 0.6, 0.0, 1.0);
  const double smooth = t * t * (3.0 - 2.0 * t);
  return 0.45 + 0.55 * smooth;
}

double BodyAxis::length() const { return glm::length(snout - tail); }

double BodyAxis::param(glm::dvec2 photo) const {
  const glm::dvec2 d = snout - tail;
  const double l2 = glm::dot(d, d);
  return l2 > 0.0 ? glm::dot(photo - tail, d) / l2 : 0.0;
}

glm::dvec3 photoToWorld(const FishModel& m, glm::dvec2 photo, double z) {
  return {photo.x + 0.5, static_cast<double>(m.photoHeight) - (photo.y + 0.5), z};
}

glm::dvec2 worldToPhoto(const FishModel& m, glm::dvec3 world) {
  return {world.x - 0.5, static_cast<double>(m.photoHeight) - world.y - 0.5};
}

glm::dvec2 photoToUV(const FishModel& m, glm::dvec2 photo) {
  return {(photo.x + 0.5) / m.photoWidth, (photo.y + 0.5) / m.photoHeight};
}

glm::dvec2 sectionToPhoto(const FishModel& m, int k, glm::dvec2 uv) {
  return m.sections[k].center + uv.x * m.axis.normalUp();
}

glm::dvec3 sectionToWorld(const FishModel& m, int k, glm::dvec2 uv) {
  return photoToWorld(m, sectionToPhoto(m, k, uv), uv.y * m.params.depthScale);
}

}  // namespace fish
