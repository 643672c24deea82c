#pragma once
// Synthetic body-only fish for the fit tests: a body mask drawn from an analytic profile (no photo, no GrabCut, so
// fast and deterministic), traced and built by fish::buildModel like a segmented one.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "geom/contour.h"
#include "geom/model_builder.h"
#include "geom/project.h"

namespace fish::test {

struct FishShape {
  double height = 0.35;     // maximum body height / body length
  double peak = 0.6;        // where the body is highest, 0 = tail, 1 = snout
  double tail = 0.12;       // height at the tail end / maximum height
  double hump = 0.0;        // back raised relative to the belly (fraction of the height)
};

// Body mask of `shape` in a w x h frame: the body spans 70 % of the width, facing right (snout at the larger x),
// centred; pixel centres inside the profile are inside.
inline Mask fishMask(const FishShape& s, int w, int h) {
  Mask m(w, h);
  const double x0 = 0.15 * w, len = 0.7 * w, cy = 0.5 * h;
  for (int x = 0; x < w; ++x) {
    const double t = (x + 0.5 - x0) / len;  // 0 tail .. 1 snout
    if (t <= 0.0 || t >= 1.0) continue;
    // Rises from the tail height to 1 at the peak, falls to 0 at the snout (a rounded head).
    const double rise = t < s.peak ? s.tail + (1.0 - s.tail) * std::sin(0.5 * std::numbers::pi * t / s.peak)
                                   : std::sqrt(std::max(0.0, 1.0 - std::pow((t - s.peak) / (1.0 - s.peak), 2.0)));
    const double half = 0.5 * s.height * len * rise;
    const double up = half * (1.0 + s.hump), down = half * (1.0 - s.hump);
    for (int y = 0; y < h; ++y) {
      const double d = cy - (y + 0.5);  // up positive
      if (d < up && -d < down) m.set(x, y, true);
    }
  }
  return m;
}

inline FishModel buildSyntheticFish(const FishShape& s, int w = 320, int h = 200) {
  Project p;
  PartState& body = p.part(Part::Body);
  body.mask = fishMask(s, w, h);
  body.contour = traceOuterContour(body.mask);
  ModelParams params;
  params.headRight = true;
  return buildModel(p, params);
}

}  // namespace fish::test
