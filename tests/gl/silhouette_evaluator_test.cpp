// gl::SilhouetteEvaluator against a CPU rasterizer of the same triangles (pixel-centre rule), the three XOR counting
// paths and the batch (polygonErrors) against each other, gl::GpuSilhouetteObjective against geom's CPU objective,
// the fit on the GPU recovering a known blend and placement, bad input and GL state restoration.
#include "gl/silhouette_evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "geom/blend.h"
#include "geom/error.h"
#include "geom/fit.h"
#include "support/test_support.h"
#include "gl_test_context.h"
#include "synthetic_fish.h"

namespace fish::gl {
namespace {

using test::GlTest;

// Pixel budget of the oracle comparison: a pixel may differ from the CPU rasterizer only when its centre lies within
// kAmbiguousPx of a triangle edge. llvmpipe (Mesa 22) snaps vertices to 1/256 px (8 sub-pixel bits) and breaks ties
// on an edge by its top-left rule, which the oracle does not copy; 1/64 px is four snapping steps.
constexpr double kAmbiguousPx = 1.0 / 64.0;

struct Oracle {
  Mask mask;
  Mask ambiguous;  // 255 where the centre is within kAmbiguousPx of an edge
};

double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
  const glm::dvec2 ab = b - a;
  const double len2 = glm::dot(ab, ab);
  const double t = len2 > 0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
  const glm::dvec2 d = p - (a + t * ab);
  return std::sqrt(glm::dot(d, d));
}

// Pixel (c, r) is inside when its centre (c + 0.5, r + 0.5) is inside any triangle
// (either winding; edge functions in double precision).
Oracle rasterize(const std::vector<glm::vec2>& pos, const std::vector<std::uint32_t>& idx, int w, int h) {
  Oracle o{Mask(w, h), Mask(w, h)};
  for (std::size_t t = 0; t + 2 < idx.size(); t += 3) {
    const glm::dvec2 a(pos[idx[t]]), b(pos[idx[t + 1]]), c(pos[idx[t + 2]]);
    auto edge = [](glm::dvec2 p, glm::dvec2 q, glm::dvec2 x) {
      return (q.x - p.x) * (x.y - p.y) - (q.y - p.y) * (x.x - p.x);
    };
    const double area = edge(a, b, c);
    const int x0 = std::max(0, int(std::floor(std::min({a.x, b.x, c.x}))) - 1);
    const int x1 = std::min(w - 1, int(std::ceil(std::max({a.x, b.x, c.x}))) + 1);
    const int y0 = std::max(0, int(std::floor(std::min({a.y, b.y, c.y}))) - 1);
    const int y1 = std::min(h - 1, int(std::ceil(std::max({a.y, b.y, c.y}))) + 1);
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const glm::dvec2 p(x + 0.5, y + 0.5);
        const double da = std::min({segmentDistance(p, a, b), segmentDistance(p, b, c), segmentDistance(p, c, a)});
        if (da < kAmbiguousPx) o.ambiguous.set(x, y, true);
        if (area == 0.0) continue;
        const double e0 = edge(a, b, p) * area, e1 = edge(b, c, p) * area, e2 = edge(c, a, p) * area;
        if (e0 > 0 && e1 > 0 && e2 > 0) o.mask.set(x, y, true);
      }
  }
  return o;
}

std::uint64_t xorPixels(const Mask& a, const Mask& b) {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) n += (a.data[i] != 0) != (b.data[i] != 0);
  return n;
}

