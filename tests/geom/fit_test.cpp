// fish::fitBlendToMask with the CPU objective (no GL): known-weight recovery on the shared fish, a tail stub that must
// not stretch the body, saved = fitted at the photo's size and at 341x213 (the loft of the saved model rasterised by
// the CPU oracle), facing, chosen models and top-K, the one-hot guard, the paper's method on the simplex, the
// iterations-0 baseline, cancel and bad options.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "blend_test_util.h"
#include "geom/blend.h"
#include "geom/error.h"
#include "geom/fit.h"
#include "geom/mesh.h"
#include "support/fit_loo.h"
#include "support/test_support.h"

namespace fish {
namespace {

using test::codeOf;
using test::SynthFish;
using test::synthModel;

double l1(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
  return s;
}

std::vector<const CanonicalModel*> pointers(const std::vector<CanonicalModel>& models) {
  std::vector<const CanonicalModel*> p;
  for (const CanonicalModel& m : models) p.push_back(&m);
  return p;
}

// Four synthetic bodies of different shapes (blend_test_util.h).
const std::vector<CanonicalModel>& synthetic() {
  static const std::vector<CanonicalModel> m = {
      toCanonical(synthModel(SynthFish{})), toCanonical(synthModel(SynthFish{.exponent = 4.0})),
      toCanonical(synthModel(SynthFish{.egg = 0.7})), toCanonical(synthModel(SynthFish{.belly = 1.8}))};
  return m;
}

// The blend `w` of `models` placed by `p`, rasterised at width x height.
Mask drawBlend(const std::vector<const CanonicalModel*>& models, const std::vector<double>& w, const BodyPlacement& p,
               int width, int height) {
  std::vector<glm::dvec2> outline, placed;
  blendBodyOutline(makeBodyBlendBasis(models), w, true, outline);
  p.apply(outline, placed);
  return rasterizePolygon(placed, width, height);
}

BodyPlacement placement(bool headRight, double tilt, double length, double hs, glm::dvec2 tail) {
  BodyPlacement p;
  p.headRight = headRight;
  p.tiltDegrees = tilt;
  p.length = length;
  p.heightScale = hs;
  p.tail = tail;
  return p;
}

// The body silhouette of a saved model, as `fishmodel render --silhouette --body-only --size W x H` draws it: the
// loft projected into the photo frame, stretched to W x H, rasterised by the CPU oracle.
Mask bodySilhouette(const FishModel& m, int width, int height) {
  const MeshData mesh = bodyMesh(m);
  const glm::dvec2 s(double(width) / m.photoWidth, double(height) / m.photoHeight);
  std::vector<glm::dvec2> tris;
  for (const std::uint32_t i : mesh.indices) tris.push_back((worldToPhoto(m, glm::dvec3(mesh.positions[i])) + 0.5) * s);
  return rasterizeTriangles(tris, width, height);
}

// A target drawn from a known blend of 3, 4 and 5 of the shared fish, tilted, shifted and height-scaled: the weights
// come back within 0.05 (L1) and the silhouette within IoU 0.99 (the known-weight recovery).
TEST(FitTest, KnownWeightRecoveryOnSharedFish) {
  std::vector<CanonicalModel> models;
  for (const std::string& name : test::looFishNames()) models.push_back(test::buildSharedFish(name).canonical);
  const std::vector<const CanonicalModel*> ptrs = pointers(models);
  struct Case {
    std::vector<double> truth;
    BodyPlacement where;
  };
  const std::vector<Case> cases = {
      {{0.5, 0.0, 0.3, 0.0, 0.0, 0.2, 0.0}, placement(true, 3.0, 260.0, 1.0, {40.0, 120.0})},
      {{0.0, 0.4, 0.0, 0.3, 0.2, 0.0, 0.1}, placement(true, -4.0, 250.0, 1.1, {45.0, 100.0})},
      {{0.1, 0.25, 0.2, 0.0, 0.3, 0.15, 0.0}, placement(false, 2.0, 270.0, 0.95, {305.0, 110.0})},
  };
  for (const Case& c : cases) {
    const Mask target = drawBlend(ptrs, c.truth, c.where, 341, 213);
    CpuSilhouetteObjective objective(target);
    const BlendFitResult r = fitBlendToMask(ptrs, objective);
    std::printf("[ figures  ] known blend of %zu models: L1 %.4f, IoU %.4f, tilt %.2f (%.2f), height scale %.3f "
                "(%.3f), %lld evaluations\n",
                static_cast<std::size_t>(std::count_if(c.truth.begin(), c.truth.end(), [](double x) { return x > 0; })),
                l1(r.weights, c.truth), r.iou, r.placement.tiltDegrees, c.where.tiltDegrees, r.placement.heightScale,
                c.where.heightScale, static_cast<long long>(r.evaluations));
    EXPECT_EQ(r.headRight, c.where.headRight);
    EXPECT_LE(l1(r.weights, c.truth), 0.05);
    EXPECT_GE(r.iou, 0.99);
    EXPECT_NEAR(r.placement.tiltDegrees, c.where.tiltDegrees, 0.3);
  }
}

// A tail stub left in the body mask (a strip 10 % of the body long behind the tail): the fitted placement keeps the
// body's length and height, where mapping the bounding boxes would stretch the whole fish by the stub.
TEST(FitTest, TailStubDoesNotStretchTheBody) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const std::vector<double> w = {0.0, 0.0, 1.0, 0.0};
  const BodyPlacement truth = placement(true, 0.0, 240.0, 1.0, {70.0, 110.0});
  Mask target = drawBlend(ptrs, w, truth, 341, 213);
  for (int x = 46; x < 72; ++x)
    for (int y = 106; y < 114; ++y) target.set(x, y, true);
  CpuSilhouetteObjective objective(target);
  BlendFitOptions o;
  o.iterations = 0;  // the weights held: only the placement is fitted
  o.start = w;
  o.facing = Facing::Right;
  const BlendFitResult r = fitBlendToMask(ptrs, objective, o);
  std::vector<glm::dvec2> outline;
  blendBodyOutline(makeBodyBlendBasis(ptrs), w, true, outline);
  const std::optional<BodyPlacement> box = placementForBox(outline, maskBox(target), true);
  ASSERT_TRUE(box);
  std::printf("[ figures  ] tail stub: length %.1f (truth 240, box map %.1f), height scale %.3f (box map %.3f)\n",
              r.placement.length, box->length, r.placement.heightScale, box->heightScale);
  EXPECT_NEAR(r.placement.length, 240.0, 0.01 * 240.0);
  EXPECT_NEAR(r.placement.heightScale, 1.0, 0.02);
  EXPECT_NEAR(r.placement.tail.x, 70.0, 2.0);
  EXPECT_GT(std::abs(box->length - 240.0), 0.05 * 240.0) << "the stub should fool a bounding-box map";
}

// Saved = fitted: the loft of the model placeBlend saves, drawn at the photo's size and stretched to 341x213,
// against the target (resampled for the 341x213 fit) gives the IoU the fit reported, for both methods.
TEST(FitTest, SavedEqualsFittedAtAnySize) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const int W = 480, H = 260;
  const Mask photoMask = drawBlend(ptrs, {0.3, 0.1, 0.4, 0.2}, placement(true, 6.0, 330.0, 1.2, {70.0, 110.0}), W, H);
  for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper})
    for (const bool paperSize : {false, true}) {
      SCOPED_TRACE(std::string(fitMethodName(method)) + (paperSize ? " 341x213" : " photo size"));
      const Mask target = paperSize ? resampleMask(photoMask, 341, 213) : photoMask;
      CpuSilhouetteObjective objective(target);
      BlendFitOptions o;
      o.method = method;
      o.photoSize = {W, H};
      if (method == FitMethod::Paper) o.iterations = 40;
      const BlendFitResult r = fitBlendToMask(ptrs, objective, o);
      const FishModel saved = placeBlend(ptrs, r.weights, r.placement, W, H);
      EXPECT_EQ(saved.photoWidth, W);
      const double rendered = iou(bodySilhouette(saved, target.width, target.height), target);
      std::printf("[ figures  ] %s at %dx%d: IoU reported %.4f, saved model %.4f\n",
                  std::string(fitMethodName(method)).c_str(), target.width, target.height, r.iou, rendered);
      EXPECT_NEAR(rendered, r.iou, 0.005);
      EXPECT_GE(r.iou, 0.97);
    }
}

