#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "geom/contour.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "geom/spline.h"
#include "model_test_util.h"

using namespace fish;

namespace {

constexpr double kPi = std::numbers::pi;

// Half extents of a curve along x and y, from dense samples.
glm::dvec2 radii(const ClosedBSpline& s) {
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const glm::dvec2 p : s.sample(4096)) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return 0.5 * (hi - lo);
}

TEST(ClosedBSpline, EvalAtKnotsAndDerivatives) {
  ClosedBSpline s{{{0, 0}, {10, 0}, {10, 10}, {0, 10}, {-5, 5}}};
  for (int j = 0; j < 5; ++j) {
    const int n = 5;
    const glm::dvec2 expect = (s.control[(j + n - 1) % n] + 4.0 * s.control[j] + s.control[(j + 1) % n]) / 6.0;
    const glm::dvec2 got = s.eval(static_cast<double>(j) / n);
    EXPECT_NEAR(got.x, expect.x, 1e-12);
    EXPECT_NEAR(got.y, expect.y, 1e-12);
  }
  // Periodic: t and t + 1, t - 1 agree.
  EXPECT_NEAR(s.eval(0.37).x, s.eval(1.37).x, 1e-9);
  EXPECT_NEAR(s.eval(0.37).y, s.eval(-0.63).y, 1e-9);
  // Derivatives against central differences, including across span boundaries (C2).
  for (double t : {0.0, 0.1, 0.2, 0.55, 0.999}) {
    const double h = 1e-6;
    const glm::dvec2 fd = (s.eval(t + h) - s.eval(t - h)) / (2 * h);
    const glm::dvec2 d = s.derivative(t);
    EXPECT_NEAR(d.x, fd.x, 1e-4 * (1 + std::abs(d.x)));
    EXPECT_NEAR(d.y, fd.y, 1e-4 * (1 + std::abs(d.y)));
    const glm::dvec2 fd2 = (s.derivative(t + h) - s.derivative(t - h)) / (2 * h);
    const glm::dvec2 d2 = s.secondDerivative(t);
    EXPECT_NEAR(d2.x, fd2.x, 1e-3 * (1 + std::abs(d2.x)));
    EXPECT_NEAR(d2.y, fd2.y, 1e-3 * (1 + std::abs(d2.y)));
  }
  const auto pts = s.sample(10);
  ASSERT_EQ(pts.size(), 10u);
  EXPECT_NEAR(pts[3].x, s.eval(0.3).x, 1e-12);
}

// The sampled ellipse (a = 120, b = 45 px) on its integer-rounded boundary: the fit recovers the radii.
TEST(FitClosedBSpline, EllipseRadiiWithinHalfPixel) {
  const double a = 120, b = 45, cx = 300.3, cy = 200.7;
  std::vector<glm::dvec2> pts;
  const int n = 2000;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    const glm::dvec2 p(std::round(cx + a * std::cos(t)), std::round(cy + b * std::sin(t)));
    if (pts.empty() || (p != pts.back() && p != pts.front())) pts.push_back(p);
  }
  for (int N : {16, 32}) {
    const SplineFitResult fit = fitClosedBSpline(pts, N, 3);
    const glm::dvec2 r = radii(fit.spline);
    EXPECT_NEAR(r.x, a, 0.5) << "N=" << N;
    EXPECT_NEAR(r.y, b, 0.5) << "N=" << N;
    EXPECT_LT(fit.meanError, 0.5) << "N=" << N;
    EXPECT_LT(fit.maxError, 1.0) << "N=" << N;
    EXPECT_FALSE(selfIntersects(fit.spline));
    // The reported errors are distances to the curve.
    double mx = 0;
    for (const glm::dvec2 p : pts) mx = std::max(mx, distanceToCurve(fit.spline, p));
    EXPECT_NEAR(fit.maxError, mx, 0.05);
  }
}

