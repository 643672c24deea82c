#pragma once
// Area moments of regions (polygons, masks): area, centroid, central second moments, principal axis. Used by the
// builder (the body axis) and the fit (the placement's initialisation).
#include <vector>

#include <glm/vec2.hpp>

#include "image.h"

namespace fish {

// Area moments of a region: area, centroid and the central second moments divided by the area.
struct ShapeMoments {
  double area = 0.0;
  glm::dvec2 centroid{0.0};
  double xx = 0.0, xy = 0.0, yy = 0.0;  // E[(x - cx)^2], E[(x - cx)(y - cy)], E[(y - cy)^2]
  // Principal (largest-variance) axis angle in degrees, in (-90, 90] (atan2 of its direction's y over x); 0 for a
  // region without a preferred direction.
  double axisDegrees() const;
  double elongation() const;  // largest / smallest principal variance (>= 1; infinity for a degenerate region)
  // The moments of the region mapped by x' = s.x x, y' = s.y y (s > 0).
  ShapeMoments scaled(glm::dvec2 s) const;
};
// The direction of a body's axis, as the builder takes it (computeBodyAxis) and the fit's facing rule does
// (facingFromCaudal): the principal axis with non-negative x; the photo's x axis (1, 0) when the region is nearly
// round (principal variances within kMinAxisElongation) or the axis tilts beyond kMaxAutoTiltDegrees (the paper
// assumes a horizontal fish; such a tilt is the fins' doing, not the body's).
inline constexpr double kMinAxisElongation = 1.5;
inline constexpr double kMaxAutoTiltDegrees = 20.0;
glm::dvec2 bodyAxisDirection(const ShapeMoments& m);
// Of a mask's inside pixels as unit squares (raster frame). Empty mask: area 0.
ShapeMoments maskMoments(const Mask& mask);
// Of a simple polygon (either orientation; Green's theorem). Fewer than 3 points or an area below 1e-12: area 0.
ShapeMoments polygonMoments(const std::vector<glm::dvec2>& polygon);

}  // namespace fish