// A random star-shaped polygon around `centre` (n points, radii in [rMin, rMax]), fan-triangulated from the centre:
// the union of its triangles is the polygon.
struct Polygon {
  std::vector<glm::vec2> positions;
  std::vector<std::uint32_t> indices;
};
Polygon starPolygon(std::mt19937& rng, glm::vec2 centre, int n, float rMin, float rMax) {
  std::uniform_real_distribution<float> r(rMin, rMax), jitter(-0.3f, 0.3f);
  Polygon p;
  p.positions.push_back(centre);
  for (int i = 0; i < n; ++i) {
    const float a = (float(i) + 0.5f + jitter(rng)) * 2.0f * std::numbers::pi_v<float> / float(n);
    const float radius = r(rng);
    p.positions.push_back(centre + radius * glm::vec2(std::cos(a), std::sin(a)));
  }
  for (int i = 0; i < n; ++i) {
    p.indices.push_back(0);
    p.indices.push_back(std::uint32_t(1 + i));
    p.indices.push_back(std::uint32_t(1 + (i + 1) % n));
  }
  return p;
}

class SilhouetteEvaluatorTest : public GlTest {};

// An affine map of a polygon's positions (scale, then offset), as the tests place their shapes.
Polygon mapped(const Polygon& p, glm::dvec2 scale, glm::dvec2 offset) {
  Polygon q = p;
  for (glm::vec2& v : q.positions) v = glm::vec2(glm::dvec2(v) * scale + offset);
  return q;
}

TEST_F(SilhouetteEvaluatorTest, MatchesCpuRasterizerAndPathsAgree) {
  std::mt19937 rng(12345);
  const std::vector<glm::ivec2> sizes = {{341, 213}, {64, 48}, {1, 1}, {200, 37}, {17, 301}};
  int cases = 0;
  for (const glm::ivec2 size : sizes) {
    for (int rep = 0; rep < 6; ++rep) {
      // Target: another star polygon rasterized by the oracle (pixel frame), never empty.
      const glm::vec2 c(size.x * 0.5f, size.y * 0.5f);
      const float r = 0.45f * float(std::min(size.x, size.y)) + 0.5f;
      const Polygon t = starPolygon(rng, c, 12, 0.4f * r, r);
      Mask target = rasterize(t.positions, t.indices, size.x, size.y).mask;
      target.set(size.x / 2, size.y / 2, true);

      const Polygon p = starPolygon(rng, {0.0f, 0.0f}, 5 + rep * 7, 0.3f, 1.0f);
      SilhouetteEvaluator eval(target, CountPath::Readback);
      // Placements near the target and reaching outside the frame (mirrored and flipped too).
      std::vector<std::pair<glm::dvec2, glm::dvec2>> placements = {
          {{0.4 * size.x, (rep % 2 ? -0.4 : 0.4) * size.y}, {0.5 * size.x, 0.5 * size.y}}};
      std::uniform_real_distribution<double> sc(0.2 * size.x, 1.5 * size.x), o(-0.3 * size.x, 1.3 * size.x);
      for (int k = 0; k < 3; ++k)
        placements.push_back({{(rep % 3 == 0 ? -1.0 : 1.0) * sc(rng), -sc(rng) * size.y / size.x},
                              {o(rng), o(rng) * size.y / size.x}});
      for (std::size_t k = 0; k < placements.size(); ++k) {
        SCOPED_TRACE(testing::Message() << size.x << "x" << size.y << " rep " << rep << " placement " << k);
        const Polygon q = mapped(p, placements[k].first, placements[k].second);
        const Oracle oracle = rasterize(q.positions, q.indices, size.x, size.y);
        const Mask gpu = eval.render(q.positions, q.indices);
        std::size_t outsideBudget = 0, differing = 0, budget = 0;
        for (std::size_t i = 0; i < gpu.data.size(); ++i) {
          budget += oracle.ambiguous.data[i] != 0;
          if (gpu.data[i] == oracle.mask.data[i]) continue;
          ++differing;
          outsideBudget += oracle.ambiguous.data[i] == 0;
        }
        EXPECT_EQ(outsideBudget, 0u) << differing << " pixels differ, budget " << budget;

        std::uint64_t counts[3];
        for (CountPath path : {CountPath::Readback, CountPath::OcclusionQuery, CountPath::Compute}) {
          eval.setCountPath(path);
          counts[int(path)] = eval.error(q.positions, q.indices);
        }
        // Exactly the XOR of the rendered mask, on every path.
        EXPECT_EQ(counts[0], xorPixels(gpu, target));
        EXPECT_EQ(counts[1], counts[0]) << "occlusion query path";
        EXPECT_EQ(counts[2], counts[0]) << "compute path";
        // Against the oracle: within the ambiguous pixels.
        const std::uint64_t cpu = xorPixels(oracle.mask, target);
        EXPECT_LE(std::max(counts[0], cpu) - std::min(counts[0], cpu), budget);
        ++cases;
      }
      EXPECT_EQ(glGetError(), GLenum(GL_NO_ERROR));
    }
  }
  EXPECT_EQ(cases, 5 * 6 * 4);
}

