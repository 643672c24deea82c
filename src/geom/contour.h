#pragma once
// Boundary tracing of binary masks.
#include <vector>

#include <glm/vec2.hpp>

#include "image.h"

namespace fish {

// Ordered, closed sequence of boundary pixels (8-connected steps; the last point is not repeated).
// Points are pixel coordinates (x, y), origin top-left, y down. Orientation: clockwise as seen on screen,
// which is a positive shoelace area in these y-down coordinates (see signedArea). A one-pixel part is a
// single point; a one-pixel-wide line is walked out and back.
using Contour = std::vector<glm::ivec2>;

// Outer boundary of the largest 8-connected component of `mask` (holes are ignored). Empty when the mask is empty.
Contour traceOuterContour(const Mask& mask);

// Shoelace area of the polygon through the contour points, positive for the orientation above.
double signedArea(const Contour& c);

}  // namespace fish
