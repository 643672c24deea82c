// Optimisers: the paper's method on a smooth function, bad parameters, and known-weight recovery on the CPU
// silhouette objective (the oracle of the GPU evaluator), method (b) against method (a).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>

#include "blend_test_util.h"
#include "support/test_support.h"
#include "geom/blend.h"
#include "geom/error.h"
#include "geom/optimize.h"

namespace fish {
namespace {

using test::SynthFish;
using test::synthModel;

using test::codeOf;

double quadratic(std::span<const double> w) {
  const double c[3] = {0.2, 0.5, 0.3};
  double e = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) e += (i + 1.0) * (w[i] - c[i]) * (w[i] - c[i]);
  return 1000.0 * e;
}

TEST(PaperMethodTest, SmallStepDecreasesASmoothObjective) {
  const OptimizeResult r = paperGradientDescent(quadratic, {1.0 / 3, 1.0 / 3, 1.0 / 3}, 0.001, 0.0002, 50);
  ASSERT_EQ(r.errors.size(), 51u);
  EXPECT_EQ(r.iterations, 50);
  EXPECT_EQ(r.evaluations, 1 + 50 * 7);  // 2 N + 1 per iteration, then E of the last iterate
  for (std::size_t i = 1; i < r.errors.size(); ++i) EXPECT_LE(r.errors[i], r.errors[i - 1]) << i;
  EXPECT_LT(r.errors.back(), 1e-6 * r.errors.front());  // c is on the simplex: the optimum is reached
  EXPECT_EQ(r.error, r.errors[r.bestIteration]);
  // The paper's update along the simplex, one step by hand: dE/dw_i = 2000 (i + 1) (w_i - c_i) (central differences
  // are exact for a quadratic), minus its mean (the derivative along d_i = e_i - 1/3), times the step.
  const OptimizeResult one = paperGradientDescent(quadratic, {1.0 / 3, 1.0 / 3, 1.0 / 3}, 0.001, 0.0002, 1);
  const double g[3] = {2000 * 1 * (1.0 / 3 - 0.2), 2000 * 2 * (1.0 / 3 - 0.5), 2000 * 3 * (1.0 / 3 - 0.3)};
  const double mean = (g[0] + g[1] + g[2]) / 3.0;
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(one.weights[i], 1.0 / 3 - 0.0002 * (g[i] - mean), 1e-9) << i;
  EXPECT_NEAR(one.weights[0] + one.weights[1] + one.weights[2], 1.0, 1e-12);
  // Zero iterations: the start, projected onto the simplex.
  const OptimizeResult zero = paperGradientDescent(quadratic, {0.5, 0.5, 0.0}, 0.001, 0.0002, 0);
  EXPECT_EQ(zero.weights, (std::vector<double>{0.5, 0.5, 0.0}));
  EXPECT_EQ(zero.evaluations, 1);
  EXPECT_EQ(paperGradientDescent(quadratic, {2.0, 2.0, 0.0}, 0.001, 0.0002, 0).weights,
            (std::vector<double>{0.5, 0.5, 0.0}));
  // Cancel after 3 iterations.
  const OptimizeResult c = paperGradientDescent(quadratic, {1.0 / 3, 1.0 / 3, 1.0 / 3}, 0.001, 0.0002, 10,
                                                [](int it, double, std::span<const double>) { return it < 3; });
  EXPECT_TRUE(c.cancelled);
  EXPECT_EQ(c.iterations, 3);
}

// Steps that would leave w >= 0 are projected back (the weights always blend as an interpolation and sum to 1), a
// step too large to converge oscillates and the result is the best iterate, not the last one; the batch objective
// sees 2 N + 1 points per iteration.
TEST(PaperMethodTest, StaysOnTheSimplexAndKeepsTheBestIterate) {
  // Optimum outside the simplex (c_2 < 0): the constrained optimum has w_2 = 0.
  const Objective outside = [](std::span<const double> w) {
    const double c[3] = {0.7, 0.5, -0.2};
    double e = 0.0;
    for (std::size_t i = 0; i < 3; ++i) e += (w[i] - c[i]) * (w[i] - c[i]);
    return 1000.0 * e;
  };
  std::size_t batchSize = 0;
  int batches = 0;
  const BatchObjective counted = [&](std::span<const std::vector<double>> pts, std::span<double> out) {
    if (pts.size() > 1) batchSize = pts.size(), ++batches;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      double sum = 0.0;
      for (const double x : pts[i]) sum += x;
      EXPECT_NEAR(sum, 1.0, 1e-12) << "every probe keeps sum w = 1";
      out[i] = outside(pts[i]);
    }
  };
  const OptimizeResult r = paperGradientDescent(counted, {1.0 / 3, 1.0 / 3, 1.0 / 3}, 0.001, 0.0002, 100,
                                                [](int, double, std::span<const double> w) {
                                                  for (const double x : w) EXPECT_GE(x, 0.0);
                                                  return true;
                                                });
  EXPECT_EQ(batchSize, 7u);
  EXPECT_EQ(batches, 100);
  EXPECT_NEAR(r.weights[0], 0.6, 1e-6);  // projection of c onto the simplex
  EXPECT_NEAR(r.weights[1], 0.4, 1e-6);
  EXPECT_EQ(r.weights[2], 0.0);
  // A step 20 times too large: E goes up and down; the result is the lowest iterate.
  const OptimizeResult big = paperGradientDescent(quadratic, {0.6, 0.2, 0.2}, 0.001, 0.004, 30);
  const auto lowest = std::min_element(big.errors.begin(), big.errors.end());
  EXPECT_EQ(big.error, *lowest);
  EXPECT_EQ(big.bestIteration, lowest - big.errors.begin());
  EXPECT_EQ(quadratic(big.weights), big.error);
  bool wentUp = false;
  for (std::size_t i = 1; i < big.errors.size(); ++i) wentUp = wentUp || big.errors[i] > big.errors[i - 1];
  EXPECT_TRUE(wentUp) << "the oscillation this case is about";
}

