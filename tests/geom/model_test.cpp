#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "geom/body_surface.h"
#include "geom/error.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"
#include "geom/section_edit.h"
#include "model_test_util.h"
#include "support/test_support.h"

using namespace fish;

namespace {

constexpr double kPi = std::numbers::pi;

using fish::test::codeOf;

void expectClosedOutward(const MeshData& m) {
  EXPECT_EQ(boundaryEdgeCount(m), 0u);
  EXPECT_EQ(eulerCharacteristic(m), 2);
  EXPECT_TRUE(isClosedTwoManifold(m));
  EXPECT_TRUE(isOutwardOriented(m));
  ASSERT_EQ(m.normals.size(), m.positions.size());
  ASSERT_EQ(m.uvs.size(), m.positions.size());
  for (const glm::vec3 n : m.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-4f);
  for (const glm::vec2 uv : m.uvs) {
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LE(uv.x, 1.0f);
    EXPECT_GE(uv.y, 0.0f);
    EXPECT_LE(uv.y, 1.0f);
  }
}

// Vertex normals point away from the body's inside: compare with the direction from the section centre.
void expectNormalsOutward(const FishModel& model, const MeshData& m) {
  const int S = model.params.sectionSamples;
  int bad = 0;
  for (std::size_t k = 0; k < model.sections.size(); ++k)
    for (int j = 0; j < S; ++j) {
      const std::size_t v = bodyRingVertex(kBodyCapRings + static_cast<int>(k), j, S);
      const glm::dvec3 c = photoToWorld(model, model.sections[k].center, 0.0);
      if (glm::dot(glm::dvec3(m.positions[v]) - c, glm::dvec3(m.normals[v])) <= 0.0) ++bad;
    }
  EXPECT_EQ(bad, 0);
}

TEST(EllipseSection, WithinHalfPercentOfTheEllipse) {
  for (int M : {5, 6, 8, 12, 16, 64}) {
    const double a = 50, b = 25;
    const ClosedBSpline s = ellipseSection(a, b, M);
    ASSERT_EQ(s.size(), M);
    double worst = 0;
    for (int i = 0; i < 2000; ++i) {
      const glm::dvec2 p = s.eval(i / 2000.0);
      // Radial deviation in the ellipse's normalised frame, times a: a bound on the distance relative to a.
      const double r = std::sqrt((p.x / a) * (p.x / a) + (p.y / b) * (p.y / b));
      worst = std::max(worst, std::abs(r - 1.0));
    }
    EXPECT_LT(worst, 0.005) << "M=" << M;
  }
  // Starts at the top and turns towards +v.
  const ClosedBSpline s = ellipseSection(10, 5, 8);
  EXPECT_NEAR(s.eval(0).y, 0.0, 1e-12);
  EXPECT_GT(s.eval(0).x, 9.9);
  EXPECT_GT(s.eval(0.1).y, 0.0);
  EXPECT_NEAR(s.eval(0.5).x, -s.eval(0).x, 1e-9);
}

// The loft of an elliptical outline (semi-axes A along x, B) has the volume of the ellipsoid (A, B, depthRatio B).
// K = 160 sections and S = 96 samples keep the polyhedral under-estimate (inscribed polygons, linear rings)
// below 0.3 %; the default K = 40, S = 32 are within 1.5 %.
TEST(BodyLoft, EllipsoidVolumeWithinOnePercent) {
  const double A = 200, B = 60;
  const Project p = test::ellipseProject(480, 180, 240.2, 90.4, A, B);
  ModelParams params;
  params.sections = 160;
  params.sectionSamples = 96;
  params.bodySplinePoints = 64;
  const FishModel model = buildModel(p, params);
  const MeshData mesh = bodyMesh(model);
  expectClosedOutward(mesh);
  const double expect = 4.0 / 3.0 * kPi * A * B * (params.depthRatio * B);
  EXPECT_NEAR(meshVolume(mesh) / expect, 1.0, 0.01) << meshVolume(mesh) << " vs " << expect;
  const MeshData coarse = bodyMesh(buildModel(p, ModelParams{}));
  EXPECT_NEAR(meshVolume(coarse) / expect, 1.0, 0.015);
  std::printf("ellipsoid volume ratio: K=160,S=96: %.5f; defaults: %.5f\n", meshVolume(mesh) / expect,
              meshVolume(coarse) / expect);
  // Depth scale scales the volume linearly.
  FishModel wide = model;
  wide.params.depthScale = 2.0;
  EXPECT_NEAR(meshVolume(bodyMesh(wide)) / meshVolume(mesh), 2.0, 1e-6);

  // Axis: horizontal through the centre, tail and snout at the ellipse's ends (mask edges).
  EXPECT_NEAR(model.axis.tiltDegrees, 0.0, 0.2);
  EXPECT_NEAR(model.axis.tail.y, 90.4, 0.5);
  EXPECT_NEAR(model.axis.length(), 2 * A, 1.5);
  // Sections: centred, a = B sqrt(1 - x^2 / A^2).
  for (const BodySection& s : model.sections) {
    const double x = (2 * s.s - 1) * model.axis.length() / 2;
    const double expectA = B * std::sqrt(std::max(0.0, 1 - x * x / (A * A)));
    EXPECT_NEAR(s.a, expectA, 1.0) << s.s;
    EXPECT_NEAR(s.center.y, 90.4, 0.5);
    EXPECT_DOUBLE_EQ(s.b, 0.5 * s.a);
  }
}

// The ends close the way the outline does: on an ellipsoid every vertex normal, the cap rings' and the apexes'
// included, is within a few degrees of the analytic one (a cone point at the snout would be tens of degrees off).
TEST(BodyLoft, EndsCloseRoundWithoutAConePoint) {
  const double A = 200, B = 60, C = 0.5 * B;
  const Project p = test::ellipseProject(480, 180, 240.2, 90.4, A, B);
  const FishModel model = buildModel(p, ModelParams{});
  const MeshData mesh = bodyMesh(model);
  expectClosedOutward(mesh);
  const glm::dvec3 centre = photoToWorld(model, {240.2, 90.4});
  double worst = 0.0, worstApex = 0.0;
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    const glm::dvec3 q = glm::dvec3(mesh.positions[i]) - centre;
    const glm::dvec3 g = glm::normalize(glm::dvec3(q.x / (A * A), q.y / (B * B), q.z / (C * C)));
    const double angle = std::acos(std::clamp(glm::dot(g, glm::dvec3(mesh.normals[i])), -1.0, 1.0)) * 180 / kPi;
    worst = std::max(worst, angle);
    if (i == 0 || i + 1 == mesh.positions.size()) worstApex = std::max(worstApex, angle);
  }
  std::printf("ellipsoid normals: worst %.2f deg, apexes %.2f deg\n", worst, worstApex);
  EXPECT_LT(worst, 12.0);
  EXPECT_LT(worstApex, 5.0);
}

