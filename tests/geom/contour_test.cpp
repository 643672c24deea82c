#include <gtest/gtest.h>

#include <set>

#include "geom/contour.h"

using namespace fish;

namespace {

Mask rect(int w, int h, int x0, int y0, int x1, int y1) {  // inclusive corners
  Mask m(w, h);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) m.set(x, y, true);
  return m;
}

// Every step between consecutive points (including last -> first) is one 8-neighbour step.
void expectClosedChain(const Contour& c) {
  ASSERT_FALSE(c.empty());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const glm::ivec2 d = c[(i + 1) % c.size()] - c[i];
    EXPECT_LE(std::abs(d.x), 1) << "at " << i;
    EXPECT_LE(std::abs(d.y), 1) << "at " << i;
    if (c.size() > 1) {
      EXPECT_FALSE(d.x == 0 && d.y == 0) << "repeated point at " << i;
    }
  }
}

TEST(Contour, RectangleIsItsPerimeterClockwise) {
  const Mask m = rect(20, 15, 3, 4, 12, 9);  // 10 x 6 pixels
  const Contour c = traceOuterContour(m);
  expectClosedChain(c);
  EXPECT_EQ(c.size(), 2u * (10 + 6) - 4);  // each perimeter pixel once
  EXPECT_EQ(c.front(), glm::ivec2(3, 4));  // top-left start
  EXPECT_EQ(c[1], glm::ivec2(4, 4));       // then along the top edge: clockwise on screen
  // Polygon through pixel centres: (10 - 1) x (6 - 1)
  EXPECT_DOUBLE_EQ(signedArea(c), 45.0);
  for (const glm::ivec2 p : c) {
    EXPECT_TRUE(m.at(p.x, p.y));
    const bool onEdge = p.x == 3 || p.x == 12 || p.y == 4 || p.y == 9;
    EXPECT_TRUE(onEdge) << p.x << "," << p.y;
  }
}

TEST(Contour, HoleIsIgnored) {
  Mask m = rect(30, 30, 2, 2, 25, 25);
  const Contour solid = traceOuterContour(m);
  for (int y = 8; y <= 18; ++y)
    for (int x = 8; x <= 18; ++x) m.set(x, y, false);
  const Contour holed = traceOuterContour(m);
  EXPECT_EQ(holed, solid);
  for (const glm::ivec2 p : holed) EXPECT_FALSE(p.x > 2 && p.x < 25 && p.y > 2 && p.y < 25);
}

TEST(Contour, OnePixelPart) {
  Mask m(5, 5);
  m.set(2, 3, true);
  const Contour c = traceOuterContour(m);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], glm::ivec2(2, 3));
  EXPECT_EQ(signedArea(c), 0.0);
}

TEST(Contour, EmptyMaskGivesEmptyContour) { EXPECT_TRUE(traceOuterContour(Mask(8, 8)).empty()); }

TEST(Contour, OnePixelWideLineIsWalkedOutAndBack) {
  const Mask m = rect(10, 3, 2, 1, 5, 1);
  const Contour c = traceOuterContour(m);
  expectClosedChain(c);
  const Contour expected = {{2, 1}, {3, 1}, {4, 1}, {5, 1}, {4, 1}, {3, 1}};
  EXPECT_EQ(c, expected);
}

TEST(Contour, LargestComponentIsTraced) {
  Mask m = rect(40, 20, 1, 1, 4, 4);  // 16 px
  const Mask big = rect(40, 20, 10, 2, 30, 15);
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] |= big.data[i];
  const Contour c = traceOuterContour(m);
  for (const glm::ivec2 p : c) EXPECT_GE(p.x, 10);
  EXPECT_EQ(c, traceOuterContour(big));
}

TEST(Contour, DiscOrientationAndAreaMatchAnalytic) {
  const int w = 101, h = 101;
  const double r = 40.0;
  Mask m(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) m.set(x, y, (x - 50) * (x - 50) + (y - 50) * (y - 50) <= r * r);
  const Contour c = traceOuterContour(m);
  expectClosedChain(c);
  // The polygon through boundary pixel centres lies about half a pixel inside the disc edge.
  const double expected = 3.14159265358979 * (r - 0.5) * (r - 0.5);
  EXPECT_NEAR(signedArea(c), expected, 0.02 * expected);
  std::set<std::pair<int, int>> unique;
  for (const glm::ivec2 p : c) unique.insert({p.x, p.y});
  EXPECT_EQ(unique.size(), c.size()) << "a convex blob's boundary visits each pixel once";
}

TEST(Contour, PinchPointIsPassedTwice) {
  // Two squares touching at one corner pixel form one 8-connected component whose boundary crosses the pinch twice.
  Mask m = rect(12, 12, 1, 1, 4, 4);
  const Mask b = rect(12, 12, 5, 5, 8, 8);
  for (std::size_t i = 0; i < m.data.size(); ++i) m.data[i] |= b.data[i];
  const Contour c = traceOuterContour(m);
  expectClosedChain(c);
  EXPECT_EQ(c.size(), 12u + 12u + 2u);  // both pinch pixels twice
  EXPECT_EQ(std::count(c.begin(), c.end(), glm::ivec2(4, 4)), 2);
  EXPECT_EQ(std::count(c.begin(), c.end(), glm::ivec2(5, 5)), 2);
}

TEST(Iou, CountsOverlap) {
  const Mask a = rect(10, 10, 0, 0, 4, 9);  // 50 px
  const Mask b = rect(10, 10, 0, 0, 9, 4);  // 50 px, overlap 25
  EXPECT_DOUBLE_EQ(iou(a, b), 25.0 / 75.0);
  EXPECT_DOUBLE_EQ(iou(Mask(3, 3), Mask(3, 3)), 1.0);
  EXPECT_THROW(iou(Mask(3, 3), Mask(4, 3)), std::invalid_argument);
}

}  // namespace
