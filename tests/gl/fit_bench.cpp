// Weight fitting in the paper's setting (Tamiya & Dobashi, section 5): 11 database models, a 341x213 body mask,
// eps 0.001, t 0.00002, 315 iterations of method (a) (fish::paperGradientDescent inside fish::fitBlendToMask), and
// method (b) (simplex descent): time and evaluations until it reaches (a)'s final E. Plus the cost of one E on each
// XOR counting path of gl::SilhouetteEvaluator, batched (32 silhouettes per draw) and on the CPU. Prints figures only;
// nothing is asserted.
//
// Database (built in-process, as `fishmodel build` does: tests/support/fit_loo.h): the 7 shared fish of
// FISH_DATA_DIR plus 4 canonical-frame variants (clownfish taper_tail, coraltrout taper_head, dolphinfish arch,
// moonwrasse sag). Target: giraffe_cichlid_01's body mask (its own model is in the database) resized to 341x213 (box
// filter), the facing known (--head right). Run:
//   build/tests/gl/fit_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "geom/blend.h"
#include "geom/fit.h"
#include "gl/context.h"
#include "gl/silhouette_evaluator.h"
#include "support/fit_loo.h"

namespace {

using namespace fish;
using namespace fish::gl;

constexpr int kTargetW = 341, kTargetH = 213;

struct Setup {
  std::unique_ptr<Context> context = createHeadlessContext();
  std::vector<test::NamedModel> models;
  Mask target;
  glm::ivec2 photo{0};
  double paperFinalE = -1.0;

  Setup() {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<test::SharedFish> fishes;
    for (const std::string& name : test::looFishNames()) fishes.push_back(test::buildSharedFish(name));
    for (const test::SharedFish& f : fishes) {
      models.push_back({f.name, f.canonical});
      if (f.name == "giraffe_cichlid_01") {
        target = resampleMask(f.body, kTargetW, kTargetH);
        photo = {f.body.width, f.body.height};
      }
    }
    auto variant = [&](const char* fish, const char* kind) {
      for (const test::SharedFish& f : fishes)
        if (f.name == fish)
          for (test::NamedModel& v : test::looVariants(f.name, f.canonical))
            if (v.name == f.name + "_" + kind) models.push_back(std::move(v));
    };
    variant("clownfish", "taper_tail");
    variant("coraltrout", "taper_head");
    variant("dolphinfish", "arch");
    variant("moonwrasse", "sag");
    std::printf("renderer: %s\ndatabase: %zu models built in %.1f s; target %dx%d, %zu px inside\n",
                context->description().c_str(), models.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), target.width,
                target.height, target.area());
  }
  std::vector<const CanonicalModel*> pointers() const { return test::modelPointers(models); }
  BlendFitOptions options(FitMethod method) const {
    BlendFitOptions o;
    o.method = method;
    o.facing = Facing::Right;
    o.photoSize = photo;
    return o;
  }
};

Setup& setup() {
  // As `fishmodel fit` does (an explicit LP_NUM_THREADS wins: LP_NUM_THREADS=2 fit_bench times llvmpipe's default
  // on 2 cores).
  preferSingleThreadedRasterizer();
  static Setup s;  // one context and database for the whole run
  return s;
}

// Placed outlines of 23 weight vectors around the uniform blend (an iteration of the paper's method), moment
// placement.
std::vector<std::vector<glm::dvec2>> probeOutlines(const Setup& s, std::size_t count) {
  const std::vector<const CanonicalModel*> ptrs = s.pointers();
  const BodyBlendBasis basis = makeBodyBlendBasis(ptrs);
  const ShapeMoments target = maskMoments(s.target);
  std::vector<std::vector<glm::dvec2>> out(count);
  std::vector<double> w(ptrs.size());
  std::vector<glm::dvec2> outline;
  for (std::size_t k = 0; k < count; ++k) {
    for (std::size_t i = 0; i < w.size(); ++i) w[i] = 1.0 / double(w.size()) + (i == k % w.size() ? 1e-3 : 0.0);
    blendBodyOutline(basis, w, true, outline);
    momentPlacement(polygonMoments(outline), target, true, 0.0).apply(outline, out[k]);
  }
  return out;
}

