// Model benchmarks (issue 3, section 8): rebuild after one section drag (target <= 2 ms), model from contours
// (target <= 50 ms), fin meshes; a blend with fins re-attached (issue 9). Prints milliseconds; asserts nothing.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "geom/blend.h"
#include "geom/contour.h"
#include "geom/model_builder.h"
#include "geom/section_edit.h"
#include "seg/image_io.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

// The coral trout's whole-fish truth mask as the body, plus a synthetic dorsal, pelvic and caudal cut from it so
// the fin path is exercised too: the mask's pixels above/below/behind the body's bounding ellipse.
Project coralTrout() {
  const fs::path dir = fs::path(FISH_DATA_DIR) / "coraltrout";
  Project p;
  PartState& body = p.part(Part::Body);
  body.mask = seg::loadMask(dir / "fish_mask.png");
  body.contour = traceOuterContour(body.mask);
  return p;
}

// A body with fins: ellipse body (half-height B), triangle dorsal, pelvic below, pectoral on the flank, caudal behind.
Project syntheticFish(double B = 60) {
  Project p;
  const int w = 600, h = 300;
  const double cx = 300, cy = 150, A = 200;
  auto body = [=](double x, double y) { return std::pow((x - cx) / A, 2) + std::pow((y - cy) / B, 2) <= 1.0; };
  auto edge = [=](double x) { return B * std::sqrt(std::max(0.0, 1 - std::pow((x - cx) / A, 2))); };
  auto set = [&](Part part, auto inside) {
    Mask m(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) m.set(x, y, inside(x, y));
    p.part(part).mask = m;
    p.part(part).contour = traceOuterContour(m);
    // A textured cut-out (alpha = mask), so the blend benchmarks pay for fin textures too.
    Image tex(w, h, 4);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        std::uint8_t* t = tex.at(x, y);
        t[0] = static_cast<std::uint8_t>(x);
        t[1] = static_cast<std::uint8_t>(y);
        t[2] = 128;
        t[3] = m.at(x, y) ? 255 : 0;
      }
    p.part(part).texture = std::move(tex);
  };
  auto pect = [](double x, double y) { return std::pow((x - 400) / 30, 2) + std::pow((y - 165) / 9, 2) <= 1; };
  set(Part::Body, [&](double x, double y) { return body(x, y) && !pect(x, y); });
  set(Part::Dorsal, [&](double x, double y) {
    return !body(x, y) && x > 240 && x < 360 && y < cy - edge(x) && y > cy - edge(x) - 60 * (1 - std::abs(x - 300) / 60);
  });
  set(Part::Pelvic, [&](double x, double y) {
    return !body(x, y) && x > 320 && x < 370 && y > cy + edge(x) && y < cy + edge(x) + 35 * (x - 315) / 55;
  });
  set(Part::Caudal, [&](double x, double y) {
    return !body(x, y) && x > 60 && x < 120 && std::abs(y - cy) < 10 + (120 - x) * 1.2;
  });
  set(Part::Pectoral, pect);
  return p;
}

void BM_RebuildAfterDrag(benchmark::State& state) {
  ModelParams params;  // K = 40, M = 8, S = 32
  FishModel m = buildModel(coralTrout(), params);
  BodyLoft loft;
  loft.build(m);
  int i = 0;
  for (auto _ : state) {
    const int k = 20;
    const glm::dvec2 c = m.sections[k].shape.control[2];
    moveSectionControlPoint(m, k, 2, c + glm::dvec2(0.0, (i++ & 1) ? 0.5 : -0.5), true, 3);
    benchmark::DoNotOptimize(loft.build(m).positions.data());
  }
  state.counters["triangles"] = static_cast<double>(loft.mesh().triangleCount());
}
BENCHMARK(BM_RebuildAfterDrag)->Unit(benchmark::kMillisecond);