TEST(OptimizerTest, BadParameters) {
  const std::vector<double> w = {0.5, 0.5};
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, w, 0.0, 1e-4, 5); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, w, -1.0, 1e-4, 5); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, w, 1e-3, 0.0, 5); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, w, 1e-3, std::nan(""), 5); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, w, 1e-3, 1e-4, -1); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { paperGradientDescent(quadratic, {}, 1e-3, 1e-4, 5); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { simplexDescent(quadratic, {}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { simplexDescent(quadratic, {std::nan(""), 1.0}); }), ExitCode::Usage);
  SimplexDescentOptions o;
  o.minProbe = 0.0;
  EXPECT_EQ(codeOf([&] { simplexDescent(quadratic, w, o); }), ExitCode::Usage);
}

TEST(OptimizerTest, SimplexProjection) {
  const std::vector<double> p = projectToSimplex(std::vector<double>{0.8, 0.6, -0.5});
  EXPECT_NEAR(p[0], 0.6, 1e-12);
  EXPECT_NEAR(p[1], 0.4, 1e-12);
  EXPECT_EQ(p[2], 0.0);
  const std::vector<double> q = projectToSimplex(std::vector<double>{0.25, 0.75});
  EXPECT_EQ(q, (std::vector<double>{0.25, 0.75}));
}

TEST(OptimizerTest, SimplexDescentOnSmoothObjective) {
  const OptimizeResult r = simplexDescent(quadratic, {1.0 / 3, 1.0 / 3, 1.0 / 3});
  for (std::size_t i = 1; i < r.errors.size(); ++i) EXPECT_LE(r.errors[i], r.errors[i - 1]);
  // The constrained optimum of the quadratic on the simplex is c itself (sum c = 1).
  EXPECT_NEAR(r.weights[0], 0.2, 0.01);
  EXPECT_NEAR(r.weights[1], 0.5, 0.01);
  EXPECT_NEAR(r.weights[2], 0.3, 0.01);
}

// A CPU objective for the optimisers alone: blended body outline -> the target's bounding box (a fixed map, so the
// weights have all to do; the fit's own placement is in geom/fit.h) -> XOR count against the target.
struct SilhouetteProblem {
  std::vector<CanonicalModel> models;
  BodyBlendBasis basis;
  XorTarget target;
  Mask targetMask;
  bool headRight = true;
  mutable std::vector<glm::dvec2> outline, placed;

  double operator()(std::span<const double> w) const {
    blendBodyOutline(basis, w, true, outline);
    placeInBox(outline, target.box, headRight, placed);
    return static_cast<double>(cpuSilhouetteXor(placed, target));
  }
  Mask render(std::span<const double> w) const {
    blendBodyOutline(basis, w, true, outline);
    placeInBox(outline, target.box, headRight, placed);
    return rasterizePolygon(placed, target.width, target.height);
  }
};

