#pragma once
// Synthetic masks and projects for the model tests.
#include <cmath>
#include <functional>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "geom/contour.h"
#include "geom/project.h"

namespace fish::test {

// Mask of the pixels whose centres satisfy `inside`.
inline Mask maskOf(int w, int h, const std::function<bool(double, double)>& inside) {
  Mask m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.set(x, y, inside(x, y));
  return m;
}

inline Mask ellipseMask(int w, int h, double cx, double cy, double a, double b) {
  return maskOf(w, h, [=](double x, double y) {
    const double u = (x - cx) / a, v = (y - cy) / b;
    return u * u + v * v <= 1.0;
  });
}

inline void setPart(Project& p, Part part, const Mask& m) {
  PartState& s = p.part(part);
  s.mask = m;
  s.contour = traceOuterContour(m);
}

inline Project ellipseProject(int w, int h, double cx, double cy, double a, double b) {
  Project p;
  setPart(p, Part::Body, ellipseMask(w, h, cx, cy, a, b));
  return p;
}

}  // namespace fish::test