// The paper's sections keep b = a / 2; the natural profile is thinner towards the tail and the paper's at the head.
TEST(BodyLoft, DepthProfiles) {
  const Project p = test::ellipseProject(480, 180, 240.2, 90.4, 200, 60);
  ModelParams paper, natural;
  natural.depthProfile = DepthProfile::Natural;
  const FishModel a = buildModel(p, paper), b = buildModel(p, natural);
  ASSERT_EQ(a.sections.size(), b.sections.size());
  for (std::size_t k = 0; k < a.sections.size(); ++k) {
    EXPECT_DOUBLE_EQ(a.sections[k].b, 0.5 * a.sections[k].a);
    EXPECT_NEAR(b.sections[k].b, 0.5 * naturalDepthFactor(b.sections[k].s) * b.sections[k].a, 1e-9);
  }
  EXPECT_NEAR(naturalDepthFactor(0.0), 0.45, 1e-12);
  EXPECT_NEAR(naturalDepthFactor(0.6), 1.0, 1e-12);
  EXPECT_NEAR(naturalDepthFactor(1.0), 1.0, 1e-12);
  for (double s = 0.0; s < 1.0; s += 0.05) EXPECT_LE(naturalDepthFactor(s), naturalDepthFactor(s + 0.05) + 1e-12);
  const double va = meshVolume(bodyMesh(a)), vb = meshVolume(bodyMesh(b));
  EXPECT_LT(vb, 0.95 * va);
  EXPECT_GT(vb, 0.6 * va);
  ModelParams bad;
  bad.depthProfile = static_cast<DepthProfile>(7);
  EXPECT_EQ(codeOf([&] { checkParams(bad); }), ExitCode::Usage);
  EXPECT_EQ(parseDepthProfile("natural"), DepthProfile::Natural);
  EXPECT_EQ(parseDepthProfile(depthProfileName(DepthProfile::Paper)), DepthProfile::Paper);
  EXPECT_FALSE(parseDepthProfile("Natural"));
}

// With a caudal fin, the body narrows in depth towards the tail so that it meets the fin's root without a step.
TEST(BodyLoft, TailTapersIntoTheCaudalFin) {
  Project p;
  const double cx = 250, cy = 150, A = 180, B = 60, cut = 110;  // the body ends in a straight cut at x = cut
  auto body = [=](double x, double y) {
    const double u = (x - cx) / A, v = (y - cy) / B;
    return x >= cut && u * u + v * v <= 1.0;
  };
  const double hCut = B * std::sqrt(1 - std::pow((cut - cx) / A, 2));
  auto caudal = [=](double x, double y) {  // a fan from the cut backwards
    if (x >= cut || x < cut - 60) return false;
    const double spread = hCut + (cut - x) * 0.8;
    return std::abs(y - cy) <= spread;
  };
  test::setPart(p, Part::Body, test::maskOf(500, 300, body));
  test::setPart(p, Part::Caudal, test::maskOf(500, 300, caudal));
  const FishModel m = buildModel(p, ModelParams{});
  ASSERT_EQ(m.fins.size(), 1u);
  ASSERT_TRUE(m.axis.headRight);
  const MeshData mesh = bodyMesh(m);
  expectClosedOutward(mesh);
  const double L = m.axis.length(), T = kDefaultFinThicknessPercent / 100 * L;
  // Largest depth of the rings at the tail end and in the middle.
  const int S = m.params.sectionSamples;
  auto ringDepth = [&](int r) {
    double z = 0;
    for (int j = 0; j < S; ++j) z = std::max(z, double(mesh.positions[bodyRingVertex(r, j, S)].z));
    return z;
  };
  EXPECT_LE(ringDepth(0), 0.5 * T * 1.1);  // the first cap ring: the fin's half-thickness
  const int midRing = kBodyCapRings + static_cast<int>(m.sections.size()) / 2;
  // Untouched beyond the taper (the ring's samples reach the section's b within the spline's 0.06 %).
  EXPECT_NEAR(ringDepth(midRing), m.sections[m.sections.size() / 2].b, 2e-3 * m.sections[m.sections.size() / 2].b);
  // Monotone towards the tail over the taper.
  for (int r = 1; r < kBodyCapRings + 8; ++r) EXPECT_LE(ringDepth(r - 1), ringDepth(r) + 1e-6) << r;
  // The caudal fin's root lies on the body and is about as thick as the body's end.
  const std::vector<FinMesh> fins = finMeshes(m);
  ASSERT_EQ(fins.size(), 1u);
  EXPECT_LE(maxFinRootGap(mesh, fins), 0.005 * L);
  double finZ = 0;
  for (const glm::vec3 q : fins[0].mesh.positions) finZ = std::max(finZ, double(q.z));
  EXPECT_NEAR(finZ, 0.5 * T, 0.15 * T);
  // Without the caudal fin the tail is not tapered.
  FishModel bare = m;
  bare.fins.clear();
  const MeshData bareMesh = bodyMesh(bare);
  double z0 = 0;
  for (int j = 0; j < S; ++j) z0 = std::max(z0, double(bareMesh.positions[bodyRingVertex(kBodyCapRings, j, S)].z));
  EXPECT_NEAR(z0, m.sections[0].b, 2e-3 * m.sections[0].b);
}

// Eyes: a lens on each flank, bulging out of the body, textured from the body texture at the eye.
TEST(Eyes, LensOnBothFlanks) {
  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  FishModel m = buildModel(p, ModelParams{});
  EXPECT_TRUE(eyeMeshes(m).empty());  // none found yet
  m.eye = EyeModel{{310, 95}, 8};
  const std::vector<MeshData> eyes = eyeMeshes(m);
  ASSERT_EQ(eyes.size(), 2u);
  const BodySurface surface(m);
  const double surfaceZ = surface.depthAt({310, 95}).z;
  for (std::size_t e = 0; e < 2; ++e) {
    const MeshData& eye = eyes[e];
    expectClosedOutward(eye);
    EXPECT_EQ(coincidentFaceCount(eye), 0u);
    const double sign = e == 0 ? 1.0 : -1.0;
    double top = -1e9;
    for (std::size_t i = 0; i < eye.positions.size(); ++i) {
      top = std::max(top, sign * eye.positions[i].z);
      const glm::dvec2 ph = glm::dvec2(eye.uvs[i]) * glm::dvec2(m.photoWidth, m.photoHeight) - 0.5;
      EXPECT_LE(glm::length(ph - glm::dvec2(310, 95)), 8.0 + 1e-3);
    }
    EXPECT_NEAR(top, surfaceZ + 0.3 * 8, 0.4);  // about 0.3 radius out of the surface
  }
  m.params.eyes = false;
  EXPECT_TRUE(eyeMeshes(m).empty());
  m.params.eyes = true;
  m.eye->radius = 0;
  EXPECT_EQ(codeOf([&] { checkModel(m); }), ExitCode::DataErr);
}