// The batch: a star polygon (simple, star-shaped from its centre, so its even-odd interior is the union of its fan)
// and perturbed copies of it (the probes of an iteration), and far-away ones (large quads), counted together equal
// each one drawn alone as its fan, and the group boundary (more than 32) changes nothing.
TEST_F(SilhouetteEvaluatorTest, BatchEqualsOneAtATime) {
  std::mt19937 rng(99);
  std::normal_distribution<float> jitter(0.0f, 0.3f);
  for (const glm::ivec2 size : {glm::ivec2(341, 213), glm::ivec2(90, 250)}) {
    const Polygon t = starPolygon(rng, glm::vec2(size) * 0.5f, 16, 0.2f * size.x, 0.4f * size.y);
    const Mask target = rasterize(t.positions, t.indices, size.x, size.y).mask;
    SilhouetteEvaluator eval(target);
    const Polygon base = starPolygon(rng, glm::vec2(size) * 0.5f, 40, 0.15f * size.x, 0.45f * size.y);
    std::vector<Polygon> polys = {base};
    for (int k = 0; k < 40; ++k) {
      Polygon q = base;
      if (k < 30) {  // nearby probes: every vertex moved a little
        const float amount = 0.1f * float(k % 10);
        for (std::size_t i = 1; i < q.positions.size(); ++i)
          q.positions[i] += amount * glm::vec2(jitter(rng), jitter(rng));
      } else {  // far ones: scaled about the centre by up to 30 % and shifted by up to 40 px (still simple)
        const glm::vec2 centre = q.positions[0], shift(4.0f * float(k - 30), -3.0f * float(k - 33));
        for (glm::vec2& v : q.positions) v = centre + shift + (1.0f + 0.03f * float(k - 30)) * (v - centre);
      }
      polys.push_back(q);
    }
    std::vector<std::span<const glm::vec2>> rings;
    for (const Polygon& q : polys) rings.push_back(std::span<const glm::vec2>(q.positions).subspan(1));  // no centre
    std::vector<std::uint64_t> batch(rings.size());
    const std::uint64_t before = eval.evaluations();
    eval.polygonErrors(rings, batch);
    EXPECT_EQ(eval.evaluations() - before, rings.size());
    for (std::size_t k = 0; k < polys.size(); ++k) {
      SCOPED_TRACE(k);
      // A spike through the frame edge is still a simple polygon, star-shaped from the centre.
      EXPECT_EQ(batch[k], eval.error(polys[k].positions, polys[k].indices));
    }
    // One polygon alone through the batch path.
    std::uint64_t one = 0;
    eval.polygonErrors(std::span<const std::span<const glm::vec2>>(&rings[7], 1), std::span<std::uint64_t>(&one, 1));
    EXPECT_EQ(one, batch[7]);
  }
}

// Three synthetic fish of different shapes in the canonical layout (built once).
const std::vector<CanonicalModel>& threeSyntheticModels() {
  static const std::vector<CanonicalModel> models = {
      toCanonical(fish::test::buildSyntheticFish({0.35, 0.6, 0.12, 0.0})),
      toCanonical(fish::test::buildSyntheticFish({0.25, 0.4, 0.3, 0.2})),
      toCanonical(fish::test::buildSyntheticFish({0.45, 0.7, 0.08, -0.15}))};
  return models;
}

