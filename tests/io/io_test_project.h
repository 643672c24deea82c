#pragma once
// A synthetic project with every field set, for the io tests.
#include <cstdint>

#include "geom/contour.h"
#include "geom/project.h"

namespace fish::io::test {

inline constexpr int k_photoW = 24;
inline constexpr int k_photoH = 16;

inline Project makeFullProject() {
  Project p;
  p.photoPath = "fish/photo \xc3\xa9t\xc3\xa9.png";  // non-ASCII (UTF-8) on purpose
  p.photo = Image(k_photoW, k_photoH, 3);
  for (int y = 0; y < k_photoH; ++y)
    for (int x = 0; x < k_photoW; ++x) {
      std::uint8_t* px = p.photo.at(x, y);
      px[0] = static_cast<std::uint8_t>(x * 10);
      px[1] = static_cast<std::uint8_t>(y * 15);
      px[2] = static_cast<std::uint8_t>((x * 7 + y * 13) & 255);
    }
  p.segmentation.iterations = 17;
  for (Part part : kAllParts) {
    const int i = partIndex(part);
    PartState& s = p.part(part);
    s.baseLabels = LabelMap(k_photoW, k_photoH);
    s.baseLabels.set(i, 1, Label::Foreground);
    s.baseLabels.set(i + 3, 10, Label::Background);
    s.strokes.push_back({StrokeKind::Foreground, 2.7f + static_cast<float>(i), {{1.25f, 3.5f}, {10.1f, 4.9f}}});
    s.strokes.push_back({StrokeKind::Background, 0.5f, {{-3.0f, 30.75f}}});  // strokes may leave the photo
    s.strokes.push_back({StrokeKind::Erase, 1e-3f, {{0.1f, 0.2f}, {0.3f, 0.4f}, {23.9f, 15.9f}}});
    s.mask = Mask(k_photoW, k_photoH);
    for (int y = 2; y < 8 + i; ++y)
      for (int x = i; x < i + 6; ++x) s.mask.set(x, y, true);
    s.contour = traceOuterContour(s.mask);
    s.texture = Image(k_photoW, k_photoH, 4);
    for (int y = 0; y < k_photoH; ++y)
      for (int x = 0; x < k_photoW; ++x)
        if (s.mask.at(x, y)) {
          std::uint8_t* t = s.texture.at(x, y);
          const std::uint8_t* c = p.photo.at(x, y);
          t[0] = c[0];
          t[1] = c[1];
          t[2] = c[2];
          t[3] = 255;
        }
  }
  return p;
}

}  // namespace fish::io::test
