// Blends of real fish: the shared photo set's whole-fish truth masks built as bodies (one left-facing), put into the
// canonical layout, blended, and fitted back from a target rendered with known weights — method (b) against (a).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "geom/blend.h"
#include "geom/contour.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"
#include "geom/optimize.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;

namespace fish {
namespace {

std::vector<CanonicalModel> sharedModels(std::vector<std::string>& names) {
  std::vector<CanonicalModel> out;
  for (const std::string& n : test::sharedFishNames("fish_mask.png")) {
    Project p;
    PartState& body = p.part(Part::Body);
    body.mask = seg::loadMask(fs::path(FISH_DATA_DIR) / n / "fish_mask.png");
    body.contour = traceOuterContour(body.mask);
    out.push_back(toCanonical(buildModel(p, ModelParams{})));
    names.push_back(n);
  }
  return out;
}

TEST(SharedFishBlend, CanonicalRoundTripAndBlend) {
  std::vector<std::string> names;
  const std::vector<CanonicalModel> models = sharedModels(names);
  if (models.size() < 3) GTEST_SKIP() << "no shared data";
  std::vector<const CanonicalModel*> ptrs;
  for (const CanonicalModel& m : models) ptrs.push_back(&m);
  for (std::size_t i = 0; i < models.size(); ++i) {
    const FishModel m = fromCanonical(models[i]);
    EXPECT_NO_THROW(checkModel(m)) << names[i];
    EXPECT_TRUE(isOutwardOriented(bodyMesh(m))) << names[i];
    // The canonical outline spans x in [0, 1] (tail to snout) whichever way the fish faces.
    double lo = 1e9, hi = -1e9;
    for (const glm::dvec2 p : models[i].outline) {
      lo = std::min(lo, p.x);
      hi = std::max(hi, p.x);
    }
    EXPECT_NEAR(lo, 0.0, 0.01) << names[i];
    EXPECT_NEAR(hi, 1.0, 0.01) << names[i];
  }
  const std::vector<double> uniform(models.size(), 1.0);
  const FishModel mix = fromCanonical(blend(ptrs, uniform));
  const MeshData mesh = bodyMesh(mix);
  EXPECT_TRUE(isClosedTwoManifold(mesh));
  EXPECT_TRUE(isOutwardOriented(mesh));
}

TEST(SharedFishBlend, KnownWeightRecovery) {
  std::vector<std::string> names;
  const std::vector<CanonicalModel> models = sharedModels(names);
  if (models.size() < 3) GTEST_SKIP() << "no shared data";
  const std::size_t n = models.size();
  std::vector<const CanonicalModel*> ptrs;
  for (const CanonicalModel& m : models) ptrs.push_back(&m);
  const BodyBlendBasis basis = makeBodyBlendBasis(ptrs);
  // Known weights on three of the fish.
  std::vector<double> truth(n, 0.0);
  truth[0] = 0.5;
  truth[n / 2] = 0.3;
  truth[n - 1] = 0.2;
  std::vector<glm::dvec2> o, placed;
  blendBodyOutline(basis, truth, true, o);
  placeInBox(o, RasterBox{30, 40, 310, 170}, true, placed);
  const Mask targetMask = rasterizePolygon(placed, 341, 213);
  const XorTarget target = makeXorTarget(targetMask);
  const Objective E = [&](std::span<const double> w) {
    blendBodyOutline(basis, w, true, o);
    placeInBox(o, target.box, true, placed);
    return static_cast<double>(cpuSilhouetteXor(placed, target));
  };
  auto render = [&](const std::vector<double>& w) {
    blendBodyOutline(basis, w, true, o);
    placeInBox(o, target.box, true, placed);
    return rasterizePolygon(placed, 341, 213);
  };
  const std::vector<double> start(n, 1.0 / static_cast<double>(n));
  const auto t0 = std::chrono::steady_clock::now();
  const OptimizeResult a = paperGradientDescent(E, start, 0.001, 0.00002, 315);
  const auto t1 = std::chrono::steady_clock::now();
  const OptimizeResult b = simplexDescent(E, start);
  const auto t2 = std::chrono::steady_clock::now();
  double l1 = 0.0;
  for (std::size_t i = 0; i < n; ++i) l1 += std::abs(b.weights[i] - truth[i]);
  std::printf("[ figures  ] %zu shared fish, 341x213: start E %.0f | paper (a): E %.0f, %lld evaluations, %.3f s | "
              "simplex (b): E %.0f, %lld evaluations, %.3f s, L1 %.4f, IoU %.5f\n",
              n, a.errors.front(), a.errors.back(), static_cast<long long>(a.evaluations),
              std::chrono::duration<double>(t1 - t0).count(), b.errors.back(), static_cast<long long>(b.evaluations),
              std::chrono::duration<double>(t2 - t1).count(), l1, iou(render(b.weights), targetMask));
  EXPECT_LT(b.errors.back(), a.errors.back());
  EXPECT_LT(b.evaluations, a.evaluations);
  EXPECT_GE(iou(render(b.weights), targetMask), 0.99);
  EXPECT_LE(l1, 0.05);
}

}  // namespace
}  // namespace fish