// Placed blended body outlines (the fit's hot path) through GpuSilhouetteObjective against geom's
// CpuSilhouetteObjective of the same outlines: every differing pixel of the renders has its centre within
// kAmbiguousPx of an outline edge, E alone, E in a batch and the CPU E agree within those pixels, and the batch
// equals one at a time.
TEST_F(SilhouetteEvaluatorTest, BlendedOutlineMatchesGeomRasterizer) {
  const std::vector<CanonicalModel>& models = threeSyntheticModels();
  const std::vector<const CanonicalModel*> ptrs = {&models[0], &models[1], &models[2]};
  const BodyBlendBasis basis = makeBodyBlendBasis(ptrs);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Mask target = fish::test::fishMask({0.3, 0.5, 0.15, 0.05}, 341, 213);
  GpuSilhouetteObjective gpu(target);
  CpuSilhouetteObjective cpu(target);
  std::vector<std::vector<glm::dvec2>> outlines;
  for (int rep = 0; rep < 16; ++rep) {
    const std::vector<double> w = {u(rng), u(rng), u(rng) + 0.1};
    std::vector<glm::dvec2> outline, placed;
    blendBodyOutline(basis, w, true, outline);
    BodyPlacement p;
    p.headRight = rep % 2 == 0;
    p.tiltDegrees = rep < 8 ? 0.0 : 2.5 * (rep - 11.5);
    p.length = 200.0 + 5.0 * rep;
    p.heightScale = 0.9 + 0.02 * rep;
    p.tail = p.headRight ? glm::dvec2(60.0 + rep, 110.0) : glm::dvec2(280.0 - rep, 105.0);
    p.apply(outline, placed);
    outlines.push_back(placed);
  }
  std::vector<double> batched(outlines.size()), alone(outlines.size()), oracle(outlines.size());
  gpu.errors(outlines, batched);
  cpu.errors(outlines, oracle);
  gpu.setBatched(false);
  gpu.errors(outlines, alone);
  for (std::size_t k = 0; k < outlines.size(); ++k) {
    SCOPED_TRACE(k);
    const std::vector<glm::dvec2>& raster = outlines[k];
    const Mask c = cpu.render(raster), g = gpu.render(raster);
    std::size_t outside = 0, differing = 0;
    for (int y = 0; y < g.height; ++y)
      for (int x = 0; x < g.width; ++x) {
        if (g.at(x, y) == c.at(x, y)) continue;
        ++differing;
        double d = 1e9;
        for (std::size_t i = 0; i < raster.size(); ++i)
          d = std::min(d, segmentDistance({x + 0.5, y + 0.5}, raster[i], raster[(i + 1) % raster.size()]));
        outside += d >= kAmbiguousPx;
      }
    EXPECT_EQ(outside, 0u) << differing << " pixels differ";
    EXPECT_EQ(alone[k], double(xorPixels(g, target)));
    EXPECT_EQ(oracle[k], double(xorPixels(c, target)));
    EXPECT_LE(std::abs(alone[k] - oracle[k]), double(differing));
    EXPECT_LE(std::abs(batched[k] - oracle[k]), double(differing));
  }
  // The probes of one paper iteration (weights +- 0.001 along the simplex, moment-placed as the fit places them):
  // the batch, whose quads mostly cover no pixel centre and are skipped, equals one at a time exactly.
  for (const bool right : {true, false}) {
    std::vector<std::vector<glm::dvec2>> probes;
    const ShapeMoments tm = maskMoments(target);
    for (int k = 0; k < 23; ++k) {
      std::vector<double> w = {1.0 / 3, 1.0 / 3, 1.0 / 3};
      if (k > 0) {
        const int i = (k - 1) / 2;
        const double sgn = (k - 1) % 2 ? -1.0 : 1.0;
        for (int j = 0; j < 3; ++j) w[j] += sgn * 0.001 * ((j == i ? 1.0 : 0.0) - 1.0 / 3) * (1 + k / 7);
      }
      std::vector<glm::dvec2> outline, placed;
      blendBodyOutline(basis, w, true, outline);
      momentPlacement(polygonMoments(outline), tm, right, 1.5, 1.05).apply(outline, placed);
      probes.push_back(placed);
    }
    std::vector<double> b(probes.size()), one(probes.size());
    gpu.setBatched(true);
    gpu.errors(probes, b);
    gpu.setBatched(false);
    gpu.errors(probes, one);
    EXPECT_EQ(b, one);
    EXPECT_NE(std::adjacent_find(one.begin(), one.end(), std::not_equal_to<>()), one.end()) << "all probes alike";
  }
  // The batch through the other counting paths of error() changes nothing.
  for (CountPath path : {CountPath::OcclusionQuery, CountPath::Compute}) {
    gpu.evaluator().setCountPath(path);
    std::vector<double> e(outlines.size());
    gpu.errors(outlines, e);
    EXPECT_EQ(e, alone) << countPathName(path);
  }
  // An outline without a silhouette counts the whole target.
  std::vector<std::vector<glm::dvec2>> none = {{}};
  std::vector<double> e(1);
  gpu.setBatched(true);
  gpu.errors(none, e);
  EXPECT_EQ(e[0], double(target.area()));
}

