// gl::SilhouetteEvaluator against a CPU rasterizer of the same triangles (pixel-centre rule), the three XOR counting
// paths against each other, the bounding-box placement, bad input and GL state restoration.
#include "gl/silhouette_evaluator.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "geom/blend.h"
#include "geom/error.h"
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

// Pixel (c, r) is inside when its centre (c + 0.5, r + 0.5), in the placed pixel frame, is inside any triangle
// (either winding; edge functions in double precision).
Oracle rasterize(const std::vector<glm::vec2>& pos, const std::vector<std::uint32_t>& idx, const Placement& pl, int w,
                 int h) {
  Oracle o{Mask(w, h), Mask(w, h)};
  for (std::size_t t = 0; t + 2 < idx.size(); t += 3) {
    const glm::dvec2 a = pl.apply(glm::dvec2(pos[idx[t]])), b = pl.apply(glm::dvec2(pos[idx[t + 1]])),
                     c = pl.apply(glm::dvec2(pos[idx[t + 2]]));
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

TEST_F(SilhouetteEvaluatorTest, MatchesCpuRasterizerAndPathsAgree) {
  std::mt19937 rng(12345);
  const std::vector<glm::ivec2> sizes = {{341, 213}, {64, 48}, {1, 1}, {200, 37}, {17, 301}};
  int cases = 0;
  for (const glm::ivec2 size : sizes) {
    for (int rep = 0; rep < 6; ++rep) {
      // Target: another star polygon rasterized by the oracle (identity placement, pixel frame), never empty.
      const glm::vec2 c(size.x * 0.5f, size.y * 0.5f);
      const float r = 0.45f * float(std::min(size.x, size.y)) + 0.5f;
      const Polygon t = starPolygon(rng, c, 12, 0.4f * r, r);
      Mask target = rasterize(t.positions, t.indices, Placement{}, size.x, size.y).mask;
      target.set(size.x / 2, size.y / 2, true);

      const Polygon p = starPolygon(rng, {0.0f, 0.0f}, 5 + rep * 7, 0.3f, 1.0f);
      SilhouetteEvaluator eval(target, rep % 2 == 0, CountPath::Readback);
      eval.setMirrorX(rep % 3 == 0);
      // Default placement (bounding box -> target box), then explicit ones reaching outside the frame.
      std::vector<Placement> placements = {eval.placementFor(p.positions, p.indices)};
      std::uniform_real_distribution<double> s(0.2 * size.x, 1.5 * size.x), o(-0.3 * size.x, 1.3 * size.x);
      for (int k = 0; k < 3; ++k)
        placements.push_back({{s(rng), -s(rng) * size.y / size.x}, {o(rng), o(rng) * size.y / size.x}});
      for (std::size_t k = 0; k < placements.size(); ++k) {
        SCOPED_TRACE(testing::Message() << size.x << "x" << size.y << " rep " << rep << " placement " << k);
        const Oracle oracle = rasterize(p.positions, p.indices, placements[k], size.x, size.y);
        const Mask gpu = k == 0 ? eval.render(p.positions, p.indices) : eval.render(p.positions, p.indices, placements[k]);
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
          counts[int(path)] = k == 0 ? eval.error(p.positions, p.indices)
                                     : eval.error(p.positions, p.indices, placements[k]);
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

// Three synthetic fish of different shapes in the canonical layout (built once).
const std::vector<CanonicalModel>& threeSyntheticModels() {
  static const std::vector<CanonicalModel> models = {
      toCanonical(fish::test::buildSyntheticFish({0.35, 0.6, 0.12, 0.0})),
      toCanonical(fish::test::buildSyntheticFish({0.25, 0.4, 0.3, 0.2})),
      toCanonical(fish::test::buildSyntheticFish({0.45, 0.7, 0.08, -0.15}))};
  return models;
}

// Blended body outlines (the fit's hot path, BodyBlendObjective) against geom's CPU rasterizer of the same outline placed by fish::placeInBox: every differing pixel has its centre within
// kAmbiguousPx of an outline edge, and the GPU E is within that many pixels of fish::cpuSilhouetteXor.
TEST_F(SilhouetteEvaluatorTest, BlendedOutlineMatchesGeomRasterizer) {
  const std::vector<CanonicalModel>& models = threeSyntheticModels();
  const std::vector<const CanonicalModel*> ptrs = {&models[0], &models[1], &models[2]};
  const BodyBlendBasis basis = makeBodyBlendBasis(ptrs);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int rep = 0; rep < 16; ++rep) {
    SCOPED_TRACE(rep);
    const Mask target = fish::test::fishMask({0.3 + 0.01 * rep, 0.5, 0.15, 0.05}, 341, 213);
    BodyBlendObjective objective(ptrs, target, CountPath::Readback);
    const bool headRight = rep % 2 == 0;
    objective.setHeadRight(headRight);
    const double tilt = rep < 8 ? 0.0 : 2.5 * (rep - 11.5);  // the second half with the fit's joint tilt
    objective.setTiltDegrees(tilt);
    const std::vector<double> w = {u(rng), u(rng), u(rng) + 0.1};
    std::vector<glm::dvec2> outline, raster;
    blendBodyOutline(basis, w, true, outline);
    placeInBox(outline, maskBox(target), headRight, tilt, raster);
    ASSERT_FALSE(raster.empty());
    const Mask cpu = rasterizePolygon(raster, target.width, target.height);
    const Mask gpu = objective.render(w);
    std::size_t outside = 0, differing = 0;
    for (int y = 0; y < gpu.height; ++y)
      for (int x = 0; x < gpu.width; ++x) {
        if (gpu.at(x, y) == cpu.at(x, y)) continue;
        ++differing;
        double d = 1e9;
        for (std::size_t i = 0; i < raster.size(); ++i)
          d = std::min(d, segmentDistance({x + 0.5, y + 0.5}, raster[i], raster[(i + 1) % raster.size()]));
        outside += d >= kAmbiguousPx;
      }
    EXPECT_EQ(outside, 0u) << differing << " pixels differ";
    const double cpuE = double(cpuSilhouetteXor(raster, makeXorTarget(target)));
    for (CountPath path : {CountPath::Readback, CountPath::OcclusionQuery, CountPath::Compute}) {
      objective.evaluator().setCountPath(path);
      const double e = objective(w);
      EXPECT_EQ(e, double(xorPixels(gpu, target))) << countPathName(path);
      EXPECT_LE(std::abs(e - cpuE), double(differing)) << countPathName(path);
    }
  }
}

// Method (b)'s joint alignment: a target drawn from a known blend at a known tilt (CPU rasterizer) is fitted back,
// weights and tilt; the same fit with the axis held horizontal ends at a higher E.
TEST_F(SilhouetteEvaluatorTest, JointTiltRecoversAKnownBlendAndTilt) {
  const std::vector<CanonicalModel>& models = threeSyntheticModels();
  const std::vector<const CanonicalModel*> ptrs = {&models[0], &models[1], &models[2]};
  const std::vector<double> truth = {0.2, 0.5, 0.3};
  for (const double tilt : {3.0, -5.0}) {
    SCOPED_TRACE(tilt);
    std::vector<glm::dvec2> outline, raster;
    blendBodyOutline(makeBodyBlendBasis(ptrs), truth, true, outline);
    placeInBox(outline, RasterBox{40, 50, 300, 160}, true, tilt, raster);
    const Mask target = rasterizePolygon(raster, 341, 213);
    BodyFitOptions opt;
    const BodyFitResult r = fitBodyBlend(ptrs, target, opt);
    ASSERT_EQ(r.errors.size(), r.evaluationsAt.size());
    EXPECT_EQ(r.evaluationsAt.back(), r.evaluations);
    for (std::size_t i = 1; i < r.errors.size(); ++i) EXPECT_LE(r.errors[i], r.errors[i - 1]) << i;
    double l1 = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) l1 += std::abs(r.weights[i] - truth[i]);
    std::printf("[ figures  ] tilt %g: fitted %.4f deg, L1 %.4f, IoU %.4f, E %g, %lld evaluations\n", tilt,
                r.tiltDegrees, l1, r.iou, r.errors.back(), static_cast<long long>(r.evaluations));
    EXPECT_TRUE(r.headRight);
    EXPECT_NEAR(r.tiltDegrees, tilt, 0.15);
    EXPECT_LE(l1, 0.05);
    EXPECT_GE(r.iou, 0.99);
    opt.jointTilt = false;
    const BodyFitResult flat = fitBodyBlend(ptrs, target, opt);
    EXPECT_EQ(flat.tiltDegrees, 0.0);
    EXPECT_GT(flat.errors.back(), r.errors.back());
    // The paper's method costs 2 N + 1 evaluations per iteration after the facing test (2) and E(w0) (1).
    BodyFitOptions paper;
    paper.method = std::string(kPaperMethod);
    paper.iterations = 3;
    const BodyFitResult p = fitBodyBlend(ptrs, target, paper);
    EXPECT_EQ(p.evaluationsAt, (std::vector<std::int64_t>{3, 10, 17, 24}));
    EXPECT_EQ(p.evaluations, 24);
    EXPECT_EQ(p.tiltDegrees, 0.0);
  }
}

TEST_F(SilhouetteEvaluatorTest, RectangleFillsTheTargetBox) {
  Mask target(50, 40);
  for (int y = 7; y < 30; ++y)
    for (int x = 3 + y / 3; x < 45; ++x) target.set(x, y, true);
  const PixelBox box = maskBounds(target);
  EXPECT_EQ(box, (PixelBox{5, 7, 45, 30}));
  const std::vector<glm::vec2> quad = {{-2.0f, 1.0f}, {3.0f, 1.0f}, {3.0f, 4.0f}, {-2.0f, 4.0f}};
  const std::vector<std::uint32_t> idx = {0, 1, 2, 0, 2, 3};
  for (CountPath path : {CountPath::Readback, CountPath::OcclusionQuery, CountPath::Compute}) {
    SilhouetteEvaluator eval(target, true, path);
    const std::uint64_t boxArea = std::uint64_t(box.width()) * box.height();
    EXPECT_EQ(eval.error(quad, idx), boxArea - target.area()) << countPathName(path);
    EXPECT_EQ(maskBounds(eval.render(quad, idx)), box);
    EXPECT_EQ(eval.error(quad, {}), target.area()) << "no triangles";
    EXPECT_EQ(eval.evaluations(), 2u);
  }
  // y-up vs y-down and mirroring map the box corners as documented.
  const Placement up = fitToBox({0, 0}, {1, 2}, box, true), down = fitToBox({0, 0}, {1, 2}, box, false, true);
  EXPECT_EQ(up.apply({0, 2}), glm::dvec2(5, 7));
  EXPECT_EQ(up.apply({1, 0}), glm::dvec2(45, 30));
  EXPECT_EQ(down.apply({0, 0}), glm::dvec2(45, 7));
  EXPECT_EQ(down.apply({1, 2}), glm::dvec2(5, 30));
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
  EXPECT_EQ(eval.evaluations(), 0u);
}

TEST_F(SilhouetteEvaluatorTest, RestoresState) {
  Mask target(32, 32);
  target.set(10, 10, true);
  SilhouetteEvaluator eval(target);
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
    GLint v[4], binding = 0, texture = 0;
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
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glBindTextureUnit(1, 0);
}

}  // namespace
}  // namespace fish::gl