TEST(MeshQueries, DistanceAndCoincidentFaces) {
  // A unit tetrahedron.
  MeshData t;
  t.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  t.indices = {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3};
  EXPECT_NEAR(distanceToMesh(t, {0.2, 0.2, -2}), 2.0, 1e-12);          // below the base face
  EXPECT_NEAR(distanceToMesh(t, {-1, -1, 0}), std::sqrt(2.0), 1e-12);  // nearest the corner
  EXPECT_NEAR(distanceToMesh(t, {1, 1, 1}), 2 / std::sqrt(3.0), 1e-9);  // above the slanted face
  EXPECT_NEAR(distanceToMesh(t, {0.1, 0.1, 0.1}), 0.1, 1e-12);        // inside: to the nearest face
  EXPECT_TRUE(std::isinf(distanceToMesh(MeshData{}, {0, 0, 0})));
  EXPECT_TRUE(insideMesh(t, {0.1, 0.1, 0.1}));
  EXPECT_TRUE(insideMesh(t, {0.3, 0.3, 0.3}));
  EXPECT_FALSE(insideMesh(t, {0.4, 0.4, 0.4}));  // past the slanted face x + y + z = 1
  EXPECT_FALSE(insideMesh(t, {-0.1, 0.1, 0.1}));
  EXPECT_FALSE(insideMesh(t, {2, 0.1, 0.1}));
  EXPECT_EQ(coincidentFaceCount(t), 0u);
  // A face and its flipped copy (the old flat fins' two layers) coincide, also through a duplicated vertex; a copy
  // 1e-3 away does not.
  MeshData d = t;
  d.positions.push_back({1, 0, 0});
  d.indices.insert(d.indices.end(), {0, 4, 2});
  EXPECT_EQ(coincidentFaceCount(d), 1u);
  MeshData e = t;
  e.positions.push_back({1, 1e-3f, 0});
  e.indices.insert(e.indices.end(), {0, 4, 2});
  EXPECT_EQ(coincidentFaceCount(e), 0u);
}

TEST(BodyLoft, DefaultMeshIsClosedManifoldOutward) {
  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  const FishModel model = buildModel(p, ModelParams{});
  const MeshData mesh = bodyMesh(model);
  const std::size_t rings = 40 + 2 * kBodyCapRings;
  EXPECT_EQ(mesh.positions.size(), rings * 32 + 2);
  EXPECT_EQ(mesh.triangleCount(), 2u * rings * 32);
  expectClosedOutward(mesh);
  expectNormalsOutward(model, mesh);
  EXPECT_EQ(coincidentFaceCount(mesh), 0u);
  // UVs: each vertex samples the photo on its own axis-normal line, at its photo position on the flank (within
  // kRidgeTextureAngle of the ridge no more) and at most 0.11 of the half-height further in near the back and belly.
  const int S = 32;
  const glm::dvec2 n = model.axis.normalUp();
  for (int r = 0; r < static_cast<int>(rings); ++r) {
    double lo = 1e9, hi = -1e9;
    for (int j = 0; j < S; ++j) {
      const double u = glm::dot(worldToPhoto(model, glm::dvec3(mesh.positions[bodyRingVertex(r, j, S)])), n);
      lo = std::min(lo, u);
      hi = std::max(hi, u);
    }
    const double mid = 0.5 * (lo + hi), half = 0.5 * (hi - lo);
    for (int j = 0; j < S; ++j) {
      const std::size_t v = bodyRingVertex(r, j, S);
      const glm::dvec2 photo = worldToPhoto(model, glm::dvec3(mesh.positions[v]));
      const glm::dvec2 tex = glm::dvec2(mesh.uvs[v]) * glm::dvec2(model.photoWidth, model.photoHeight) - 0.5;
      EXPECT_NEAR(glm::dot(tex - photo, model.axis.direction()), 0.0, 1e-3);  // same axis position
      const double c = (glm::dot(photo, n) - mid) / half, ct = (glm::dot(tex, n) - mid) / half;
      if (std::abs(c) <= std::cos(kRidgeTextureAngle)) {
        EXPECT_NEAR(ct, c, 1e-4) << r << " " << j;
      } else {
        EXPECT_LE(std::abs(ct), std::abs(c) + 1e-4) << r << " " << j;
        EXPECT_GE(std::abs(ct), std::abs(c) - 0.11) << r << " " << j;
      }
    }
    // The first sample off the ridge is spread over at least 4 times the photo distance the projection gives it
    // (the stretch along the back): 1 - cos(360 / S) of the half-height.
    const double c1 = (glm::dot(worldToPhoto(model, glm::dvec3(mesh.positions[bodyRingVertex(r, 1, S)])), n) - mid) /
                      half;
    const glm::dvec2 t1 =
        glm::dvec2(mesh.uvs[bodyRingVertex(r, 1, S)]) * glm::dvec2(model.photoWidth, model.photoHeight) - 0.5;
    EXPECT_GE(1.0 - (glm::dot(t1, n) - mid) / half, 4.0 * (1.0 - c1)) << r;
  }
  // The two flanks share texture coordinates: (u, v) and (u, -v) map to the same photo point.
  for (int j = 1; j < S / 2; ++j) {
    const std::size_t a = bodyRingVertex(10, j, S), b = bodyRingVertex(10, S - j, S);
    EXPECT_NEAR(mesh.uvs[a].x, mesh.uvs[b].x, 1e-4);
    EXPECT_NEAR(mesh.uvs[a].y, mesh.uvs[b].y, 1e-4);
    EXPECT_NEAR(mesh.positions[a].z, -mesh.positions[b].z, 1e-3);
  }
}

TEST(BodyLoft, IncrementalMatchesFullBuild) {
  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  FishModel model = buildModel(p, ModelParams{});
  BodyLoft loft;
  loft.build(model);
  moveSectionControlPoint(model, 20, 2, model.sections[20].shape.control[2] * 1.3, true, 3);
  const MeshData& inc = loft.build(model);
  const MeshData full = bodyMesh(model);
  EXPECT_EQ(inc, full);
  expectClosedOutward(inc);
  // K change rebuilds the topology.
  model.params.sections = 12;
  rebuildSections(model);
  const MeshData& k12 = loft.build(model);
  EXPECT_EQ(k12.positions.size(), (12u + 2 * kBodyCapRings) * 32 + 2);
  expectClosedOutward(k12);
}

