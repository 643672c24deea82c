// fillTransparentColors: the colours under transparent texels come from the opaque ones; nothing else changes.
#include <gtest/gtest.h>

#include <array>
#include <cstring>

#include "geom/texture_fill.h"

using namespace fish;

namespace {

// W x H RGBA, opaque where inside(x, y) with colour(x, y), zero elsewhere.
template <class In, class Col>
Image cutout(int w, int h, In inside, Col colour) {
  Image img(w, h, 4);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (inside(x, y)) {
        const auto c = colour(x, y);
        std::uint8_t* p = img.at(x, y);
        p[0] = c[0];
        p[1] = c[1];
        p[2] = c[2];
        p[3] = 255;
      }
  return img;
}

using Rgb = std::array<std::uint8_t, 3>;

TEST(TextureFill, UniformColourFillsEverythingNearIt) {
  const Rgb c{200, 120, 40};
  auto disc = [](int x, int y) { return (x - 40) * (x - 40) + (y - 30) * (y - 30) <= 15 * 15; };
  Image img = cutout(100, 60, disc, [&](int, int) { return c; });
  const Image before = img;
  TextureFillOptions opt;
  fillTransparentColors(img, opt);
  for (int y = 0; y < 60; ++y)
    for (int x = 0; x < 100; ++x) {
      const std::uint8_t* p = img.at(x, y);
      EXPECT_EQ(p[3], before.at(x, y)[3]);  // alpha never changes
      const bool inRegion = x >= 25 - opt.margin && x <= 55 + opt.margin && y >= 15 - opt.margin && y <= 45 + opt.margin;
      if (inRegion) {
        EXPECT_EQ(p[0], c[0]) << x << "," << y;
        EXPECT_EQ(p[1], c[1]);
        EXPECT_EQ(p[2], c[2]);
      } else {
        EXPECT_EQ(p[0] | p[1] | p[2], 0) << x << "," << y;  // beyond the margin: untouched zeros
      }
    }
}

TEST(TextureFill, NearestSideWinsAndSourcesKeepTheirColours) {
  // Left half red, right half blue, a transparent gap of 20 columns between them.
  auto opaque = [](int x, int) { return x < 40 || x >= 60; };
  auto colour = [](int x, int) { return x < 40 ? Rgb{255, 0, 0} : Rgb{0, 0, 255}; };
  Image img = cutout(100, 40, opaque, colour);
  TextureFillOptions opt;
  opt.erodeTexels = 0;
  const Image before = img;
  fillTransparentColors(img, opt);
  for (int y = 0; y < 40; ++y) {
    for (int x = 0; x < 100; ++x)
      if (opaque(x, y)) {
        EXPECT_EQ(std::memcmp(img.at(x, y), before.at(x, y), 4), 0);
      }
    // Next to the red side it is mostly red, next to the blue side mostly blue; red fades into blue across the gap.
    EXPECT_GT(img.at(40, y)[0], 150);
    EXPECT_LT(img.at(40, y)[2], 105);
    EXPECT_GT(img.at(59, y)[2], 150);
    EXPECT_LT(img.at(59, y)[0], 105);
    for (int x = 41; x < 60; ++x) EXPECT_LE(img.at(x, y)[0], img.at(x - 1, y)[0] + 1) << x;
  }
}

TEST(TextureFill, IdempotentAndErodesTheFringe) {
  // A green disc whose outermost texels (a transparent 4-neighbour) are grey-blue: the background mixed in at a
  // mask's edge.
  auto disc = [](int x, int y) { return (x - 30) * (x - 30) + (y - 30) * (y - 30) <= 20 * 20; };
  auto edge = [&](int x, int y) { return !disc(x - 1, y) || !disc(x + 1, y) || !disc(x, y - 1) || !disc(x, y + 1); };
  auto colour = [&](int x, int y) { return edge(x, y) ? Rgb{90, 90, 160} : Rgb{30, 200, 30}; };
  Image img = cutout(60, 60, disc, colour);
  fillTransparentColors(img);
  // The fringe texels with a transparent neighbour now carry the disc's own green.
  int fringe = 0;
  for (int y = 1; y < 59; ++y)
    for (int x = 1; x < 59; ++x) {
      if (!disc(x, y) || !edge(x, y)) continue;
      ++fringe;
      EXPECT_LT(img.at(x, y)[2], 60) << x << "," << y;
      EXPECT_GT(img.at(x, y)[1], 170) << x << "," << y;
    }
  EXPECT_GT(fringe, 50);
  Image again = img;
  fillTransparentColors(again);
  EXPECT_TRUE(again == img);
  // Not RGBA, or nothing opaque: unchanged.
  Image rgb(10, 10, 3, 7), empty(10, 10, 4);
  const Image rgb0 = rgb, empty0 = empty;
  fillTransparentColors(rgb);
  fillTransparentColors(empty);
  EXPECT_TRUE(rgb == rgb0);
  EXPECT_TRUE(empty == empty0);
}

}  // namespace