// A circle's traced pixel contour (boundary pixel centres), then through outlinePointsFromContour (pixel edges).
TEST(FitClosedBSpline, CirclePixelContour) {
  const double R = 50, c = 80;
  const Mask m = test::ellipseMask(161, 161, c, c, R, R);
  const Contour contour = traceOuterContour(m);
  std::vector<glm::dvec2> pts(contour.begin(), contour.end());
  double meanR = 0;
  for (const glm::dvec2 p : pts) meanR += glm::length(p - glm::dvec2(c));
  meanR /= pts.size();
  const SplineFitResult fit = fitClosedBSpline(pts, 24, 3);
  EXPECT_LT(fit.meanError, 0.5);
  EXPECT_LT(fit.maxError, 1.0);
  double lo = 1e9, hi = 0;
  for (const glm::dvec2 p : fit.spline.sample(1000)) {
    lo = std::min(lo, glm::length(p - glm::dvec2(c)));
    hi = std::max(hi, glm::length(p - glm::dvec2(c)));
  }
  EXPECT_NEAR(lo, meanR, 0.6);
  EXPECT_NEAR(hi, meanR, 0.6);
  // Outward half-pixel offset: the curve follows the mask's edge (radius R, up to the digitisation).
  const SplineFitResult edge = fitClosedBSpline(outlinePointsFromContour(contour), 24, 3);
  double mean = 0;
  const auto smp = edge.spline.sample(1000);
  for (const glm::dvec2 p : smp) mean += glm::length(p - glm::dvec2(c));
  mean /= smp.size();
  EXPECT_NEAR(mean, R, 0.3);
}

TEST(FitClosedBSpline, ManyPointsManyControlPoints) {
  // 10k points, N = 256 (the upper end of the parameters) still fits a wobbly curve well.
  std::vector<glm::dvec2> pts;
  const int n = 10000;
  for (int i = 0; i < n; ++i) {
    const double t = 2 * kPi * i / n;
    const double r = 1000 + 60 * std::sin(7 * t) + 30 * std::cos(13 * t);
    pts.push_back({r * std::cos(t), r * std::sin(t)});
  }
  const SplineFitResult fit = fitClosedBSpline(pts, 256, 3);
  EXPECT_LT(fit.maxError, 0.05);
}

TEST(FitClosedBSpline, RejectsBadInput) {
  std::vector<glm::dvec2> few(7, glm::dvec2(1, 1));
  try {
    fitClosedBSpline(few, 8);
    FAIL();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr);
  }
  std::vector<glm::dvec2> same(50, glm::dvec2(3, 3));
  EXPECT_THROW(fitClosedBSpline(same, 8), Error);
  std::vector<glm::dvec2> ok;
  for (int i = 0; i < 50; ++i) ok.push_back({std::cos(i * 0.1257), std::sin(i * 0.1257)});
  EXPECT_THROW(fitClosedBSpline(ok, 2), Error);
  ok[3].x = std::nan("");
  EXPECT_THROW(fitClosedBSpline(ok, 8), Error);
}

TEST(SelfIntersects, FigureEightAndConvex) {
  ClosedBSpline eight{{{0, 0}, {10, 10}, {20, 0}, {10, -10}, {0, 0}, {-10, 10}, {-20, 0}, {-10, -10}}};
  // Control polygon of a figure eight: 0 -> up-right lobe -> back through 0 -> left lobe, crossing at the origin.
  ClosedBSpline fig{{{10, 10}, {20, 0}, {10, -10}, {-10, 10}, {-20, 0}, {-10, -10}}};
  EXPECT_TRUE(selfIntersects(fig));
  ClosedBSpline square{{{0, 0}, {10, 0}, {10, 10}, {0, 10}}};
  EXPECT_FALSE(selfIntersects(square));
  EXPECT_FALSE(polygonSelfIntersects({{0, 0}, {1, 0}, {1, 1}, {0, 1}}));
  EXPECT_TRUE(polygonSelfIntersects({{0, 0}, {1, 1}, {1, 0}, {0, 1}}));  // bow tie
  (void)eight;
}

TEST(DistanceToCurve, Circle) {
  ClosedBSpline s = ellipseSection(100, 100, 16);
  EXPECT_NEAR(distanceToCurve(s, {0, 0}), 100, 0.1);
  EXPECT_NEAR(distanceToCurve(s, {150, 0}), 50, 0.1);
  EXPECT_NEAR(distanceToCurve(s, {0, -130}), 30, 0.1);
}

}  // namespace