// An egg with its thick end on the left: the head is detected on the left, the mesh is still outward (the
// mirrored frame flips the winding).
TEST(BodyAxis, ThickerEndIsTheHead) {
  Project p;
  auto egg = [](bool thickLeft) {
    return test::maskOf(400, 200, [=](double x, double y) {
      const double u = (x - 200) / 150, v = (y - 100);
      if (std::abs(u) > 1) return false;
      const double h = 60 * std::sqrt(1 - u * u) * (thickLeft ? (1.2 - 0.4 * u) : (1.2 + 0.4 * u)) / 1.2;
      return std::abs(v) <= h;
    });
  };
  for (bool left : {true, false}) {
    test::setPart(p, Part::Body, egg(left));
    const FishModel m = buildModel(p, ModelParams{});
    EXPECT_EQ(m.axis.headRight, !left);
    EXPECT_EQ(m.axis.snout.x > m.axis.tail.x, !left);
    EXPECT_LT(m.axis.normalUp().y, 0.0);
    const MeshData mesh = bodyMesh(m);
    expectClosedOutward(mesh);
    expectNormalsOutward(m, mesh);
    // Override.
    ModelParams o;
    o.headRight = left;
    EXPECT_EQ(buildModel(p, o).axis.headRight, left);
    expectClosedOutward(bodyMesh(buildModel(p, o)));
  }
}

TEST(BodyAxis, TiltDetectedAndOverridden) {
  // An ellipse rotated by 10 degrees (snout lower on the right).
  const double th = 10 * kPi / 180;
  Project p;
  test::setPart(p, Part::Body, test::maskOf(400, 240, [=](double x, double y) {
    const double dx = x - 200, dy = y - 120;
    const double u = dx * std::cos(th) + dy * std::sin(th), v = -dx * std::sin(th) + dy * std::cos(th);
    return (u / 150) * (u / 150) + (v / 40) * (v / 40) <= 1;
  }));
  ModelParams params;
  params.headRight = true;
  FishModel m = buildModel(p, params);
  EXPECT_NEAR(m.axis.tiltDegrees, 10.0, 0.3);
  EXPECT_GT(m.axis.snout.y, m.axis.tail.y);
  EXPECT_NEAR(m.axis.direction().x, std::cos(th), 1e-3);
  params.headRight = false;
  m = buildModel(p, params);
  EXPECT_NEAR(m.axis.tiltDegrees, -10.0, 0.3);  // the snout (left) is higher than the tail
  EXPECT_LT(m.axis.snout.y, m.axis.tail.y);
  params.tiltDegrees = 0.0;
  m = buildModel(p, params);
  EXPECT_DOUBLE_EQ(m.axis.tiltDegrees, 0.0);
  EXPECT_NEAR(m.axis.direction().y, 0.0, 1e-12);
  expectClosedOutward(bodyMesh(m));
}

// A body with a dorsal fin on top, a pelvic fin below (paired) and a pectoral fin on the flank.
Project fishWithFins() {
  Project p;
  const double cx = 250, cy = 150, A = 180, B = 60;
  auto body = [=](double x, double y) {
    const double u = (x - cx) / A, v = (y - cy) / B;
    return u * u + v * v <= 1.0;
  };
  auto dorsal = [=](double x, double y) {  // triangle standing on the top outline, x in [200, 300]
    if (body(x, y)) return false;
    if (x < 200 || x > 300) return false;
    const double top = cy - B * std::sqrt(std::max(0.0, 1 - std::pow((x - cx) / A, 2)));
    return y < top && y > top - 50 * (1 - std::abs(x - 250) / 50);
  };
  auto pelvic = [=](double x, double y) {  // below the body, x in [260, 300]
    if (body(x, y)) return false;
    const double bot = cy + B * std::sqrt(std::max(0.0, 1 - std::pow((x - cx) / A, 2)));
    return x >= 260 && x <= 300 && y > bot && y < bot + 30 * (x - 255) / 45;
  };
  auto pectoral = [=](double x, double y) {  // a small ellipse on the flank, behind the head (head right)
    const double u = (x - 340) / 25, v = (y - 165) / 8;
    return u * u + v * v <= 1.0;
  };
  test::setPart(p, Part::Body, test::maskOf(500, 300, [&](double x, double y) { return body(x, y) && !pectoral(x, y); }));
  test::setPart(p, Part::Dorsal, test::maskOf(500, 300, dorsal));
  test::setPart(p, Part::Pelvic, test::maskOf(500, 300, pelvic));
  test::setPart(p, Part::Pectoral, test::maskOf(500, 300, pectoral));
  return p;
}