TEST(FitTest, FacingAutoLeftRight) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  for (const bool headRight : {true, false}) {
    SCOPED_TRACE(headRight);
    const Mask target = drawBlend(ptrs, {0.2, 0.5, 0.0, 0.3},
                                  placement(headRight, -3.0, 250.0, 1.0, {headRight ? 50.0 : 290.0, 100.0}), 341, 213);
    CpuSilhouetteObjective objective(target);
    const BlendFitResult a = fitBlendToMask(ptrs, objective);
    EXPECT_EQ(a.headRight, headRight);
    ASSERT_TRUE(a.errorLeft && a.errorRight);
    EXPECT_LT(headRight ? *a.errorRight : *a.errorLeft, headRight ? *a.errorLeft : *a.errorRight);
    EXPECT_EQ(a.errors.back(), headRight ? *a.errorRight : *a.errorLeft);
    BlendFitOptions o;
    o.facing = headRight ? Facing::Left : Facing::Right;  // the wrong one, forced
    const BlendFitResult f = fitBlendToMask(ptrs, objective, o);
    EXPECT_EQ(f.headRight, !headRight);
    EXPECT_EQ(f.errorLeft.has_value(), headRight);  // only the facing forced is fitted
    EXPECT_EQ(f.errorRight.has_value(), !headRight);
    EXPECT_GT(f.errors.back(), a.errors.back());
    EXPECT_LT(f.evaluations, a.evaluations);
  }
}