// The fit on the GPU: a target drawn from a known blend at a known tilt and height scale (CPU rasterizer) is fitted
// back (facing, tilt, length, silhouette; the weights within 0.1 L1: these three bodies differ mostly in height,
// which the aspect term can take over, see tests/geom/fit_test.cpp for the strict recovery on the shared fish); the
// CPU objective's fit agrees; without the tilt it ends higher; the paper's method costs 2 N + 1 evaluations per
// iteration.
TEST_F(SilhouetteEvaluatorTest, FitRecoversAKnownBlendAndPlacement) {
  const std::vector<CanonicalModel>& models = threeSyntheticModels();
  const std::vector<const CanonicalModel*> ptrs = {&models[0], &models[1], &models[2]};
  const std::vector<double> truth = {0.2, 0.5, 0.3};
  for (const double tilt : {3.0, -5.0}) {
    SCOPED_TRACE(tilt);
    std::vector<glm::dvec2> outline, raster;
    blendBodyOutline(makeBodyBlendBasis(ptrs), truth, true, outline);
    BodyPlacement p;
    p.headRight = tilt > 0;
    p.tiltDegrees = tilt;
    p.length = 240.0;
    p.heightScale = 1.1;
    p.tail = p.headRight ? glm::dvec2(50.0, 100.0) : glm::dvec2(290.0, 110.0);
    p.apply(outline, raster);
    const Mask target = rasterizePolygon(raster, 341, 213);
    GpuSilhouetteObjective gpu(target);
    const BlendFitResult r = fitBlendToMask(ptrs, gpu);
    ASSERT_EQ(r.errors.size(), r.evaluationsAt.size());
    for (std::size_t i = 1; i < r.errors.size(); ++i) EXPECT_LE(r.errors[i], r.errors[i - 1]) << i;
    double l1 = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) l1 += std::abs(r.weights[i] - truth[i]);
    std::printf("[ figures  ] tilt %g: fitted %.4f deg, height scale %.4f, L1 %.4f, IoU %.4f, E %g, %lld evaluations\n",
                tilt, r.placement.tiltDegrees, r.placement.heightScale, l1, r.iou, r.errors.back(),
                static_cast<long long>(r.evaluations));
    EXPECT_EQ(r.headRight, p.headRight);
    EXPECT_NEAR(r.placement.tiltDegrees, tilt, 0.15);
    EXPECT_NEAR(r.placement.heightScale, 1.1, 0.03);
    EXPECT_NEAR(r.placement.length, 240.0, 2.0);
    EXPECT_LE(l1, 0.1);
    EXPECT_GE(r.iou, 0.99);
    // The CPU objective, same options: the same fit within the tie pixels the two break differently.
    CpuSilhouetteObjective cpu(target);
    const BlendFitResult c = fitBlendToMask(ptrs, cpu);
    EXPECT_EQ(c.headRight, r.headRight);
    EXPECT_NEAR(c.iou, r.iou, 0.005);
    BlendFitOptions flat;
    flat.fitTilt = false;
    const BlendFitResult f = fitBlendToMask(ptrs, gpu, flat);
    EXPECT_EQ(f.placement.tiltDegrees, 0.0);
    EXPECT_GT(f.errors.back(), r.errors.back());
    // The paper's method, the facing known: 2 N + 1 evaluations per iteration in its phase.
    BlendFitOptions paper;
    paper.method = FitMethod::Paper;
    paper.facing = p.headRight ? Facing::Right : Facing::Left;
    paper.iterations = 3;
    std::int64_t before = -1, after = -1;
    int calls = 0;
    paper.callback = [&](int, double, std::span<const double>) {
      ++calls;
      return true;
    };
    const BlendFitResult a = fitBlendToMask(ptrs, gpu, paper);
    // errors: the start, the transform phase's levels, then the 3 paper iterations, then a transform phase.
    ASSERT_GE(a.evaluationsAt.size(), 1u + 6 + 3);
    before = a.evaluationsAt[6];
    after = a.evaluationsAt[6 + 3];
    EXPECT_EQ(after - before, 3 * (2 * 3 + 1) + 1) << "3 iterations of 2 N + 1, then E of the last iterate";
    EXPECT_EQ(calls, a.iterations);
    EXPECT_FALSE(a.errorLeft.has_value() && a.errorRight.has_value());
  }
}