TEST(Fins, BaseLineDepthAndMeshes) {
  const Project p = fishWithFins();
  ModelParams params;
  params.headRight = true;
  const FishModel m = buildModel(p, params);
  ASSERT_EQ(m.fins.size(), 3u);
  for (const FinModel& f : m.fins) {
    EXPECT_LT(f.fitMeanError, 0.5) << partName(f.kind);
    const glm::dvec2 mid = 0.5 * (f.baseA + f.baseB);
    if (f.kind == Part::Dorsal) {
      EXPECT_FALSE(f.paired);
      EXPECT_EQ(f.depth, 0.0);
      // The base spans the triangle's foot on the body's top outline.
      EXPECT_NEAR(std::min(f.baseA.x, f.baseB.x), 200, 4);
      EXPECT_NEAR(std::max(f.baseA.x, f.baseB.x), 300, 4);
      EXPECT_NEAR(mid.y, 150 - 60 * std::sqrt(1 - std::pow(0 / 180.0, 2)), 4);
    } else if (f.kind == Part::Pelvic) {
      EXPECT_TRUE(f.paired);
      // On the belly outline; the depth is taken 10 % of the half-height inside: v = b sqrt(1 - 0.9^2).
      const double u = (mid.x - 250) / 180, b = 0.5 * 60 * std::sqrt(1 - u * u);
      EXPECT_NEAR(f.depth, b * std::sqrt(1 - 0.81), 1.5);
    } else if (f.kind == Part::Pectoral) {
      EXPECT_TRUE(f.paired);
      // On the flank: the base is across its snout-most end (the head is right: x from 365 - 0.15 * 50),
      // depth the body surface there.
      EXPECT_NEAR(mid.x, 358, 2);
      EXPECT_NEAR(mid.y, 165, 3);
      const double u = (mid.x - 250) / 180, a = 60 * std::sqrt(1 - u * u), du = 165 - 150;
      EXPECT_NEAR(f.depth, 0.5 * a * std::sqrt(1 - du * du / (a * a)), 1.5);
    }
  }
  const std::vector<FinMesh> meshes = finMeshes(m);
  ASSERT_EQ(meshes.size(), 5u);  // dorsal, pelvic + twin, pectoral + twin
  const MeshData body = bodyMesh(m);
  const BodySurface surface(m);
  const double L = m.axis.length();
  for (const FinMesh& fm : meshes) {
    SCOPED_TRACE(std::string(partName(fm.kind)) + (fm.twin ? " twin" : ""));
    const FinModel& fin = m.fins[fm.fin];
    EXPECT_EQ(fm.kind, fin.kind);
    // A thin closed solid, outward, without coincident faces (no front and back copy at one place).
    EXPECT_TRUE(isClosedTwoManifold(fm.mesh));
    EXPECT_TRUE(isOutwardOriented(fm.mesh));
    EXPECT_EQ(eulerCharacteristic(fm.mesh), 2);
    EXPECT_EQ(coincidentFaceCount(fm.mesh), 0u);
    for (const glm::vec3 n : fm.mesh.normals) EXPECT_NEAR(glm::length(n), 1.0f, 1e-4f);
    // Every UV is the photo position of a point inside the fin's outline (both sides show the photo's fin).
    const std::vector<glm::dvec2> poly = finPolygon(fin);
    const double polyArea = std::abs(polygonArea(poly));
    // The root lies on the body surface: within 0.5 % of the body length of the body mesh.
    const double T = fin.settings.thicknessPercent / 100.0 * L;
    ASSERT_GE(fm.root.size(), 2u);
    EXPECT_LE(maxFinRootGap(body, {fm}), 0.005 * L);
    // The root curve itself stays within a quarter of the root thickness of the surface (sunk, not floating).
    for (const FinRootSection& r : fm.root)
      EXPECT_LE(distanceToMesh(body, glm::dvec3(r.centre)), 0.26 * T + 1e-3);
    // Thickness: the dorsal fin lies in z = 0: its solid spans about the root thickness in z, and its rim
    // (outline points far from the root) is thin.
    if (fm.kind == Part::Dorsal) {
      double zmin = 1e9, zmax = -1e9;
      for (const glm::vec3 q : fm.mesh.positions) {
        zmin = std::min(zmin, double(q.z));
        zmax = std::max(zmax, double(q.z));
      }
      EXPECT_NEAR(zmax - zmin, T, 0.1 * T);
      EXPECT_NEAR(zmax, -zmin, 0.05 * T);
      // Seen from the side it covers the outline polygon's area, no more (front faces' projected area).
      double front = 0.0;
      for (std::size_t t = 0; t < fm.mesh.indices.size(); t += 3) {
        const glm::dvec3 a = fm.mesh.positions[fm.mesh.indices[t]], b = fm.mesh.positions[fm.mesh.indices[t + 1]],
                         c = fm.mesh.positions[fm.mesh.indices[t + 2]];
        const double z = 0.5 * glm::cross(b - a, c - a).z;
        if (z > 0) front += z;
      }
      EXPECT_NEAR(front, polyArea, 0.03 * polyArea);
      int rimChecked = 0;
      for (const glm::vec3 q : fm.mesh.positions) {
        const glm::dvec2 ph = worldToPhoto(m, glm::dvec3(q));
        double dOutline = 1e9;
        for (std::size_t i = 0; i < poly.size(); ++i) {
          const glm::dvec2 a = poly[i], b = poly[(i + 1) % poly.size()];
          const double t = std::clamp(glm::dot(ph - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
          dOutline = std::min(dOutline, glm::length(ph - (a + t * (b - a))));
        }
        if (dOutline < 0.05 && distanceToMesh(body, glm::dvec3(q)) > 20.0) {
          EXPECT_LT(std::abs(q.z), 0.02 * T);
          ++rimChecked;
        }
      }
      EXPECT_GT(rimChecked, 10);
    }
    // A paired fin lies on the flank: its front side is nowhere inside the body, except where it meets the body at
    // the root (by at most half its thickness); the twin mirrors it.
    if (fin.paired) {
      const double sign = fm.twin ? -1.0 : 1.0;
      int checked = 0;
      for (std::size_t i = 0; i < fm.mesh.positions.size(); ++i) {
        const glm::dvec3 q = fm.mesh.positions[i];
        if (sign * fm.mesh.normals[i].z <= 0.5f) continue;
        const double depth = surface.depthAt(worldToPhoto(m, glm::dvec3(q.x, q.y, 0.0))).z;
        double toRoot = 1e9;
        for (const FinRootSection& r : fm.root) toRoot = std::min(toRoot, glm::length(q - glm::dvec3(r.centre)));
        EXPECT_GE(sign * q.z, depth - (toRoot < 3 * T ? 0.5 * T : 1e-3)) << toRoot;
        checked += depth > 0 && toRoot >= 3 * T;
      }
      if (fm.kind == Part::Pectoral) {
        EXPECT_GT(checked, 0);  // it lies on the flank; the pelvic hangs below
      }
    }
  }
  for (std::size_t k = 0; k + 1 < meshes.size(); ++k)
    if (meshes[k + 1].twin) {
      ASSERT_EQ(meshes[k].mesh.positions.size(), meshes[k + 1].mesh.positions.size());
      for (std::size_t i = 0; i < meshes[k].mesh.positions.size(); ++i) {
        const glm::vec3 a = meshes[k].mesh.positions[i], b = meshes[k + 1].mesh.positions[i];
        EXPECT_EQ(a.x, b.x);
        EXPECT_EQ(a.z, -b.z);
      }
    }
  std::printf("fin root gap %.4f px (%.4f %% of the body length)\n", maxFinRootGap(body, meshes),
              100 * maxFinRootGap(body, meshes) / L);
}

TEST(Fins, TriangulationTilesThePolygon) {
  const FishModel m = [] {
    ModelParams params;
    params.headRight = true;
    return buildModel(fishWithFins(), params);
  }();
  for (const FinModel& f : m.fins) {
    const std::vector<glm::dvec2> poly = finPolygon(f);
    const std::vector<std::uint32_t> tri = triangulateSimplePolygon(poly);
    ASSERT_EQ(tri.size() % 3, 0u);
    EXPECT_LE(tri.size() / 3, poly.size() - 2);
    double sum = 0;
    for (std::size_t t = 0; t < tri.size(); t += 3) {
      const glm::dvec2 a = poly[tri[t]], b = poly[tri[t + 1]], c = poly[tri[t + 2]];
      const double ar = 0.5 * ((b - a).x * (c - a).y - (b - a).y * (c - a).x);
      EXPECT_GT(ar, 0.0);
      sum += ar;
    }
    EXPECT_NEAR(sum, std::abs(polygonArea(poly)), 1e-9 * std::abs(polygonArea(poly)));
  }
}

TEST(Triangulate, NonConvexPolygons) {
  // A comb (many reflex vertices), clockwise; and an L with collinear points.
  std::vector<glm::dvec2> comb;
  for (int i = 0; i < 10; ++i) {
    comb.push_back({i * 10.0, 0});
    comb.push_back({i * 10.0 + 5, 30});
  }
  comb.push_back({100, 0});
  comb.push_back({100, -10});
  comb.push_back({0, -10});
  std::reverse(comb.begin(), comb.end());
  const std::vector<glm::dvec2> ell = {{0, 0}, {5, 0}, {10, 0}, {10, 5}, {5, 5}, {5, 10}, {0, 10}, {0, 5}};
  for (const auto& poly : {comb, ell}) {
    const auto tri = triangulateSimplePolygon(poly);
    double sum = 0;
    for (std::size_t t = 0; t < tri.size(); t += 3) {
      const glm::dvec2 a = poly[tri[t]], b = poly[tri[t + 1]], c = poly[tri[t + 2]];
      const double ar = 0.5 * ((b - a).x * (c - a).y - (b - a).y * (c - a).x);
      EXPECT_GT(ar, 0.0);
      sum += ar;
    }
    EXPECT_NEAR(sum, std::abs(polygonArea(poly)), 1e-9);
  }
}

// N per fin kind: the kind's own setting wins over finSplinePoints, the others keep it; a kind's setting is checked.
TEST(Fins, SplinePointsPerFinKind) {
  const Project p = fishWithFins();
  ModelParams params;
  params.headRight = true;
  params.finSplinePoints = 12;
  params.finKindSplinePoints[partIndex(Part::Dorsal)] = 7;
  const FishModel m = buildModel(p, params);
  ASSERT_EQ(m.fins.size(), 3u);
  for (const FinModel& f : m.fins) {
    SCOPED_TRACE(std::string(partName(f.kind)));
    const std::size_t want = f.kind == Part::Dorsal ? 7u : 12u;
    EXPECT_EQ(f.outline.control.size(), want);
    EXPECT_EQ(params.finSplinePointsFor(f.kind), static_cast<int>(want));
  }
  for (auto set : std::vector<std::function<void(ModelParams&)>>{
           [](ModelParams& q) { q.finKindSplinePoints[partIndex(Part::Caudal)] = 5; },
           [](ModelParams& q) { q.finKindSplinePoints[partIndex(Part::Anal)] = 129; },
           [](ModelParams& q) { q.finKindSplinePoints[partIndex(Part::Body)] = 32; }}) {
    ModelParams q;
    set(q);
    EXPECT_EQ(codeOf([&] { checkParams(q); }), ExitCode::Usage);
  }
}

// The sliders move the fin rigidly away from its root; the root follows the body surface wherever it goes.
TEST(Fins, SettingsMoveTheFinAndKeepTheRootOnTheBody) {
  ModelParams params;
  params.headRight = true;
  FishModel m = buildModel(fishWithFins(), params);
  const MeshData body = bodyMesh(m);
  const double L = m.axis.length();
  std::size_t dorsal = 0;
  while (m.fins[dorsal].kind != Part::Dorsal) ++dorsal;
  auto meshOf = [&](const FishModel& mm) {
    for (const FinMesh& f : finMeshes(mm))
      if (f.fin == static_cast<int>(dorsal)) return f;
    return FinMesh{};
  };
  const FinMesh flat = meshOf(m);
  const std::size_t V = flat.mesh.positions.size();
  // Vertices far from the root (the root's snap onto the body has faded out there).
  std::vector<std::size_t> far;
  double reach = 0;
  for (const glm::vec3 q : flat.mesh.positions) reach = std::max(reach, distanceToMesh(body, glm::dvec3(q)));
  for (std::size_t i = 0; i < V; ++i)
    if (distanceToMesh(body, glm::dvec3(flat.mesh.positions[i])) > 0.6 * reach) far.push_back(i);
  ASSERT_GT(far.size(), 5u);
  // Along + up: a translation of the free part (world y is up); the root stays on the body.
  FishModel moved = m;
  moved.fins[dorsal].settings.along = 10;
  moved.fins[dorsal].settings.up = 5;
  const FinMesh mv = meshOf(moved);
  ASSERT_EQ(mv.mesh.positions.size(), V);
  for (std::size_t i : far) {
    EXPECT_NEAR(mv.mesh.positions[i].x - flat.mesh.positions[i].x, 10.0, 1e-3);
    EXPECT_NEAR(mv.mesh.positions[i].y - flat.mesh.positions[i].y, 5.0, 1e-3);
  }
  EXPECT_LE(maxFinRootGap(body, {mv}), 0.005 * L);
  // Tilt: rotation about the base midpoint, counter-clockwise in the side view.
  FishModel tilted = m;
  tilted.fins[dorsal].settings.tiltDegrees = 30;
  const FinMesh tl = meshOf(tilted);
  const glm::dvec3 mid = photoToWorld(m, 0.5 * (m.fins[dorsal].baseA + m.fins[dorsal].baseB));
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  for (std::size_t i : far) {
    const glm::dvec3 r0 = glm::dvec3(flat.mesh.positions[i]) - mid, r1 = glm::dvec3(tl.mesh.positions[i]) - mid;
    EXPECT_NEAR(r1.x, c * r0.x - s * r0.y, 1e-3);
    EXPECT_NEAR(r1.y, s * r0.x + c * r0.y, 1e-3);
  }
  EXPECT_LE(maxFinRootGap(body, {tl}), 0.005 * L);
  // Opening: the free part lifts towards +z; the root stays on the ridge.
  FishModel open = m;
  open.fins[dorsal].settings.openingDegrees = 90;
  const FinMesh op = meshOf(open);
  double maxZ = 0;
  for (const glm::vec3 q : op.mesh.positions) maxZ = std::max(maxZ, static_cast<double>(q.z));
  EXPECT_GT(maxZ, 40.0);
  EXPECT_LE(maxFinRootGap(body, {op}), 0.005 * L);
  EXPECT_TRUE(isOutwardOriented(op.mesh));
  // Thickness: twice the setting, twice as thick.
  FishModel thick = m;
  thick.fins[dorsal].settings.thicknessPercent = 2 * kDefaultFinThicknessPercent;
  const FinMesh th = meshOf(thick);
  auto span = [](const MeshData& md) {
    double lo = 1e9, hi = -1e9;
    for (const glm::vec3 q : md.positions) {
      lo = std::min(lo, double(q.z));
      hi = std::max(hi, double(q.z));
    }
    return hi - lo;
  };
  EXPECT_NEAR(span(th.mesh), 2 * span(flat.mesh), 1e-3 * span(flat.mesh));
  // Paired twin mirrors the opening.
  std::size_t pelvic = 0;
  while (m.fins[pelvic].kind != Part::Pelvic) ++pelvic;
  open.fins[pelvic].settings.openingDegrees = 30;
  for (const FinMesh& f : finMeshes(open)) {
    if (f.fin != static_cast<int>(pelvic)) continue;
    double z = 0;
    for (const glm::vec3 q : f.mesh.positions) z += q.z;
    EXPECT_EQ(z > 0, !f.twin);
  }
}

TEST(SectionEdit, MirrorPairingAndSymmetricDrag) {
  EXPECT_EQ(mirrorControlPoint(0, 8), 0);
  EXPECT_EQ(mirrorControlPoint(1, 8), 7);
  EXPECT_EQ(mirrorControlPoint(2, 8), 6);
  EXPECT_EQ(mirrorControlPoint(3, 8), 5);
  EXPECT_EQ(mirrorControlPoint(4, 8), 4);
  EXPECT_EQ(mirrorControlPoint(2, 7), 5);
  // The built section really is mirror-symmetric under that pairing.
  const ClosedBSpline s = ellipseSection(40, 20, 8);
  for (int j = 0; j < 8; ++j) {
    const glm::dvec2 a = s.control[j], b = s.control[mirrorControlPoint(j, 8)];
    EXPECT_NEAR(a.x, b.x, 1e-9);
    EXPECT_NEAR(a.y, -b.y, 1e-9);
  }

  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  FishModel m = buildModel(p, ModelParams{});
  const FishModel before = m;
  const glm::dvec2 old = m.sections[20].shape.control[2];
  const glm::dvec2 target = old + glm::dvec2(3, 7);
  SectionRange r = moveSectionControlPoint(m, 20, 2, target, true, 0);
  EXPECT_EQ(r, (SectionRange{20, 20}));
  EXPECT_EQ(m.sections[20].shape.control[2], target);
  const glm::dvec2 mirrored = m.sections[20].shape.control[6];
  const glm::dvec2 oldMirror = before.sections[20].shape.control[6];
  EXPECT_NEAR(mirrored.x, oldMirror.x + 3, 1e-9);
  EXPECT_NEAR(mirrored.y, oldMirror.y - 7, 1e-9);
  EXPECT_NEAR(mirrored.x, target.x, 1e-9);  // still mirror-symmetric
  EXPECT_NEAR(mirrored.y, -target.y, 1e-9);
  for (int j : {0, 1, 3, 4, 5, 7}) EXPECT_EQ(m.sections[20].shape.control[j], before.sections[20].shape.control[j]);
  for (int k : {19, 21}) EXPECT_EQ(m.sections[k], before.sections[k]);
  EXPECT_NE(bodyMesh(m), bodyMesh(before));

  // A point on the u axis moves along u only under symmetry.
  FishModel top = before;
  moveSectionControlPoint(top, 5, 0, before.sections[5].shape.control[0] + glm::dvec2(2, 4), true, 0);
  EXPECT_NEAR(top.sections[5].shape.control[0].x, before.sections[5].shape.control[0].x + 2, 1e-9);
  EXPECT_NEAR(top.sections[5].shape.control[0].y, 0.0, 1e-9);

  // Asymmetric: only the dragged point.
  FishModel asym = before;
  moveSectionControlPoint(asym, 20, 2, target, false, 0);
  EXPECT_EQ(asym.sections[20].shape.control[6], before.sections[20].shape.control[6]);
}

TEST(SectionEdit, FalloffOntoNeighbours) {
  EXPECT_DOUBLE_EQ(falloffWeight(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(falloffWeight(1, 0), 0.0);
  EXPECT_DOUBLE_EQ(falloffWeight(4, 3), 0.0);
  EXPECT_GT(falloffWeight(1, 3), falloffWeight(2, 3));
  EXPECT_GT(falloffWeight(3, 3), 0.0);
  EXPECT_DOUBLE_EQ(falloffWeight(-2, 3), falloffWeight(2, 3));

  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  FishModel m = buildModel(p, ModelParams{});
  const FishModel before = m;
  const glm::dvec2 d(0, 6);
  const SectionRange r = moveSectionControlPoint(m, 1, 2, before.sections[1].shape.control[2] + d, true, 3);
  EXPECT_EQ(r, (SectionRange{0, 4}));  // clipped at the tail end
  for (int k = 0; k <= 6; ++k) {
    const double w = falloffWeight(k - 1, 3);
    const glm::dvec2 moved = m.sections[k].shape.control[2] - before.sections[k].shape.control[2];
    EXPECT_NEAR(moved.y, w * d.y, 1e-9) << k;
    const glm::dvec2 mir = m.sections[k].shape.control[6] - before.sections[k].shape.control[6];
    EXPECT_NEAR(mir.y, -w * d.y, 1e-9) << k;
  }
  EXPECT_EQ(codeOf([&] { moveSectionControlPoint(m, 40, 0, {0, 0}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { moveSectionControlPoint(m, 0, 8, {0, 0}); }), ExitCode::Usage);
  EXPECT_EQ(codeOf([&] { moveSectionControlPoint(m, 0, 1, {std::nan(""), 0}); }), ExitCode::Usage);
  EXPECT_EQ(pickSectionControlPoint(m.sections[10], m.sections[10].shape.control[3] + glm::dvec2(0.5, 0), 2.0), 3);
  EXPECT_EQ(pickSectionControlPoint(m.sections[10], glm::dvec2(1e4, 0), 2.0), -1);
}

TEST(SectionEdit, PairedFinFollowsTheSurface) {
  ModelParams params;
  params.headRight = true;
  FishModel m = buildModel(fishWithFins(), params);
  std::size_t pec = 0;
  while (m.fins[pec].kind != Part::Pectoral) ++pec;
  const double d0 = m.fins[pec].depth;
  const int k = static_cast<int>(m.axis.param(0.5 * (m.fins[pec].baseA + m.fins[pec].baseB)) * m.params.sections);
  // Push the near-side flank of the sections around the fin outwards.
  for (int j : {1, 2, 3}) {
    const glm::dvec2 c = m.sections[k].shape.control[j];
    moveSectionControlPoint(m, k, j, c + glm::dvec2(0, 10), true, 2);
  }
  EXPECT_GT(m.fins[pec].depth, d0 + 3);
}

TEST(BuildModel, BadInputs) {
  // Body not segmented; fins without a body.
  Project empty;
  EXPECT_EQ(codeOf([&] { buildModel(empty, {}); }), ExitCode::DataErr);
  Project finOnly;
  test::setPart(finOnly, Part::Dorsal, test::ellipseMask(100, 100, 50, 50, 20, 10));
  EXPECT_EQ(codeOf([&] { buildModel(finOnly, {}); }), ExitCode::DataErr);
  try {
    buildModel(finOnly, {});
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("fins without a body"), std::string::npos) << e.what();
  }
  // Too few contour points.
  Project tiny = test::ellipseProject(100, 100, 50, 50, 2, 1);
  EXPECT_LT(tiny.part(Part::Body).contour.size(), 16u);
  EXPECT_EQ(codeOf([&] { buildModel(tiny, {}); }), ExitCode::DataErr);
  // Touching the border.
  Project border = test::ellipseProject(200, 100, 100, 50, 100, 30);
  EXPECT_EQ(codeOf([&] { buildModel(border, {}); }), ExitCode::DataErr);
  // A fin touching the border.
  Project finBorder = test::ellipseProject(200, 100, 100, 50, 60, 20);
  test::setPart(finBorder, Part::Caudal, test::maskOf(200, 100, [](double x, double y) { return x < 30 && y > 40 && y < 60; }));
  EXPECT_EQ(codeOf([&] { buildModel(finBorder, {}); }), ExitCode::DataErr);
  // A self-intersecting outline: a bow-tie contour (drawn directly; a traced mask never crosses itself).
  Project bow = test::ellipseProject(200, 200, 100, 100, 60, 40);
  Contour c;
  for (int i = 0; i < 60; ++i) c.push_back({40 + 2 * i, 40 + i});   // (40, 40) -> (158, 99)
  for (int i = 0; i < 60; ++i) c.push_back({160, 100 - i});         // up the right side
  for (int i = 0; i < 60; ++i) c.push_back({160 - 2 * i, 40 + i});  // (160, 40) -> (42, 99): crosses the first leg
  for (int i = 0; i < 60; ++i) c.push_back({40, 100 - i});          // up the left side
  bow.part(Part::Body).contour = c;
  EXPECT_EQ(codeOf([&] { buildModel(bow, {}); }), ExitCode::DataErr);
  // Parameters out of range.
  const Project ok = test::ellipseProject(400, 200, 200, 100, 150, 50);
  for (auto set : std::vector<std::function<void(ModelParams&)>>{
           [](ModelParams& p) { p.sections = 0; }, [](ModelParams& p) { p.sections = 100000; },
           [](ModelParams& p) { p.sectionPoints = 0; }, [](ModelParams& p) { p.sectionPoints = 1000; },
           [](ModelParams& p) { p.sectionSamples = 2; }, [](ModelParams& p) { p.bodySplinePoints = 3; },
           [](ModelParams& p) { p.finSplinePoints = 1000; }, [](ModelParams& p) { p.depthScale = std::nan(""); },
           [](ModelParams& p) { p.depthRatio = 0; }, [](ModelParams& p) { p.tiltDegrees = 80.0; }}) {
    ModelParams params;
    set(params);
    EXPECT_EQ(codeOf([&] { checkParams(params); }), ExitCode::Usage);
    EXPECT_EQ(codeOf([&] { buildModel(ok, params); }), ExitCode::Usage);
  }
  EXPECT_EQ(codeOf([&] { buildModel(ok, {}); }), ExitCode::Ok);
}

TEST(BuildModel, RebuildKeepsFinsAndAppliesParams) {
  ModelParams params;
  params.headRight = true;
  FishModel m = buildModel(fishWithFins(), params);
  m.fins[0].settings.along = 7;
  m.params.sections = 20;
  m.params.sectionPoints = 12;
  rebuildSections(m);
  ASSERT_EQ(m.sections.size(), 20u);
  EXPECT_EQ(m.sections[3].shape.size(), 12);
  EXPECT_EQ(m.fins.size(), 3u);
  EXPECT_EQ(m.fins[0].settings.along, 7);
  expectClosedOutward(bodyMesh(m));
  const std::vector<glm::vec3> curve = sectionCurveWorld(m, 5, 50);
  ASSERT_EQ(curve.size(), 50u);
  for (const glm::vec3 q : curve) {
    const glm::dvec2 ph = worldToPhoto(m, glm::dvec3(q));
    EXPECT_NEAR(std::abs(m.axis.param(ph) - m.sections[5].s), 0.0, 1e-6);
  }
}

}  // namespace

namespace {

TEST(CheckModel, BuiltModelsPassDamagedOnesThrow) {
  ModelParams params;
  params.headRight = true;
  const FishModel good = buildModel(fishWithFins(), params);
  EXPECT_EQ(codeOf([&] { checkModel(good); }), ExitCode::Ok);
  std::vector<std::function<void(FishModel&)>> damage = {
      [](FishModel& m) { m.photoWidth = 0; },
      [](FishModel& m) { m.params.sections = 0; },
      [](FishModel& m) { m.sections.pop_back(); },
      [](FishModel& m) { m.sections[3].shape.control[1].x = std::nan(""); },
      [](FishModel& m) { m.sections[3].shape.control.pop_back(); },
      [](FishModel& m) { m.bodyOutline.control.resize(2); },
      [](FishModel& m) { m.axis.snout = m.axis.tail; },
      [](FishModel& m) { m.fins[0].settings.openingDegrees = std::numeric_limits<double>::infinity(); },
      [](FishModel& m) { m.fins[0].kind = Part::Body; },
      [](FishModel& m) { m.bodyTexture = Image(3, 3, 4); },
      [](FishModel& m) { std::swap(m.sections[1], m.sections[2]); },
  };
  for (std::size_t i = 0; i < damage.size(); ++i) {
    FishModel m = good;
    damage[i](m);
    EXPECT_EQ(codeOf([&] { checkModel(m); }), ExitCode::DataErr) << "damage " << i;
  }
}

TEST(SectionEdit, SectionAtPhotoPoint) {
  const Project p = test::ellipseProject(400, 200, 200, 100, 150, 50);
  const FishModel m = buildModel(p, ModelParams{});
  for (int k : {0, 7, 20, 39}) EXPECT_EQ(sectionAt(m, m.sections[k].center), k);
  EXPECT_EQ(sectionAt(m, m.axis.tail - 10.0 * m.axis.direction()), 0);
  EXPECT_EQ(sectionAt(m, m.axis.snout + 10.0 * m.axis.direction()), 39);
}

}  // namespace
