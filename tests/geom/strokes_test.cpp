#include <gtest/gtest.h>

#include <cmath>

#include "geom/part.h"
#include "geom/project.h"
#include "geom/strokes.h"

using namespace fish;

TEST(Strokes, DotCoversPixelCentresWithinRadius) {
  LabelMap l(20, 20);
  paintStroke(l, {StrokeKind::Foreground, 3.0f, {{10.0f, 10.0f}}});
  std::size_t expected = 0;
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x) {
      const float dx = x + 0.5f - 10.0f, dy = y + 0.5f - 10.0f;
      const bool in = dx * dx + dy * dy <= 9.0f;
      expected += in;
      EXPECT_EQ(l.at(x, y), in ? Label::Foreground : Label::Unmarked) << x << "," << y;
    }
  EXPECT_EQ(l.count(Label::Foreground), expected);
}

TEST(Strokes, SegmentIsACapsuleAndClipsAtTheBorder) {
  LabelMap l(30, 10);
  paintStroke(l, {StrokeKind::Background, 1.0f, {{-5.0f, 5.0f}, {12.0f, 5.0f}}});
  for (int x = 0; x <= 11; ++x) EXPECT_EQ(l.at(x, 4), Label::Background) << x;
  EXPECT_EQ(l.at(14, 4), Label::Unmarked);
  EXPECT_EQ(l.at(3, 2), Label::Unmarked);
}

TEST(Strokes, LaterStrokesWinAndEraseUnmarks) {
  const std::vector<Stroke> strokes = {{StrokeKind::Foreground, 2.0f, {{5, 5}, {15, 5}}},
                                       {StrokeKind::Background, 2.0f, {{10, 0}, {10, 10}}},
                                       {StrokeKind::Erase, 1.5f, {{5, 5}}}};
  const LabelMap l = rasterizeStrokes(20, 10, {}, strokes);
  EXPECT_EQ(l.at(12, 5), Label::Foreground);
  EXPECT_EQ(l.at(9, 5), Label::Background);
  EXPECT_EQ(l.at(5, 5), Label::Unmarked);
}

TEST(Strokes, BaseLabelsArePaintedOver) {
  LabelMap base(8, 8);
  base.set(1, 1, Label::Background);
  base.set(6, 6, Label::Foreground);
  const LabelMap l = rasterizeStrokes(8, 8, base, {{StrokeKind::Erase, 1.0f, {{6.5f, 6.5f}}}});
  EXPECT_EQ(l.at(1, 1), Label::Background);
  EXPECT_EQ(l.at(6, 6), Label::Unmarked);
}

TEST(Strokes, NonFiniteOrZeroRadiusPaintsNothing) {
  LabelMap l(8, 8);
  paintStroke(l, {StrokeKind::Foreground, 0.0f, {{4, 4}}});
  paintStroke(l, {StrokeKind::Foreground, 2.0f, {{NAN, 4}}});
  paintStroke(l, {StrokeKind::Foreground, NAN, {{4, 4}}});
  EXPECT_EQ(l.count(Label::Foreground), 0u);
}

TEST(Parts, NamesRoundTripAndColoursDiffer) {
  for (Part p : kAllParts) {
    EXPECT_EQ(parsePart(partName(p)), p);
    for (Part q : kAllParts)
      if (p != q) {
        EXPECT_NE(partColor(p), partColor(q));
      }
  }
  EXPECT_FALSE(parsePart("tail").has_value());
  EXPECT_FALSE(parsePart("Body").has_value());
}

TEST(Project, OccupiedExceptSkipsTheAskedPart) {
  Project pr;
  pr.photo = Image(4, 4, 3);
  pr.part(Part::Body).mask = Mask(4, 4);
  pr.part(Part::Body).mask.set(0, 0, true);
  pr.part(Part::Caudal).mask = Mask(4, 4);
  pr.part(Part::Caudal).mask.set(3, 3, true);
  const Mask o = pr.occupiedExcept(Part::Body);
  EXPECT_FALSE(o.at(0, 0));
  EXPECT_TRUE(o.at(3, 3));
  EXPECT_EQ(o.area(), 1u);
}
