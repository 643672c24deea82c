// GrabCut on synthetic photos with analytic answers, and its failure modes.
#include <gtest/gtest.h>

#include <atomic>
#include <random>

#include "geom/error.h"
#include "support/test_support.h"
#include "seg/grabcut.h"

using namespace fish;

namespace {

struct Scene {
  Image photo;
  Mask truth;
};

// A noisy orange disc of radius r on a noisy blue background (plus an optional green square far away).
Scene discScene(int w, int h, float cx, float cy, float r, bool square = false) {
  Scene s{Image(w, h, 3), Mask(w, h)};
  std::mt19937 rng(7);
  std::normal_distribution<float> n(0.0f, 8.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float dx = x + 0.5f - cx, dy = y + 0.5f - cy;
      const bool in = dx * dx + dy * dy <= r * r;
      const bool sq = square && x >= 5 && x < 25 && y >= 5 && y < 25;
      s.truth.set(x, y, in);
      const float base[3] = {in || sq ? 230.0f : 40.0f, in ? 140.0f : (sq ? 220.0f : 90.0f), in || sq ? 30.0f : 180.0f};
      for (int c = 0; c < 3; ++c)
        s.photo.at(x, y)[c] = static_cast<std::uint8_t>(std::clamp(base[c] + n(rng), 0.0f, 255.0f));
    }
  return s;
}

LabelMap marks(int w, int h, std::vector<Stroke> strokes) { return rasterizeStrokes(w, h, {}, strokes); }

using test::expectError;

class GrabCutModes : public ::testing::TestWithParam<bool> {};

TEST_P(GrabCutModes, DiscIsRecovered) {
  const Scene s = discScene(400, 260, 210.0f, 120.0f, 70.0f);
  const LabelMap l = marks(400, 260, {{StrokeKind::Foreground, 3.0f, {{180, 120}, {240, 125}}},
                                      {StrokeKind::Background, 3.0f, {{10, 250}, {390, 250}}}});
  seg::GrabCutOptions opt;
  opt.coarseToFine = GetParam();
  const Mask m = seg::grabCutPart(s.photo, l, {}, opt);
  EXPECT_GE(iou(m, s.truth), 0.98);
}

INSTANTIATE_TEST_SUITE_P(Seg, GrabCutModes, ::testing::Values(true, false),
                         [](const auto& i) { return i.param ? "CoarseToFine" : "FullResolution"; });

TEST(GrabCut, OnlyComponentsTouchingTheMarksAreKept) {
  // The green square has the part's colours in red and blue but is far from the strokes.
  const Scene s = discScene(300, 200, 180.0f, 110.0f, 50.0f, true);
  const LabelMap l = marks(300, 200, {{StrokeKind::Foreground, 3.0f, {{170, 110}, {190, 110}}},
                                      {StrokeKind::Background, 3.0f, {{290, 5}, {290, 195}}}});
  const Mask m = seg::grabCutPart(s.photo, l, {}, {});
  for (int y = 5; y < 25; ++y)
    for (int x = 5; x < 25; ++x) ASSERT_FALSE(m.at(x, y));
  EXPECT_GE(iou(m, s.truth), 0.97);
}

TEST(GrabCut, OtherPartsAreNeverTaken) {
  const Scene s = discScene(300, 200, 150.0f, 100.0f, 60.0f);
  Mask occupied(300, 200);
  for (int y = 0; y < 200; ++y)
    for (int x = 150; x < 300; ++x) occupied.set(x, y, true);  // right half owned by another part
  const LabelMap l = marks(300, 200, {{StrokeKind::Foreground, 3.0f, {{120, 100}, {140, 100}}},
                                      {StrokeKind::Background, 3.0f, {{5, 5}, {5, 195}}}});
  const Mask m = seg::grabCutPart(s.photo, l, occupied, {});
  std::size_t expectedArea = 0, overlap = 0;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 300; ++x) {
      overlap += m.at(x, y) && occupied.at(x, y);
      expectedArea += s.truth.at(x, y) && !occupied.at(x, y);
    }
  EXPECT_EQ(overlap, 0u);
  EXPECT_NEAR(static_cast<double>(m.area()), static_cast<double>(expectedArea), 0.03 * expectedArea);
}