// The facing from a caudal mask: the end of the body's principal axis away from the caudal centroid, along a
// tilted body too (its axis, not the photo's x); nothing when the sizes differ, a mask is empty, or the caudal sits
// on the body's centroid along the axis.
TEST(FitTest, FacingFromCaudal) {
  auto ellipse = [](double cx, double cy, double a, double b, double deg, int w = 300, int h = 200) {
    Mask m(w, h);
    const double t = deg * 3.14159265358979 / 180.0, c = std::cos(t), s = std::sin(t);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double dx = x + 0.5 - cx, dy = y + 0.5 - cy, u = c * dx + s * dy, v = -s * dx + c * dy;
        m.set(x, y, u * u / (a * a) + v * v / (b * b) <= 1.0);
      }
    return m;
  };
  const Mask body = ellipse(150, 100, 100, 40, 0);
  EXPECT_EQ(facingFromCaudal(body, ellipse(35, 100, 15, 20, 0)), Facing::Right);
  EXPECT_EQ(facingFromCaudal(body, ellipse(265, 100, 15, 20, 0)), Facing::Left);
  // A body tilted 15 degrees (y down: its right end lower) with the caudal at its upper-left end; and one whose
  // caudal lies right of the centroid in x but behind it along the axis' normal only: the axis decides.
  const Mask tilted = ellipse(150, 100, 100, 35, 15);
  EXPECT_EQ(facingFromCaudal(tilted, ellipse(45, 72, 12, 12, 0)), Facing::Right);
  EXPECT_EQ(facingFromCaudal(tilted, ellipse(255, 128, 12, 12, 0)), Facing::Left);
  EXPECT_EQ(facingFromCaudal(body, Mask(300, 200)), std::nullopt);
  EXPECT_EQ(facingFromCaudal(Mask(300, 200), ellipse(35, 100, 15, 20, 0)), std::nullopt);
  EXPECT_EQ(facingFromCaudal(body, ellipse(35, 100, 15, 20, 0, 301, 200)), std::nullopt);
  EXPECT_EQ(facingFromCaudal(body, ellipse(150, 20, 10, 10, 0)), std::nullopt);  // above the centroid: no end
}

