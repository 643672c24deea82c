// Canonical layout, blends, the missing-fin rule, the body silhouette path and the CPU rasteriser oracle.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include <glm/geometric.hpp>

#include "blend_test_util.h"
#include "support/test_support.h"
#include "geom/blend.h"
#include "geom/body_surface.h"
#include "geom/error.h"
#include "geom/mesh.h"
#include "geom/spline.h"
#include "geom/model_builder.h"

namespace fish {
namespace {

using test::SynthFish;
using test::synthModel;

using test::codeOf;

const CanonicalModel& fishA() {
  static const CanonicalModel c = toCanonical(synthModel({}));
  return c;
}
const CanonicalModel& fishB() {  // boxy, egg-shaped, with a pectoral fin, no dorsal
  static const CanonicalModel c = toCanonical(synthModel(
      SynthFish{.exponent = 3.0, .egg = 0.4, .belly = 1.3, .dorsal = false, .pectoral = true, .red = 40}));
  return c;
}

TEST(CanonicalTest, LayoutAndFrame) {
  const FishModel m = synthModel({});
  const CanonicalModel& c = fishA();
  EXPECT_EQ(c.frame.photoWidth, 240);
  EXPECT_NEAR(c.frame.length, m.axis.length(), 1e-12);
  EXPECT_TRUE(c.frame.headRight);
  // Outline in [0, 1] along x, starts at the snout.
  glm::dvec2 tail, snout;
  double minx = 1e9, maxx = -1e9;
  for (const glm::dvec2 p : c.outline) {
    minx = std::min(minx, p.x);
    maxx = std::max(maxx, p.x);
  }
  (void)tail;
  (void)snout;
  EXPECT_NEAR(minx, 0.0, 0.01);
  EXPECT_NEAR(maxx, 1.0, 0.01);
  EXPECT_NEAR(c.outline[0].x, maxx, 1e-12);
  // An ellipse of half-height 24 and half-length ~80: the middle section has a ~ 24 / 160.
  EXPECT_NEAR(c.sections[kCanonSections / 2].a, 24.0 / c.frame.length, 0.01);
  EXPECT_NEAR(c.sections[kCanonSections / 2].offset, 0.0, 0.01);
  // Fins: dorsal and caudal present, in their slots; the dorsal's base direction runs towards the snout.
  EXPECT_TRUE(c.fins[0].present);   // dorsal
  EXPECT_FALSE(c.fins[1].present);  // adipose
  EXPECT_TRUE(c.fins[2].present);   // caudal
  EXPECT_GT(c.fins[0].baseDir.x, 0.9);
  EXPECT_GT(c.fins[0].attach.y, 0.0);
  EXPECT_EQ(c.bodyTexture.width, kCanonBodyTexW);
  EXPECT_EQ(c.fins[0].texture.width, kCanonFinTex);
  // The body texture carries the photo's colour (red channel 200) and is opaque in the middle.
  const std::uint8_t* mid = c.bodyTexture.at(kCanonBodyTexW / 2, kCanonBodyTexH / 2);
  EXPECT_EQ(mid[0], 200);
  EXPECT_EQ(mid[3], 255);
}

TEST(CanonicalTest, LeftFacingFishMatchesRightFacing) {
  const CanonicalModel r = toCanonical(synthModel(SynthFish{.egg = 0.4}));
  const CanonicalModel l = toCanonical(synthModel(SynthFish{.egg = 0.4, .headRight = false}));
  EXPECT_FALSE(l.frame.headRight);
  for (int k = 0; k < kCanonSections; ++k) {
    EXPECT_NEAR(l.sections[k].a, r.sections[k].a, 0.004) << k;
    EXPECT_NEAR(l.sections[k].offset, r.sections[k].offset, 0.004) << k;
  }
  EXPECT_NEAR(glm::length(l.fins[0].attach - r.fins[0].attach), 0.0, 0.01);
}

TEST(CanonicalTest, FromCanonicalRebuildsTheModel) {
  const FishModel m = synthModel({});
  const FishModel back = fromCanonical(toCanonical(m));
  EXPECT_NO_THROW(checkModel(back));
  const MeshData a = bodyMesh(m), b = bodyMesh(back);
  EXPECT_TRUE(isClosedTwoManifold(b));
  EXPECT_TRUE(isOutwardOriented(b));
  EXPECT_NEAR(meshVolume(b) / meshVolume(a), 1.0, 0.01);
  ASSERT_EQ(back.fins.size(), m.fins.size());
  ASSERT_EQ(finMeshes(m).size(), finMeshes(back).size());
  for (std::size_t i = 0; i < m.fins.size(); ++i) {
    // Same fin outline area within 3 % (the outline is resampled by arc length and interpolated). The meshes' area
    // is not compared: finMeshes bends each root onto the body, and both bodies differ a little too.
    const double a = std::abs(polygonArea(finPolygon(m.fins[i]))), b = std::abs(polygonArea(finPolygon(back.fins[i])));
    EXPECT_NEAR(b / a, 1.0, 0.03) << i;
  }
  // Textures painted back: the body centre keeps its colour.
  const std::uint8_t* p = back.bodyTexture.at(120, 60);
  EXPECT_EQ(p[0], 200);
  EXPECT_EQ(p[3], 255);
}

TEST(CanonicalTest, OtherSectionLayoutsAreResampled) {
  // K = 23 sections of M = 6 control points: interpolated along the axis and refitted to K_c x M_c.
  ModelParams params;
  params.sections = 23;
  params.sectionPoints = 6;
  params.headRight = true;
  const FishModel m = buildModel(test::synthProject(SynthFish{.egg = 0.5}), params);
  const CanonicalModel c = toCanonical(m);
  const CanonicalModel ref = toCanonical(synthModel(SynthFish{.egg = 0.5}));
  for (int k = 0; k < kCanonSections; ++k) {
    EXPECT_NEAR(c.sections[k].a, ref.sections[k].a, 0.006) << k;
    EXPECT_NEAR(c.sections[k].offset, ref.sections[k].offset, 0.004) << k;
  }
  const BodyBlendBasis basis = makeBodyBlendBasis({&c, &ref});
  std::vector<glm::dvec2> o1, o2;
  blendBodyOutline(basis, std::vector<double>{1.0, 0.0}, true, o1);
  blendBodyOutline(basis, std::vector<double>{0.0, 1.0}, true, o2);
  for (std::size_t i = 0; i < o1.size(); ++i) EXPECT_NEAR(o1[i].y, o2[i].y, 0.01) << i;
  EXPECT_NO_THROW(checkModel(fromCanonical(c)));
}

TEST(CanonicalTest, FromCanonicalInAnotherFrame) {
  const CanonicalModel& c = fishA();
  FromCanonicalOptions opt;
  opt.frame = CanonicalFrame{400, 300, {350.0, 150.0}, 300.0, false, 10.0};
  opt.sectionSamples = 16;
  const FishModel m = fromCanonical(c, opt);
  EXPECT_EQ(m.photoWidth, 400);
  EXPECT_NEAR(m.axis.length(), 300.0, 1e-9);
  EXPECT_FALSE(m.axis.headRight);
  EXPECT_LT(m.axis.snout.x, m.axis.tail.x);
  EXPECT_EQ(m.params.sectionSamples, 16);
  EXPECT_EQ(m.bodyTexture.width, 400);
  const MeshData mesh = bodyMesh(m);
  EXPECT_TRUE(isOutwardOriented(mesh));
  // Scaled by 300 / L: the volume by its cube.
  const double s = 300.0 / c.frame.length;
  FromCanonicalOptions own;
  own.sectionSamples = 16;
  EXPECT_NEAR(meshVolume(mesh) / meshVolume(bodyMesh(fromCanonical(c, own))), s * s * s, 0.01 * s * s * s);
  // And back: the same canonical model (up to resampling).
  const CanonicalModel back = toCanonical(m);
  EXPECT_EQ(back.frame.headRight, false);
  for (int k = 0; k < kCanonSections; ++k) EXPECT_NEAR(back.sections[k].a, c.sections[k].a, 1e-9) << k;
}

TEST(BlendTest, WeightOneReturnsThatModelExactly) {
  const CanonicalModel& a = fishA();
  const CanonicalModel& b = fishB();
  EXPECT_EQ(blend({&a}, {1.0}), a);
  EXPECT_EQ(blend({&a, &b}, {1.0, 0.0}), a);
  EXPECT_EQ(blend({&a, &b}, {0.0, 1.0}), b);
  EXPECT_EQ(blend({&a, &b}, {0.0, 1.0}, false), b);
  // ... and meshes identically.
  const FishModel ma = fromCanonical(a), mb = fromCanonical(blend({&b, &a}, {0.0, 1.0}));
  EXPECT_EQ(bodyMesh(ma), bodyMesh(mb));
  EXPECT_EQ(finMeshes(ma).size(), finMeshes(mb).size());
  const std::vector<FinMesh> fa = finMeshes(ma), fb = finMeshes(mb);
  for (std::size_t i = 0; i < fa.size(); ++i) EXPECT_EQ(fa[i].mesh, fb[i].mesh);
  EXPECT_EQ(ma.bodyTexture, mb.bodyTexture);
}

TEST(BlendTest, HalfwayBlendAveragesSections) {
  const CanonicalModel& a = fishA();
  const CanonicalModel& b = fishB();
  const CanonicalModel h = blend({&a, &b}, {1.0, 1.0});
  for (int k = 0; k < kCanonSections; ++k)
    EXPECT_NEAR(h.sections[k].a, 0.5 * (a.sections[k].a + b.sections[k].a), 1e-15);
  // Not normalised: the same shape, the fish scaled by the weight sum (its frame's length).
  const CanonicalModel d = blend({&a, &b}, {1.0, 1.0}, false);
  EXPECT_EQ(d.sections, h.sections);
  EXPECT_EQ(d.bodyTexture, h.bodyTexture);
  EXPECT_EQ(d.frame.length, 2.0 * h.frame.length);
  EXPECT_NEAR(meshVolume(bodyMesh(fromCanonical(d))) / meshVolume(bodyMesh(fromCanonical(h))), 8.0, 1e-6);
  const std::uint8_t* px = h.bodyTexture.at(kCanonBodyTexW / 2, kCanonBodyTexH / 2);
  EXPECT_NEAR(px[0], 120, 1);  // (200 + 40) / 2
  EXPECT_NO_THROW(checkModel(fromCanonical(h)));
}

TEST(BlendTest, MissingFinRule) {
  const CanonicalModel& a = fishA();  // dorsal, caudal
  const CanonicalModel& b = fishB();  // caudal, pectoral
  constexpr int dorsal = 0, caudal = 2, pectoral = 5;
  // Only a has a dorsal: kept while a's share is >= 1/2, and then it is a's fin (renormalised among the models that
  // have it: its body coordinates exactly), re-attached on the blended body (so its outline and base line moved).
  auto sameFinOnAnotherBody = [](const CanonicalFin& got, const CanonicalFin& own) {
    EXPECT_TRUE(got.present);
    EXPECT_EQ(got.rootOutline, own.rootOutline);
    EXPECT_EQ(got.rootBody, own.rootBody);
    EXPECT_EQ(got.paired, own.paired);
    EXPECT_EQ(got.flank, own.flank);
    EXPECT_EQ(got.settings, own.settings);
    EXPECT_NE(got.outline, own.outline);
  };
  {
    const CanonicalModel m = blend({&a, &b}, {0.6, 0.4});
    EXPECT_TRUE(m.fins[dorsal].present);
    sameFinOnAnotherBody(m.fins[dorsal], a.fins[dorsal]);
    EXPECT_FALSE(m.fins[pectoral].present);
    EXPECT_TRUE(m.fins[caudal].present);
  }
  {
    const CanonicalModel m = blend({&a, &b}, {0.5, 0.5});  // exactly one half: kept
    EXPECT_TRUE(m.fins[dorsal].present);
    EXPECT_TRUE(m.fins[pectoral].present);
    sameFinOnAnotherBody(m.fins[pectoral], b.fins[pectoral]);
    EXPECT_TRUE(m.fins[pectoral].paired);
  }
  {
    const CanonicalModel m = blend({&a, &b}, {0.49, 0.51});
    EXPECT_FALSE(m.fins[dorsal].present);
    EXPECT_EQ(m.fins[dorsal], CanonicalFin{});
    EXPECT_TRUE(m.fins[pectoral].present);
  }
  // The rule uses shares, so unnormalised weights give the same presence.
  EXPECT_FALSE(blend({&a, &b}, {4.9, 5.1}, false).fins[dorsal].present);
  // A model built from the blend has exactly the present fins.
  const FishModel m = fromCanonical(blend({&a, &b}, {0.49, 0.51}));
  ASSERT_EQ(m.fins.size(), 2u);
  EXPECT_EQ(m.fins[0].kind, Part::Caudal);
  EXPECT_EQ(m.fins[1].kind, Part::Pectoral);
  EXPECT_EQ(finMeshes(m).size(), 3u);  // the pectoral's twin
}

// A fin only one model has, on a blend with another body: its root lies on the blended side-view silhouette (the
// polygon of blendBodyOutline: ring extremes at the section stations, joined by straight lines) and the fin keeps
// its height above its root.
TEST(BlendTest, FinReattachedOnTheBlendedSilhouette) {
  const CanonicalModel& a = fishA();  // dorsal
  const CanonicalModel tall = toCanonical(synthModel(SynthFish{.exponent = 3.0, .egg = 0.4, .belly = 1.6, .dorsal = false}));
  constexpr int dorsal = 0;
  ASSERT_TRUE(a.fins[dorsal].present);
  ASSERT_FALSE(tall.fins[dorsal].present);
  auto canon = [](const CanonicalFin& f, int j) {
    const glm::dvec2 X = f.baseDir, Y(-X.y, X.x);
    return f.attach + f.outline[j].x * X + f.outline[j].y * Y;
  };
  // The upper silhouette at x (the section stations' highest ring samples, linear between them).
  auto upperAt = [](const CanonicalModel& m, double x) {
    std::vector<glm::dvec2> o;
    blendBodyOutline(makeBodyBlendBasis({&m}), std::vector<double>{1.0}, true, o);
    const int K = kCanonSections;
    const double f = std::clamp(x * K - 0.5, 0.0, K - 1.0);
    const int k = std::min(static_cast<int>(f), K - 2);
    const double hk = o[2 * K + 1 - k].y, hk1 = o[2 * K - k].y;  // upper points run from section K-1 back to 0
    return hk + (f - k) * (hk1 - hk);
  };
  // The dorsal's highest point above the back, on its own body and re-attached.
  auto height = [&](const CanonicalModel& m) {
    double h = 0.0;
    for (int j = 0; j < kCanonFinPoints; ++j) {
      const glm::dvec2 p = canon(m.fins[dorsal], j);
      h = std::max(h, p.y - upperAt(m, p.x));
    }
    return h;
  };
  const CanonicalModel m = blend({&a, &tall}, {0.5, 0.5});
  ASSERT_TRUE(m.fins[dorsal].present);
  double own = 0.0, moved = 0.0;
  for (int r = 0; r < kCanonFinRootPoints; ++r) {
    const glm::dvec2 p = canon(m.fins[dorsal], r), q = canon(a.fins[dorsal], r);
    moved = std::max(moved, std::abs(p.y - upperAt(m, p.x)));
    own = std::max(own, std::abs(q.y - upperAt(a, q.x)));
  }
  // On the blended silhouette (it was `own` off its own body: the builder's 3 px band).
  EXPECT_LT(moved, 1e-9);
  EXPECT_GT(own, 1e-3);
  EXPECT_NEAR(height(m) / height(a), 1.0, 0.02);
  // It stays where it was along the axis (body coordinates: x on the back) while the back moved (by > 1 % there).
  for (const int r : {0, kCanonFinRootPoints / 2, kCanonFinRootPoints - 1}) {
    const glm::dvec2 p = canon(m.fins[dorsal], r), q = canon(a.fins[dorsal], r);
    EXPECT_NEAR(p.x, q.x, 0.005) << r;
    EXPECT_GT(std::abs(upperAt(m, q.x) - upperAt(a, q.x)), 0.01) << r;
  }
  EXPECT_NO_THROW(checkModel(fromCanonical(m)));
}

TEST(BlendTest, BadWeights) {
  const CanonicalModel& a = fishA();
  const CanonicalModel& b = fishB();
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(codeOf([&] { blend({&a, &b}, {nan, 1.0}); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { blend({&a, &b}, {inf, 1.0}); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { blend({&a, &b}, {-0.1, 1.0}); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { blend({&a, &b}, {0.0, 0.0}); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { blend({&a, &b}, {1.0}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { blend({}, {}); }), ExitCode::Usage);
  CanonicalFrame bad = a.frame;
  bad.length = 0.0;
  EXPECT_EQ(codeOf([&] { fromCanonical(a, {bad}); }), ExitCode::DataErr);
}

TEST(BodyOutlineTest, BasisMatchesFullBlendAndMesh) {
  const CanonicalModel& a = fishA();
  const CanonicalModel& b = fishB();
  const BodyBlendBasis basis = makeBodyBlendBasis({&a, &b});
  const std::vector<double> w = {0.3, 0.7};
  std::vector<glm::dvec2> o;
  blendBodyOutline(basis, w, true, o);
  ASSERT_EQ(o.size(), 2u * kCanonSections + 2);
  EXPECT_GT(polygonArea(o), 0.0);  // counter-clockwise, y up
  // Against the loft of the full blend: the section ring vertices' extreme heights.
  const CanonicalModel c = blend({&a, &b}, w);
  const FishModel m = fromCanonical(c);
  const MeshData mesh = bodyMesh(m);
  const BodyAxis& ax = m.axis;
  const double L = ax.length();
  for (int k = 0; k < kCanonSections; ++k) {
    double lo = 1e9, hi = -1e9;
    for (int j = 0; j < kCanonSectionSamples; ++j) {
      const glm::vec3 p = mesh.positions[bodyRingVertex(kBodyCapRings + k, j, kCanonSectionSamples)];
      const glm::dvec2 photo = worldToPhoto(m, glm::dvec3(p));
      const double y = glm::dot(photo - ax.tail, ax.normalUp()) / L;
      lo = std::min(lo, y);
      hi = std::max(hi, y);
    }
    EXPECT_NEAR(o[1 + k].y, lo, 1e-5) << k;  // float mesh positions
    EXPECT_NEAR(o[2 * kCanonSections + 1 - k].y, hi, 1e-5) << k;
  }
  // Unnormalised: everything scales with the sum.
  std::vector<glm::dvec2> o2;
  blendBodyOutline(basis, std::vector<double>{0.6, 1.4}, false, o2);
  for (std::size_t i = 0; i < o.size(); ++i) EXPECT_NEAR(glm::length(o2[i] - 2.0 * o[i]), 0.0, 1e-12);
  EXPECT_EQ(codeOf([&] { blendBodyOutline(basis, std::vector<double>{1.0}, true, o); }), ExitCode::Usage);
  blendBodyOutline(basis, std::vector<double>{1.0, -1.0}, true, o);
  EXPECT_TRUE(o.empty());
  // Triangles: 2 K of them, covering the polygon's area.
  blendBodyOutline(basis, w, true, o);
  std::vector<glm::dvec2> tris;
  outlineTriangles(o, tris);
  ASSERT_EQ(tris.size(), 6u * kCanonSections);
  double area = 0.0;
  for (std::size_t t = 0; t < tris.size(); t += 3)
    area += 0.5 * ((tris[t + 1].x - tris[t].x) * (tris[t + 2].y - tris[t].y) -
                   (tris[t + 2].x - tris[t].x) * (tris[t + 1].y - tris[t].y));
  EXPECT_NEAR(area, polygonArea(o), 1e-12);
}

// The proxy outline placed by a BodyPlacement vs the real loft of the same blend saved through placeBlend (the CPU
// oracle of what `fit -o OUT.glb` then `render --silhouette --body-only` shows): tilted, mirrored, height-scaled.
TEST(BodyOutlineTest, PlaceBlendPutsTheLoftOnTheProxy) {
  const CanonicalModel& a = fishA();
  const CanonicalModel& b = fishB();
  const std::vector<const CanonicalModel*> models = {&a, &b};
  const BodyBlendBasis basis = makeBodyBlendBasis(models);
  for (const double tilt : {0.0, 4.0, -7.5, 31.0})
  for (const bool headRight : {true, false}) {
    const std::vector<double> w = {0.35, 0.65};
    std::vector<glm::dvec2> o, placed;
    blendBodyOutline(basis, w, true, o);
    BodyPlacement p;
    p.headRight = headRight;
    p.tiltDegrees = tilt;
    p.length = 250.0;
    p.heightScale = 1.3;  // taller than the body's own aspect
    p.tail = headRight ? glm::dvec2(50.0, 110.0) : glm::dvec2(295.0, 110.0);
    p.apply(o, placed);
    const Mask proxy = rasterizePolygon(placed, 341, 213);
    const FromCanonicalOptions opt = placementOptions(p, 341, 213);
    EXPECT_EQ(opt.frame.tiltDegrees, tilt);
    EXPECT_EQ(opt.heightScale, 1.3);
    const FishModel m = placeBlend(models, w, p, 341, 213);
    const MeshData mesh = bodyMesh(m);
    EXPECT_TRUE(isOutwardOriented(mesh));
    std::vector<glm::dvec2> tris;
    for (const std::uint32_t i : mesh.indices) tris.push_back(worldToPhoto(m, glm::dvec3(mesh.positions[i])) + 0.5);
    const Mask loft = rasterizeTriangles(tris, 341, 213);
    const std::uint64_t diff = xorCount(proxy, loft);
    std::printf("[ figures  ] proxy vs loft silhouette (%s, tilt %g): %llu of %zu pixels differ, IoU %.5f\n",
                headRight ? "right" : "left", tilt, static_cast<unsigned long long>(diff), proxy.area(),
                iou(proxy, loft));
    // Budget: the loft's tips come from the outline spline's extremes, the proxy's from its 64 resampled points,
    // and the float mesh: a few boundary pixels in all.
    EXPECT_GE(iou(proxy, loft), 0.99);
    EXPECT_LT(diff, 60u);
  }
  BodyPlacement bad;
  bad.length = 0.0;
  EXPECT_EQ(codeOf([&] { placementOptions(bad, 10, 10); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { placementOptions(BodyPlacement{}, 0, 10); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { placeBlend(models, std::vector<double>{-0.5, 1.5}, BodyPlacement{}, 10, 10); }),
            ExitCode::DataErr);
}

// BodyPlacement's map: the snout direction is the tilt (mirrored facing left), canonical distances scale by the
// length after the height scale, and the tail lands on `tail`.
TEST(BodyOutlineTest, PlacementIsASimilarityOfTheHeightScaledModel) {
  for (const bool headRight : {true, false})
    for (const double tilt : {0.0, 3.0, -12.0, 40.0}) {
      BodyPlacement p;
      p.headRight = headRight;
      p.tiltDegrees = tilt;
      p.length = 120.0;
      p.heightScale = 0.8;
      p.tail = {17.0, -3.0};
      EXPECT_EQ(p.apply({0.0, 0.0}), p.tail);
      const glm::dvec2 d = p.apply({1.0, 0.0}) - p.apply({0.0, 0.0});
      EXPECT_NEAR(std::atan2(d.y, headRight ? d.x : -d.x) * 180.0 / 3.14159265358979, tilt, 1e-9);
      EXPECT_NEAR(glm::length(d), p.length, 1e-9);
      // Canonical y (up) goes up in the raster frame (y down), scaled by the height scale.
      const glm::dvec2 u = p.apply({0.0, 1.0}) - p.apply({0.0, 0.0});
      EXPECT_NEAR(glm::length(u), p.length * p.heightScale, 1e-9);
      EXPECT_NEAR(glm::dot(u, d), 0.0, 1e-9);
      if (std::abs(tilt) < 45.0) {
        EXPECT_LT(u.y, 0.0);
      }
      const glm::dvec2 a(0.3, 0.1), b(0.9, -0.05);
      EXPECT_NEAR(glm::distance(p.apply(a), p.apply(b)),
                  p.length * glm::distance(glm::dvec2(a.x, a.y * 0.8), glm::dvec2(b.x, b.y * 0.8)), 1e-9);
    }
}

// Moments: analytic values of a rectangle and an ellipse, mask against polygon, and the moment placement putting a
// model's centroid, area and axis onto the target's.
TEST(BodyOutlineTest, MomentsAndMomentPlacement) {
  const std::vector<glm::dvec2> rect = {{2, 1}, {12, 1}, {12, 5}, {2, 5}};
  const ShapeMoments r = polygonMoments(rect);
  EXPECT_DOUBLE_EQ(r.area, 40.0);
  EXPECT_NEAR(r.centroid.x, 7.0, 1e-12);
  EXPECT_NEAR(r.centroid.y, 3.0, 1e-12);
  EXPECT_NEAR(r.xx, 100.0 / 12.0, 1e-12);
  EXPECT_NEAR(r.yy, 16.0 / 12.0, 1e-12);
  EXPECT_NEAR(r.xy, 0.0, 1e-12);
  EXPECT_EQ(r.axisDegrees(), 0.0);
  std::vector<glm::dvec2> rev(rect.rbegin(), rect.rend());  // orientation does not matter
  EXPECT_NEAR(polygonMoments(rev).area, 40.0, 1e-12);
  // The same rectangle as a mask: pixel squares give the same moments exactly.
  const Mask m = rasterizePolygon(rect, 16, 8);
  const ShapeMoments mm = maskMoments(m);
  EXPECT_DOUBLE_EQ(mm.area, 40.0);
  EXPECT_NEAR(mm.centroid.x, 7.0, 1e-12);
  EXPECT_NEAR(mm.xx, 100.0 / 12.0, 1e-9);
  EXPECT_NEAR(mm.yy, 16.0 / 12.0, 1e-9);
  // A rotated ellipse (semi-axes 60, 20, rotated by -20 degrees in the y-down frame): axis -20, elongation 9.
  std::vector<glm::dvec2> ell;
  const double t = -20.0 * 3.14159265358979 / 180.0;
  for (int i = 0; i < 720; ++i) {
    const double a = i * 2.0 * 3.14159265358979 / 720;
    const glm::dvec2 q(60.0 * std::cos(a), 20.0 * std::sin(a));
    ell.push_back(glm::dvec2(100, 80) +
                  glm::dvec2(q.x * std::cos(t) - q.y * std::sin(t), q.x * std::sin(t) + q.y * std::cos(t)));
  }
  const ShapeMoments e = polygonMoments(ell);
  EXPECT_NEAR(e.axisDegrees(), -20.0, 1e-6);
  EXPECT_NEAR(e.elongation(), 9.0, 1e-3);
  EXPECT_NEAR(e.area, 3.14159265358979 * 1200.0, 1.0);
  const ShapeMoments s = e.scaled({2.0, 0.5});
  EXPECT_NEAR(s.area, e.area, 1e-9);
  EXPECT_NEAR(s.centroid.x, 200.0, 1e-9);
  EXPECT_NEAR(s.xx, 4.0 * e.xx, 1e-9);
  EXPECT_NEAR(s.xy, e.xy, 1e-9);

  // Moment placement of a model outline onto that ellipse: centroid, area and the given tilt and height scale.
  std::vector<glm::dvec2> o, placed;
  blendBodyOutline(makeBodyBlendBasis({&fishA()}), std::vector<double>{1.0}, true, o);
  for (const bool headRight : {true, false}) {
    const BodyPlacement p = momentPlacement(polygonMoments(o), e, headRight, 7.0, 1.2, 1.1, {3.0, -2.0});
    ASSERT_TRUE(p.valid());
    EXPECT_EQ(p.tiltDegrees, 7.0);
    EXPECT_EQ(p.heightScale, 1.2);
    p.apply(o, placed);
    const ShapeMoments q = polygonMoments(placed);
    EXPECT_NEAR(q.area, e.area * 1.1 * 1.1, 1e-6 * e.area);
    EXPECT_NEAR(q.centroid.x, e.centroid.x + 3.0, 1e-9);
    EXPECT_NEAR(q.centroid.y, e.centroid.y - 2.0, 1e-9);
  }
  EXPECT_FALSE(momentPlacement(ShapeMoments{}, e, true, 0.0).valid());
  EXPECT_FALSE(momentPlacement(polygonMoments(o), e, true, 0.0, 0.0).valid());
  EXPECT_EQ(maskMoments(Mask(4, 4)).area, 0.0);
}

// The box placement (how tests draw targets of a known placement): at any tilt a similarity of the height-scaled
// polygon whose bounding box is the box.
TEST(BodyOutlineTest, BoxPlacementFillsTheBox) {
  const std::vector<const CanonicalModel*> models = {&fishA(), &fishB()};
  std::vector<glm::dvec2> o, tilted;
  blendBodyOutline(makeBodyBlendBasis(models), std::vector<double>{0.5, 0.5}, true, o);
  const RasterBox box{30, 40, 310, 170};
  for (const bool headRight : {true, false}) {
    for (const double tilt : {0.0, 3.0, -12.0, 18.0}) {
      placeInBox(o, box, headRight, tilt, tilted);
      ASSERT_EQ(tilted.size(), o.size());
      glm::dvec2 lo = tilted[0], hi = tilted[0];
      for (const glm::dvec2 q : tilted) lo = glm::min(lo, q), hi = glm::max(hi, q);
      EXPECT_NEAR(lo.x, box.x0, 1e-7);
      EXPECT_NEAR(lo.y, box.y0, 1e-7);
      EXPECT_NEAR(hi.x, box.x1, 1e-7);
      EXPECT_NEAR(hi.y, box.y1, 1e-7);
      const std::optional<BodyPlacement> p = placementForBox(o, box, headRight, tilt);
      ASSERT_TRUE(p);
      EXPECT_EQ(p->tiltDegrees, tilt);
      EXPECT_EQ(p->headRight, headRight);
    }
  }
  EXPECT_FALSE(placementForBox(o, box, true, 50.0));  // beyond the supported range
  // A box flatter than the tilt allows (tan 25 deg > 130 / 280: even a line at 25 degrees is too tall): no fit.
  EXPECT_FALSE(placementForBox(o, box, true, 25.0));
  EXPECT_FALSE(placementForBox(o, RasterBox{5, 5, 5, 9}, true, 3.0));
  EXPECT_FALSE(placementForBox(o, box, true, std::nan("")));
}

TEST(RasterTest, PixelCentreSampling) {
  // Rectangle [10.5, 20.5) x [5, 8]: centres 10.5 .. 19.5 (10 columns) of rows 5, 6, 7 (centres 5.5, 6.5, 7.5).
  const std::vector<glm::dvec2> rect = {{10.5, 5.0}, {20.5, 5.0}, {20.5, 8.0}, {10.5, 8.0}};
  const Mask m = rasterizePolygon(rect, 32, 16);
  EXPECT_EQ(m.area(), 30u);
  EXPECT_TRUE(m.at(10, 5));
  EXPECT_FALSE(m.at(20, 5));
  EXPECT_FALSE(m.at(9, 5));
  EXPECT_FALSE(m.at(10, 8));
  // Clipped at the borders.
  EXPECT_EQ(rasterizePolygon({{-5, -5}, {100, -5}, {100, 100}, {-5, 100}}, 32, 16).area(), 512u);
  // Non-finite polygon: nothing.
  EXPECT_EQ(rasterizePolygon({{0, 0}, {std::nan(""), 1}, {5, 5}}, 8, 8).area(), 0u);
}

TEST(RasterTest, FastXorEqualsRasterisedXor) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-10.0, 90.0);
  const Mask target = test::synthMask(80, 60, [](double x, double y) {
    return (x - 40) * (x - 40) / 900.0 + (y - 30) * (y - 30) / 400.0 <= 1.0;
  });
  const XorTarget t = makeXorTarget(target);
  EXPECT_EQ(t.area, target.area());
  EXPECT_EQ(t.box, (RasterBox{10, 10, 71, 51}));
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<glm::dvec2> poly(3 + trial % 9);
    for (glm::dvec2& p : poly) p = {U(rng), U(rng) * 0.7};
    EXPECT_EQ(cpuSilhouetteXor(poly, t), xorCount(rasterizePolygon(poly, 80, 60), target)) << trial;
  }
  EXPECT_EQ(cpuSilhouetteXor({}, t), t.area);
  EXPECT_EQ(codeOf([&] { makeXorTarget(Mask(8, 8)); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { makeXorTarget(Mask(8, 8, 255)); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { makeXorTarget(Mask()); }), ExitCode::DataErr);
  EXPECT_EQ(codeOf([&] { xorCount(Mask(8, 8), Mask(8, 9)); }), ExitCode::Usage);
}

TEST(RasterTest, PlaceInBoxFillsTheBox) {
  const CanonicalModel& a = fishA();
  const BodyBlendBasis basis = makeBodyBlendBasis({&a});
  std::vector<glm::dvec2> o, r, l;
  blendBodyOutline(basis, std::vector<double>{1.0}, true, o);
  const RasterBox box{20, 30, 320, 130};
  placeInBox(o, box, true, r);
  placeInBox(o, box, false, l);
  const Mask mr = rasterizePolygon(r, 341, 213), ml = rasterizePolygon(l, 341, 213);
  // The tips are single points: the rows through them may stop a pixel short of the box.
  for (const Mask* m : {&mr, &ml}) {
    const RasterBox b = maskBox(*m);
    EXPECT_NEAR(b.x0, box.x0, 2.0);
    EXPECT_NEAR(b.x1, box.x1, 2.0);
    EXPECT_NEAR(b.y0, box.y0, 1.0);
    EXPECT_NEAR(b.y1, box.y1, 1.0);
  }
  EXPECT_NEAR(static_cast<double>(mr.area()), static_cast<double>(ml.area()), 0.01 * mr.area());
  // Facing right the snout (the rounder, thicker end here is symmetric) lies at the right: the tail tip is left.
  EXPECT_LT(r[0].x, r[kCanonSections + 1].x);
  EXPECT_GT(l[0].x, l[kCanonSections + 1].x);
}

}  // namespace
}  // namespace fish