SilhouetteProblem makeProblem(const std::vector<double>& truth) {
  SilhouetteProblem p;
  p.models.push_back(toCanonical(synthModel(SynthFish{})));
  p.models.push_back(toCanonical(synthModel(SynthFish{.exponent = 4.0})));
  p.models.push_back(toCanonical(synthModel(SynthFish{.egg = 0.7})));
  p.models.push_back(toCanonical(synthModel(SynthFish{.belly = 1.8})));
  std::vector<const CanonicalModel*> ptrs;
  for (const CanonicalModel& m : p.models) ptrs.push_back(&m);
  p.basis = makeBodyBlendBasis(ptrs);
  // The paper's mask size; the target rendered from the known weights into a box.
  std::vector<glm::dvec2> o, r;
  blendBodyOutline(p.basis, truth, true, o);
  placeInBox(o, RasterBox{30, 40, 310, 170}, true, r);
  p.targetMask = rasterizePolygon(r, 341, 213);
  p.target = makeXorTarget(p.targetMask);
  return p;
}

double l1(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += std::abs(a[i] - b[i]);
  return s;
}

TEST(OptimizerTest, KnownWeightRecoveryAndPaperComparison) {
  const std::vector<double> truth = {0.1, 0.4, 0.35, 0.15};
  const SilhouetteProblem p = makeProblem(truth);
  const Objective E = [&](std::span<const double> w) { return p(w); };
  EXPECT_EQ(E(truth), 0.0);
  const std::vector<double> uniform(4, 0.25);

  const OptimizeResult b = simplexDescent(E, uniform);
  const double iouB = iou(p.render(b.weights), p.targetMask);
  // Paper setting (eps 0.001, t 0.00002) with the same number of iterations as the paper used.
  const OptimizeResult a = paperGradientDescent(E, uniform, 0.001, 0.00002, 315);
  std::printf("[ figures  ] start E %.0f | paper (a): final E %.0f, %lld evaluations, L1 %.4f | simplex (b): "
              "final E %.0f, %lld evaluations, %d iterations, L1 %.4f, IoU %.5f\n",
              a.errors.front(), a.errors.back(), static_cast<long long>(a.evaluations), l1(a.weights, truth),
              b.errors.back(), static_cast<long long>(b.evaluations), b.iterations, l1(b.weights, truth), iouB);
  std::printf("[ figures  ] weights (b): %.4f %.4f %.4f %.4f\n", b.weights[0], b.weights[1], b.weights[2],
              b.weights[3]);
  EXPECT_LE(l1(b.weights, truth), 0.05);
  EXPECT_GE(iouB, 0.99);
  EXPECT_LT(b.errors.back(), a.errors.back());
  EXPECT_LT(b.evaluations, a.evaluations);
  for (std::size_t i = 1; i < b.errors.size(); ++i) EXPECT_LE(b.errors[i], b.errors[i - 1]);
}

TEST(PaperMethodTest, SmallStepDecreasesTheSilhouetteError) {
  const SilhouetteProblem p = makeProblem({0.1, 0.4, 0.35, 0.15});
  // The XOR count is a staircase, so its central differences are noisy: a small step descends (the paper's step,
  // 2e-5, overshoots on this smaller body and oscillates, see the figures of the comparison test).
  const OptimizeResult a =
      paperGradientDescent([&](std::span<const double> w) { return p(w); }, {0.25, 0.25, 0.25, 0.25}, 0.001, 2e-6, 10);
  std::printf("[ figures  ] paper method, step 2e-6: ");
  for (std::size_t i = 1; i < a.errors.size(); ++i) std::printf("%.0f ", a.errors[i]);
  std::printf("<- E per iteration from %.0f\n", a.errors[0]);
  for (std::size_t i = 1; i < a.errors.size(); ++i) EXPECT_LE(a.errors[i], a.errors[i - 1]) << i;
  EXPECT_LT(a.errors.back(), 0.8 * a.errors.front());
}