TEST_F(SilhouetteEvaluatorTest, RectangleOnTheTargetBox) {
  Mask target(50, 40);
  for (int y = 7; y < 30; ++y)
    for (int x = 3 + y / 3; x < 45; ++x) target.set(x, y, true);
  const PixelBox box = maskBounds(target);
  EXPECT_EQ(box, (PixelBox{5, 7, 45, 30}));
  // The box's rectangle in target pixels.
  const std::vector<glm::vec2> quad = {{5.0f, 7.0f}, {45.0f, 7.0f}, {45.0f, 30.0f}, {5.0f, 30.0f}};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  for (CountPath path : {CountPath::Readback, CountPath::OcclusionQuery, CountPath::Compute}) {
    SilhouetteEvaluator eval(target, path);
    const std::uint64_t boxArea = std::uint64_t(box.width()) * box.height();
    EXPECT_EQ(eval.error(quad, idx), boxArea - target.area()) << countPathName(path);
    EXPECT_EQ(maskBounds(eval.render(quad, idx)), box);
    EXPECT_EQ(eval.error(quad, {}), target.area()) << "no triangles";
    EXPECT_EQ(eval.evaluations(), 2u);
    std::uint64_t e = 0;
    eval.polygonErrors(std::span<const std::span<const glm::vec2>>(std::vector<std::span<const glm::vec2>>{quad}),
                       std::span<std::uint64_t>(&e, 1));
    EXPECT_EQ(e, boxArea - target.area());
  }
}