// Chosen models: the others keep weight 0. Top-K: only K fitted, the K best alone (aligned); a start weight's model
// is always among them.
TEST(FitTest, ChosenModelsAndTopK) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const Mask target = drawBlend(ptrs, {0.5, 0.0, 0.5, 0.0}, placement(true, 0.0, 250.0, 1.0, {50.0, 105.0}), 341, 213);
  CpuSilhouetteObjective objective(target);
  BlendFitOptions o;
  o.facing = Facing::Right;
  o.chosen = {3, 1};
  BlendFitResult r = fitBlendToMask(ptrs, objective, o);
  EXPECT_EQ(r.fitted, (std::vector<std::size_t>{1, 3}));
  EXPECT_EQ(r.weights[0], 0.0);
  EXPECT_EQ(r.weights[2], 0.0);
  EXPECT_NEAR(r.weights[1] + r.weights[3], 1.0, 1e-9);

  // E of each model alone, aligned (the baseline of iterations 0 from its one-hot start).
  std::vector<double> alone;
  for (std::size_t i = 0; i < ptrs.size(); ++i) {
    BlendFitOptions b;
    b.facing = Facing::Right;
    b.iterations = 0;
    b.start.assign(ptrs.size(), 0.0);
    b.start[i] = 1.0;
    alone.push_back(fitBlendToMask(ptrs, objective, b).errors.back());
  }
  o.chosen.clear();
  o.topK = 2;
  r = fitBlendToMask(ptrs, objective, o);
  ASSERT_EQ(r.fitted.size(), 2u);
  for (std::size_t i = 0; i < ptrs.size(); ++i) {
    const bool fitted = std::find(r.fitted.begin(), r.fitted.end(), i) != r.fitted.end();
    if (!fitted) {
      EXPECT_EQ(r.weights[i], 0.0) << i;
      for (const std::size_t k : r.fitted) EXPECT_LE(alone[k], alone[i]) << k << " fitted before " << i;
    }
  }
  // The truth's models are the two best alone, and their blend comes back.
  EXPECT_EQ(r.fitted, (std::vector<std::size_t>{0, 2}));
  EXPECT_GE(r.iou, 0.99);
  // A start weight on a model the top K would leave out keeps it in.
  const std::size_t worst = static_cast<std::size_t>(std::max_element(alone.begin(), alone.end()) - alone.begin());
  o.start.assign(ptrs.size(), 0.0);
  o.start[worst] = 1.0;
  r = fitBlendToMask(ptrs, objective, o);
  EXPECT_NE(std::find(r.fitted.begin(), r.fitted.end(), worst), r.fitted.end());
}

// The one-hot guard: a target no blend of the database resembles (a diamond) ends no worse than its best single model
// aligned, for both methods; a target that is one database model comes back as (nearly) that model.
TEST(FitTest, NeverWorseThanTheBestSingleModel) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const Mask diamond = rasterizePolygon({{40, 106}, {200, 20}, {300, 106}, {200, 190}}, 341, 213);
  CpuSilhouetteObjective objective(diamond);
  double bestAlone = 1e18;
  for (std::size_t i = 0; i < ptrs.size(); ++i) {
    BlendFitOptions b;
    b.iterations = 0;
    b.start.assign(ptrs.size(), 0.0);
    b.start[i] = 1.0;
    bestAlone = std::min(bestAlone, fitBlendToMask(ptrs, objective, b).errors.back());
  }
  for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
    BlendFitOptions o;
    o.method = method;
    const BlendFitResult r = fitBlendToMask(ptrs, objective, o);
    std::printf("[ figures  ] diamond, %s: E %.0f, best single model aligned %.0f, one-hot won: %s\n",
                std::string(fitMethodName(method)).c_str(), r.errors.back(), bestAlone, r.oneHotWon ? "yes" : "no");
    EXPECT_LE(r.errors.back(), bestAlone);
  }
  const Mask one = drawBlend(ptrs, {0.0, 1.0, 0.0, 0.0}, placement(true, 2.0, 250.0, 1.0, {50.0, 100.0}), 341, 213);
  CpuSilhouetteObjective oneObjective(one);
  const BlendFitResult r = fitBlendToMask(ptrs, oneObjective);
  EXPECT_GE(r.weights[1], 0.95);
  EXPECT_GE(r.iou, 0.995);
}