TEST(OptimizerTest, RecoveryFromOtherWeights) {
  for (const std::vector<double>& truth :
       {std::vector<double>{0.7, 0.0, 0.0, 0.3}, std::vector<double>{0.0, 0.5, 0.5, 0.0}}) {
    const SilhouetteProblem p = makeProblem(truth);
    const OptimizeResult b = simplexDescent([&](std::span<const double> w) { return p(w); }, {0.25, 0.25, 0.25, 0.25});
    std::printf("[ figures  ] truth %.2f %.2f %.2f %.2f -> %.4f %.4f %.4f %.4f, E %.0f, %lld evaluations\n", truth[0],
                truth[1], truth[2], truth[3], b.weights[0], b.weights[1], b.weights[2], b.weights[3],
                b.errors.back(), static_cast<long long>(b.evaluations));
    EXPECT_LE(l1(b.weights, truth), 0.05);
    EXPECT_GE(iou(p.render(b.weights), p.targetMask), 0.99);
  }
}

// The paper's setting: 11 database models, a 341x213 mask, eps 0.001, t 0.00002, 315 iterations, uniform start.
TEST(OptimizerTest, PaperSettingElevenModels) {
  SilhouetteProblem p;
  const SynthFish shapes[11] = {SynthFish{},
                                SynthFish{.exponent = 3.0},
                                SynthFish{.exponent = 5.0},
                                SynthFish{.egg = 0.4},
                                SynthFish{.egg = 0.8},
                                SynthFish{.egg = -0.3},
                                SynthFish{.belly = 1.5},
                                SynthFish{.belly = 0.7},
                                SynthFish{.exponent = 3.0, .egg = 0.5},
                                SynthFish{.exponent = 1.6, .belly = 1.3},
                                SynthFish{.egg = 0.3, .belly = 1.6, .headRight = false}};
  for (const SynthFish& f : shapes) p.models.push_back(toCanonical(synthModel(f)));
  std::vector<const CanonicalModel*> ptrs;
  for (const CanonicalModel& m : p.models) ptrs.push_back(&m);
  p.basis = makeBodyBlendBasis(ptrs);
  const std::vector<double> truth = {0.0, 0.25, 0.0, 0.0, 0.3, 0.0, 0.15, 0.0, 0.0, 0.3, 0.0};
  std::vector<glm::dvec2> o, r;
  blendBodyOutline(p.basis, truth, true, o);
  placeInBox(o, RasterBox{30, 40, 310, 170}, true, r);
  p.targetMask = rasterizePolygon(r, 341, 213);
  p.target = makeXorTarget(p.targetMask);
  const Objective E = [&](std::span<const double> w) { return p(w); };
  const std::vector<double> uniform(11, 1.0 / 11);
  const auto t0 = std::chrono::steady_clock::now();
  const OptimizeResult a = paperGradientDescent(E, uniform, 0.001, 0.00002, 315);
  const auto t1 = std::chrono::steady_clock::now();
  const OptimizeResult b = simplexDescent(E, uniform);
  const auto t2 = std::chrono::steady_clock::now();
  const double sa = std::chrono::duration<double>(t1 - t0).count(), sb = std::chrono::duration<double>(t2 - t1).count();
  std::printf("[ figures  ] CPU objective (proxy outline + scanline XOR): paper (a) %.3f s (%.1f us per E), "
              "simplex (b) %.3f s\n", sa, 1e6 * sa / static_cast<double>(a.evaluations), sb);
  // Evaluations (b) needed to reach (a)'s final E.
  std::int64_t toReach = -1;
  {
    std::int64_t count = 0;
    const Objective counted = [&](std::span<const double> w) {
      ++count;
      return E(w);
    };
    simplexDescent(counted, uniform, {}, [&](int, double e, std::span<const double>) {
      if (e <= a.errors.back()) {
        toReach = count;
        return false;
      }
      return true;
    });
  }
  std::printf("[ figures  ] 11 models, 341x213: start E %.0f | paper (a): E %.0f after %lld evaluations | "
              "simplex (b): E %.0f after %lld evaluations (%d iterations), reached (a)'s E after %lld; "
              "IoU (a) %.4f (b) %.4f, L1 (b) %.4f\n",
              a.errors.front(), a.errors.back(), static_cast<long long>(a.evaluations), b.errors.back(),
              static_cast<long long>(b.evaluations), b.iterations, static_cast<long long>(toReach),
              iou(p.render(a.weights), p.targetMask), iou(p.render(b.weights), p.targetMask), l1(b.weights, truth));
  EXPECT_LT(b.errors.back(), a.errors.back());
  EXPECT_LT(b.evaluations, a.evaluations);
  EXPECT_GE(iou(p.render(b.weights), p.targetMask), 0.99);
}

}  // namespace
}  // namespace fish