// The same drag through the stateless bodyMesh() (topology rebuilt each time).
void BM_RebuildAfterDragFullTopology(benchmark::State& state) {
  FishModel m = buildModel(coralTrout(), ModelParams{});
  int i = 0;
  for (auto _ : state) {
    const glm::dvec2 c = m.sections[20].shape.control[2];
    moveSectionControlPoint(m, 20, 2, c + glm::dvec2(0.0, (i++ & 1) ? 0.5 : -0.5), true, 3);
    MeshData mesh = bodyMesh(m);
    benchmark::DoNotOptimize(mesh.positions.data());
  }
}
BENCHMARK(BM_RebuildAfterDragFullTopology)->Unit(benchmark::kMillisecond);

// Contours -> model (body spline fit with refits, axis, sections, fin fits and attachment) + body and fin meshes.
void BM_ModelFromContours(benchmark::State& state) {
  const Project p = coralTrout();
  std::size_t points = p.part(Part::Body).contour.size();
  for (auto _ : state) {
    FishModel m = buildModel(p, ModelParams{});
    MeshData body = bodyMesh(m);
    std::vector<FinMesh> fins = finMeshes(m);
    benchmark::DoNotOptimize(body.positions.data());
    benchmark::DoNotOptimize(fins.data());
  }
  state.counters["contour_points"] = static_cast<double>(points);
}
BENCHMARK(BM_ModelFromContours)->Unit(benchmark::kMillisecond);

void BM_ModelFromContoursWithFins(benchmark::State& state) {
  const Project p = syntheticFish();
  for (auto _ : state) {
    FishModel m = buildModel(p, ModelParams{});
    MeshData body = bodyMesh(m);
    std::vector<FinMesh> fins = finMeshes(m);
    benchmark::DoNotOptimize(body.positions.data());
    benchmark::DoNotOptimize(fins.data());
  }
}
BENCHMARK(BM_ModelFromContoursWithFins)->Unit(benchmark::kMillisecond);

void BM_FinMeshes(benchmark::State& state) {
  const FishModel m = buildModel(syntheticFish(), ModelParams{});
  for (auto _ : state) {
    std::vector<FinMesh> fins = finMeshes(m);
    benchmark::DoNotOptimize(fins.data());
  }
  state.counters["fins"] = static_cast<double>(m.fins.size());
}
BENCHMARK(BM_FinMeshes)->Unit(benchmark::kMillisecond);

// A blend of two fish with fins, as the editor's blend preview recomputes it per slider step: blend() (fins
// re-attached on the blended body: Arg 1; a one-hot blend, nothing re-attached: Arg 0) and fromCanonical + meshes.
void BM_BlendWithFins(benchmark::State& state) {
  const CanonicalModel a = toCanonical(buildModel(syntheticFish(), ModelParams{}));
  const CanonicalModel b = toCanonical(buildModel(syntheticFish(40), ModelParams{}));
  const std::vector<double> w = state.range(0) ? std::vector<double>{0.5, 0.5} : std::vector<double>{1.0, 0.0};
  for (auto _ : state) {
    const CanonicalModel c = blend({&a, &b}, w);
    benchmark::DoNotOptimize(c.fins.data());
  }
}
BENCHMARK(BM_BlendWithFins)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_BlendPreviewModel(benchmark::State& state) {
  const CanonicalModel a = toCanonical(buildModel(syntheticFish(), ModelParams{}));
  const CanonicalModel b = toCanonical(buildModel(syntheticFish(40), ModelParams{}));
  for (auto _ : state) {
    const FishModel m = fromCanonical(blend({&a, &b}, {0.5, 0.5}));
    MeshData body = bodyMesh(m);
    std::vector<FinMesh> fins = finMeshes(m);
    benchmark::DoNotOptimize(body.positions.data());
    benchmark::DoNotOptimize(fins.data());
  }
}
BENCHMARK(BM_BlendPreviewModel)->Unit(benchmark::kMillisecond);

void BM_FitBodySpline(benchmark::State& state) {
  const Project p = coralTrout();
  const std::vector<glm::dvec2> pts = outlinePointsFromContour(p.part(Part::Body).contour);
  const int n = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(fitClosedBSpline(pts, n, 3).meanError);
}
BENCHMARK(BM_FitBodySpline)->Arg(32)->Arg(256)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