TEST(GrabCut, RepeatableForTheSameInput) {
  const Scene s = discScene(300, 200, 150.0f, 100.0f, 60.0f);
  const LabelMap l = marks(300, 200, {{StrokeKind::Foreground, 3.0f, {{140, 100}, {160, 100}}},
                                      {StrokeKind::Background, 3.0f, {{5, 5}, {295, 5}}}});
  EXPECT_EQ(seg::grabCutPart(s.photo, l, {}, {}), seg::grabCutPart(s.photo, l, {}, {}));
}

TEST(GrabCut, FailureModesAreErrorsNotAsserts) {
  const Scene s = discScene(120, 80, 60.0f, 40.0f, 20.0f);
  const LabelMap onlyBg = marks(120, 80, {{StrokeKind::Background, 3.0f, {{5, 5}, {100, 5}}}});
  expectError([&] { seg::grabCutPart(s.photo, onlyBg, {}, {}); }, ExitCode::DataErr, "no foreground");
  const LabelMap onlyFg = marks(120, 80, {{StrokeKind::Foreground, 3.0f, {{55, 40}, {65, 40}}}});
  expectError([&] { seg::grabCutPart(s.photo, onlyFg, {}, {}); }, ExitCode::DataErr, "no background");
  expectError([&] { seg::grabCutPart(s.photo, LabelMap(10, 10), {}, {}); }, ExitCode::DataErr, "differ in size");
  // Every pixel but the marks is foreground: GrabCut has too few background samples for its colour model.
  LabelMap tiny = onlyFg;
  tiny.set(0, 0, Label::Background);
  expectError([&] { seg::grabCutPart(s.photo, tiny, {}, {}); }, ExitCode::DataErr, "both foreground and background");
  seg::GrabCutOptions bad;
  bad.iterations = 0;
  const LabelMap ok = marks(120, 80, {{StrokeKind::Foreground, 3.0f, {{55, 40}, {65, 40}}},
                                      {StrokeKind::Background, 3.0f, {{2, 2}, {117, 2}}}});
  expectError([&] { seg::grabCutPart(s.photo, ok, {}, bad); }, ExitCode::Usage, "iterations");
  // A foreground stroke lying entirely on another part.
  Mask occ(120, 80, 255);
  expectError([&] { seg::grabCutPart(s.photo, ok, occ, {}); }, ExitCode::DataErr, "other parts");
}

TEST(GrabCut, CancelAndProgress) {
  const Scene s = discScene(300, 200, 150.0f, 100.0f, 60.0f);
  const LabelMap l = marks(300, 200, {{StrokeKind::Foreground, 3.0f, {{140, 100}, {160, 100}}},
                                      {StrokeKind::Background, 3.0f, {{5, 5}, {295, 5}}}});
  std::atomic<bool> cancel{true};
  expectError([&] { seg::grabCutPart(s.photo, l, {}, {}, &cancel); }, ExitCode::Cancelled, "cancelled");
  cancel = false;
  std::vector<float> seen;
  seg::grabCutPart(s.photo, l, {}, {}, &cancel, [&](float f) { seen.push_back(f); });
  ASSERT_FALSE(seen.empty());
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end()));
  EXPECT_FLOAT_EQ(seen.back(), 1.0f);
}

TEST(GrabCut, ProjectPartGetsMaskContourAndTexture) {
  const Scene s = discScene(200, 150, 100.0f, 75.0f, 40.0f);
  Project pr;
  pr.photo = s.photo;
  pr.part(Part::Body).strokes = {{StrokeKind::Foreground, 3.0f, {{90, 75}, {110, 75}}},
                                 {StrokeKind::Background, 3.0f, {{3, 3}, {196, 3}}}};
  seg::segmentProjectPart(pr, Part::Body, {});
  const PartState& b = pr.part(Part::Body);
  EXPECT_GE(iou(b.mask, s.truth), 0.97);
  ASSERT_EQ(b.texture.channels, 4);
  for (int y = 0; y < 150; ++y)
    for (int x = 0; x < 200; ++x) {
      const std::uint8_t* t = b.texture.at(x, y);
      ASSERT_EQ(t[3], b.mask.at(x, y) ? 255 : 0);
      if (b.mask.at(x, y)) {
        ASSERT_EQ(t[0], s.photo.at(x, y)[0]);
      }
    }
  EXPECT_GT(b.contour.size(), 100u);
  for (const glm::ivec2 p : b.contour) EXPECT_TRUE(b.mask.at(p.x, p.y));
  expectError([&] { seg::segmentProjectPart(pr, Part::Dorsal, {}); }, ExitCode::DataErr, "dorsal: no strokes");
}

}  // namespace