// The paper's method: never fails, its weights stay on the simplex (what the saved model blends), E goes down from
// the start, the facing known is the only one fitted; iterations 0 keeps the start weights exactly; cancel stops.
TEST(FitTest, PaperMethodBaselineAndCancel) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const Mask target = drawBlend(ptrs, {0.1, 0.6, 0.0, 0.3}, placement(true, 1.0, 250.0, 1.05, {50.0, 100.0}), 341, 213);
  CpuSilhouetteObjective objective(target);
  BlendFitOptions o;
  o.method = FitMethod::Paper;
  o.facing = Facing::Right;
  const BlendFitResult r = fitBlendToMask(ptrs, objective, o);
  double sum = 0.0;
  for (const double w : r.weights) {
    EXPECT_GE(w, 0.0);
    sum += w;
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
  EXPECT_LT(r.errors.back(), r.errors.front());
  EXPECT_GE(r.iou, 0.97);
  EXPECT_NO_THROW(placeBlend(ptrs, r.weights, r.placement, 341, 213));
  EXPECT_EQ(r.errors.size(), r.evaluationsAt.size());
  EXPECT_EQ(r.iterations + 1 + (r.oneHotWon ? 1 : 0), static_cast<int>(r.errors.size()));
  EXPECT_EQ(fitIterationBudget(o), kPaperIterations + 6);

  BlendFitOptions base;
  base.iterations = 0;
  base.start = {1.0, 3.0, 0.0, 0.0};
  const BlendFitResult b = fitBlendToMask(ptrs, objective, base);
  EXPECT_EQ(b.weights, (std::vector<double>{0.25, 0.75, 0.0, 0.0}));
  EXPECT_LE(b.errors.back(), b.errors.front());
  EXPECT_FALSE(b.oneHotWon);

  int calls = 0;
  o.callback = [&](int iteration, double, std::span<const double> w) {
    EXPECT_EQ(w.size(), ptrs.size());
    ++calls;
    return iteration < 10;
  };
  const BlendFitResult c = fitBlendToMask(ptrs, objective, o);
  EXPECT_TRUE(c.cancelled);
  EXPECT_EQ(calls, 10);
  EXPECT_EQ(c.iterations, 10);
}

TEST(FitTest, BadOptions) {
  const std::vector<const CanonicalModel*> ptrs = pointers(synthetic());
  const Mask target = drawBlend(ptrs, {0.25, 0.25, 0.25, 0.25}, placement(true, 0.0, 250.0, 1.0, {50, 100}), 341, 213);
  CpuSilhouetteObjective objective(target);
  auto code = [&](const BlendFitOptions& o) { return codeOf([&] { fitBlendToMask(ptrs, objective, o); }); };
  BlendFitOptions o;
  o.topK = 1;
  EXPECT_EQ(code(o), ExitCode::Usage);
  o.topK = kMaxTopK + 1;
  EXPECT_EQ(code(o), ExitCode::Usage);
  o = {};
  o.chosen = {1};
  EXPECT_EQ(code(o), ExitCode::Usage);  // fewer than 2
  o.chosen = {1, 1};
  EXPECT_EQ(code(o), ExitCode::Usage);
  o.chosen = {1, 9};
  EXPECT_EQ(code(o), ExitCode::Usage);
  o = {};
  o.start = {1.0, 0.0};
  EXPECT_EQ(code(o), ExitCode::Usage);
  o.start = {1.0, -1.0, 0.0, 0.0};
  EXPECT_EQ(code(o), ExitCode::DataErr);
  o.start = {1.0, std::nan(""), 0.0, 0.0};
  EXPECT_EQ(code(o), ExitCode::DataErr);
  o.start = {1.0, 0.0, 0.0, 0.0};
  o.chosen = {2, 3};
  EXPECT_EQ(code(o), ExitCode::DataErr);  // the start is 0 on every chosen model
  o = {};
  o.eps = 0.0;
  EXPECT_EQ(code(o), ExitCode::Usage);
  o = {};
  o.step = std::nan("");
  EXPECT_EQ(code(o), ExitCode::Usage);
  o = {};
  o.iterations = -2;
  EXPECT_EQ(code(o), ExitCode::Usage);
  o = {};
  o.photoSize = {-5, 10};
  EXPECT_EQ(code(o), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { fitBlendToMask({ptrs[0]}, objective); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([] { CpuSilhouetteObjective(Mask(10, 10)); }), ExitCode::DataErr);
  EXPECT_EQ(parseFacing("up"), std::nullopt);
  EXPECT_EQ(parseFacing("left"), Facing::Left);
  EXPECT_EQ(parseFitMethod("paper"), FitMethod::Paper);
  EXPECT_EQ(parseFitMethod("Paper"), std::nullopt);
}

}  // namespace
}  // namespace fish
