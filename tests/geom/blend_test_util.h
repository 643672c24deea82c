#pragma once
// Synthetic database fish for the blend and optimiser tests: bodies of different shapes (not only of different
// aspect, which the fit's placement takes away), optional fins, coloured textures.
#include <cmath>
#include <cstdint>
#include <functional>

#include "geom/blend.h"
#include "geom/contour.h"
#include "geom/model_builder.h"
#include "geom/project.h"

namespace fish::test {

struct SynthFish {
  double exponent = 2.0;   // superellipse exponent of the body (2 = ellipse, larger = boxier)
  double egg = 0.0;        // height grows by (1 + egg * u) along the body (u in [-1, 1], + = head end)
  double belly = 1.0;      // radius below the axis relative to above
  bool dorsal = true, caudal = true, pectoral = false;
  bool headRight = true;
  std::uint8_t red = 200;  // texture colour
};

inline Mask synthMask(int w, int h, const std::function<bool(double, double)>& inside) {
  Mask m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.set(x, y, inside(x, y));
  return m;
}

inline bool synthTri(double x, double y, double ax, double ay, double bx, double by, double cx, double cy) {
  auto side = [](double ax, double ay, double bx, double by, double px, double py) {
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
  };
  const double d1 = side(ax, ay, bx, by, x, y), d2 = side(bx, by, cx, cy, x, y), d3 = side(cx, cy, ax, ay, x, y);
  return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

// A 240x120 photo: body centred at (120, 60), half-length 80, half-height 24 (shaped by `f`), fins as asked.
inline Project synthProject(const SynthFish& f) {
  constexpr int w = 240, h = 120;
  const double sgn = f.headRight ? 1.0 : -1.0;
  Project p;
  p.photo = Image(w, h, 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* px = p.photo.at(x, y);
      px[0] = f.red;
      px[1] = static_cast<std::uint8_t>(x);
      px[2] = static_cast<std::uint8_t>(2 * y);
    }
  auto inBody = [=](double x, double y) {
    const double u = sgn * (x - 120.0) / 80.0;
    double v = (y - 60.0) / 24.0;  // photo y down: v > 0 is the belly
    if (v > 0) v /= f.belly;
    v /= std::max(0.2, 1.0 + f.egg * u);
    return std::pow(std::abs(u), f.exponent) + std::pow(std::abs(v), f.exponent) <= 1.0;
  };
  auto X = [=](double u) { return 120.0 + sgn * u; };  // body-relative x (u towards the head)
  auto inPectoral = [=](double x, double y) {
    const double u = (sgn * (x - 120.0) - 35.0) / 10.0, v = (y - 66.0) / 4.0;
    return u * u + v * v <= 1.0;
  };
  auto setPart = [&](Part part, const Mask& m) {
    PartState& s = p.part(part);
    s.mask = m;
    s.contour = traceOuterContour(m);
    s.texture = Image(w, h, 4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (m.at(x, y)) {
          std::uint8_t* t = s.texture.at(x, y);
          const std::uint8_t* c = p.photo.at(x, y);
          t[0] = c[0];
          t[1] = c[1];
          t[2] = c[2];
          t[3] = 255;
        }
  };
  setPart(Part::Body, synthMask(w, h, [&](double x, double y) {
            return inBody(x, y) && !(f.pectoral && inPectoral(x, y));
          }));
  if (f.pectoral) setPart(Part::Pectoral, synthMask(w, h, inPectoral));
  if (f.dorsal)
    setPart(Part::Dorsal, synthMask(w, h, [&](double x, double y) {
              return !inBody(x, y) && synthTri(x, y, X(-25), 44, X(25), 44, X(-12), 14);
            }));
  if (f.caudal)
    setPart(Part::Caudal, synthMask(w, h, [&](double x, double y) {
              return !inBody(x, y) && synthTri(x, y, X(-72), 60, X(-100), 36, X(-100), 84);
            }));
  return p;
}

inline FishModel synthModel(const SynthFish& f) {
  ModelParams params;
  params.headRight = f.headRight;
  return buildModel(synthProject(f), params);
}

}  // namespace fish::test