TEST_F(SilhouetteEvaluatorTest, BadInput) {
  EXPECT_THROW(SilhouetteEvaluator{Mask(10, 10)}, Error);  // no inside pixel
  EXPECT_THROW(SilhouetteEvaluator{Mask()}, Error);
  Mask target(10, 10);
  target.set(3, 3, true);
  SilhouetteEvaluator eval(target);
  const std::vector<glm::vec2> pos = {{0, 0}, {1, 0}, {0, 1}};
  try {
    eval.error(pos, std::vector<std::uint32_t>{0, 1, 3});
    FAIL() << "index out of range accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::DataErr);
  }
  EXPECT_THROW(eval.error(pos, std::vector<std::uint32_t>{0, 1}), Error);
  const std::vector<glm::vec2> nan = {{0, 0}, {1, 0}, {0, std::nanf("")}};
  EXPECT_THROW(eval.error(nan, std::vector<std::uint32_t>{0, 1, 2}), Error);
  // Batches: polygons of different sizes, too few vertices, a non-finite vertex, a result of another size.
  const std::vector<glm::vec2> quad = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  std::vector<std::uint64_t> out(2);
  const std::vector<std::span<const glm::vec2>> mixed = {pos, quad}, two = {pos}, nans = {nan, nan};
  const std::vector<std::span<const glm::vec2>> small = {std::span<const glm::vec2>(pos).first(2)};
  EXPECT_EQ(fish::test::codeOf([&] { eval.polygonErrors(mixed, out); }), ExitCode::DataErr);
  EXPECT_EQ(fish::test::codeOf([&] { eval.polygonErrors(nans, out); }), ExitCode::DataErr);
  EXPECT_EQ(fish::test::codeOf([&] { eval.polygonErrors(two, out); }), ExitCode::Usage);
  std::vector<std::uint64_t> one(1);
  EXPECT_EQ(fish::test::codeOf([&] { eval.polygonErrors(small, one); }), ExitCode::DataErr);
  EXPECT_EQ(eval.evaluations(), 0u);
}

TEST_F(SilhouetteEvaluatorTest, RestoresState) {
  Mask target(32, 32);
  target.set(10, 10, true);
  SilhouetteEvaluator eval(target);
  glLogicOp(GL_NAND);
  Framebuffer fb = Framebuffer::create();
  Texture2D tex = Texture2D::create(8, 8, GL_RGBA8);
  fb.attachColor(tex);
  fb.bind();
  glViewport(1, 2, 3, 4);
  glEnable(GL_DEPTH_TEST);
  glBindTextureUnit(1, tex.id());
  const std::vector<glm::vec2> pos = {{0, 0}, {1, 0}, {0, 1}};
  const std::vector<std::uint32_t> idx = {0, 1, 2};
  for (CountPath path : {CountPath::Readback, CountPath::OcclusionQuery, CountPath::Compute}) {
    eval.setCountPath(path);
    eval.error(pos, idx);
    std::uint64_t e = 0;
    const std::vector<std::span<const glm::vec2>> polys = {pos};
    eval.polygonErrors(polys, std::span<std::uint64_t>(&e, 1));
    GLint v[4], binding = 0, texture = 0, logicOp = 0;
    glGetIntegerv(GL_LOGIC_OP_MODE, &logicOp);
    EXPECT_EQ(logicOp, GL_NAND);
    EXPECT_FALSE(glIsEnabled(GL_COLOR_LOGIC_OP));
    glGetIntegerv(GL_VIEWPORT, v);
    EXPECT_EQ(v[0], 1);
    EXPECT_EQ(v[3], 4);
    glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &binding);
    EXPECT_EQ(GLuint(binding), fb.id());
    EXPECT_TRUE(glIsEnabled(GL_DEPTH_TEST));
    EXPECT_FALSE(glIsEnabled(GL_SCISSOR_TEST));
    glActiveTexture(GL_TEXTURE1);
    glGetIntegerv(GL_TEXTURE_BINDING_2D, &texture);
    glActiveTexture(GL_TEXTURE0);
    EXPECT_EQ(GLuint(texture), tex.id());
  }
  glDisable(GL_DEPTH_TEST);
  glLogicOp(GL_COPY);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glBindTextureUnit(1, 0);
}

}  // namespace
}  // namespace fish::gl