// E per silhouette: one at a time by a counting path, or batched.
void BM_Evaluate(benchmark::State& state, CountPath path, bool batched) {
  Setup& s = setup();
  GpuSilhouetteObjective objective(s.target, path);
  objective.setBatched(batched);
  const std::vector<std::vector<glm::dvec2>> outlines = probeOutlines(s, 23);
  std::vector<double> e(outlines.size());
  for (auto _ : state) objective.errors(outlines, e);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(outlines.size()));
  state.counters["us_per_E"] = benchmark::Counter(double(outlines.size()) * state.iterations() * 1e-6,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK_CAPTURE(BM_Evaluate, batched, CountPath::Readback, true)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Evaluate, readback, CountPath::Readback, false)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Evaluate, occlusion, CountPath::OcclusionQuery, false)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Evaluate, compute, CountPath::Compute, false)->Unit(benchmark::kMicrosecond)->UseRealTime();
// For comparison, no GPU: geom's CPU count of the same outlines (fish::CpuSilhouetteObjective).
void BM_EvaluateCpuOracle(benchmark::State& state) {
  Setup& s = setup();
  CpuSilhouetteObjective objective(s.target);
  const std::vector<std::vector<glm::dvec2>> outlines = probeOutlines(s, 23);
  std::vector<double> e(outlines.size());
  for (auto _ : state) objective.errors(outlines, e);
  state.counters["us_per_E"] = benchmark::Counter(double(outlines.size()) * state.iterations() * 1e-6,
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_EvaluateCpuOracle)->Unit(benchmark::kMicrosecond)->UseRealTime();

void printFit(const char* what, const BlendFitResult& r) {
  std::printf("%s: %.3f s, %lld evaluations, %.1f us per E (placement included), %d iterations, E %g -> %g, IoU %.4f, "
              "tilt %.2f deg, height scale %.3f\n",
              what, r.seconds, static_cast<long long>(r.evaluations), 1e6 * r.seconds / double(r.evaluations),
              r.iterations, r.errors.front(), r.errors.back(), r.iou, r.placement.tiltDegrees,
              r.placement.heightScale);
}

// Method (a), the paper's setting, the facing known.
void BM_PaperFit(benchmark::State& state, bool batched) {
  Setup& s = setup();
  BlendFitResult r;
  for (auto _ : state) {
    GpuSilhouetteObjective objective(s.target);
    objective.setBatched(batched);
    r = fitBlendToMask(s.pointers(), objective, s.options(FitMethod::Paper));
  }
  s.paperFinalE = r.errors.back();
  state.counters["seconds"] = r.seconds;
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["IoU"] = r.iou;
  printFit(batched ? "paper (a), batched" : "paper (a), one E per draw", r);
}
BENCHMARK_CAPTURE(BM_PaperFit, batched, true)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_PaperFit, single, false)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Method (b) as `fishmodel fit --head right` runs it: when it first reaches (a)'s final E (run after BM_PaperFit) and
// its own end.
void BM_SimplexFit(benchmark::State& state, bool fitTilt) {
  Setup& s = setup();
  double reachSeconds = -1.0;
  long long reachEvaluations = -1;
  BlendFitResult r;
  for (auto _ : state) {
    GpuSilhouetteObjective objective(s.target);
    BlendFitOptions o = s.options(FitMethod::Simplex);
    o.fitTilt = fitTilt;
    const auto t0 = std::chrono::steady_clock::now();
    o.callback = [&](int, double e, std::span<const double>) {
      if (reachSeconds < 0 && s.paperFinalE >= 0 && e <= s.paperFinalE)
        reachSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return true;
    };
    r = fitBlendToMask(s.pointers(), objective, o);
  }
  for (std::size_t i = 0; i < r.errors.size(); ++i)
    if (s.paperFinalE >= 0 && r.errors[i] <= s.paperFinalE) {
      reachEvaluations = static_cast<long long>(r.evaluationsAt[i]);
      break;
    }
  state.counters["seconds"] = r.seconds;
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["IoU"] = r.iou;
  printFit(fitTilt ? "simplex (b)" : "simplex (b) without tilt", r);
  std::printf("  reached the paper's final E %g after %.3f s and %lld evaluations (-1: never)\n", s.paperFinalE,
              reachSeconds, reachEvaluations);
}
BENCHMARK_CAPTURE(BM_SimplexFit, with_tilt, true)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SimplexFit, no_tilt, false)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
BENCHMARK_MAIN();
