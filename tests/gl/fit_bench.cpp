// Weight fitting in the paper's setting (Tamiya & Dobashi, section 5): 11 database models, a 341x213 body mask,
// eps 0.001, t 0.00002, 315 iterations of method (a) (fish::paperGradientDescent), and method (b)
// (fish::simplexDescent): time and evaluations until it reaches (a)'s final E. Plus the cost of one E evaluation on
// each XOR counting path of gl::SilhouetteEvaluator. Prints figures only; nothing is asserted.
//
// Database (built in-process, as `fishmodel build` does: GrabCut on each part's scribbles, fish::buildModel, then
// fish::toCanonical): the 7 shared fish of FISH_DATA_DIR, plus 4 variants made in the canonical frame so that their
// side silhouettes differ from every original:
//   clownfish_taper     heights (section centre offsets, radii u, outline y) x (1.3 - 0.6 x): deeper tail,
//                       thinner head (x = 0 tail, 1 snout)
//   dolphinfish_arched  centre line raised by 0.04 sin(pi x) body lengths (an arched back, a flatter belly)
//   coraltrout_taper    heights x (0.7 + 0.6 x): thinner tail, deeper head
//   moonwrasse_flip     mirrored top-bottom (y -> -y: back and belly swapped)
// (A uniform height scale would be no variant: the bounding-box placement takes it away.)
// Target: giraffe_cichlid_01's body mask (GrabCut of its body scribble; its body axis is the least tilted, 0.9
// degrees: the canonical frame takes the tilt away, the target keeps it) resized to 341x213 (box filter). Run:
//   build/tests/gl/fit_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "geom/blend.h"
#include "geom/model_builder.h"
#include "geom/optimize.h"
#include "geom/project.h"
#include "gl/context.h"
#include "gl/silhouette_evaluator.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace {

using namespace fish;
using namespace fish::gl;
namespace fs = std::filesystem;

constexpr int kTargetW = 341, kTargetH = 213;

Project segmentFish(const fs::path& dir) {
  Project project;
  project.photoPath = (dir / "photo.png").string();
  project.photo = seg::loadPhoto(dir / "photo.png");
  for (Part p : kAllParts) {
    const fs::path s = dir / ("scribble_" + std::string(partName(p)) + ".png");
    if (!fs::exists(s)) continue;
    project.part(p).baseLabels = seg::loadScribble(s, project.photo.width, project.photo.height);
    seg::segmentProjectPart(project, p, seg::GrabCutOptions{});
  }
  return project;
}

// Heights scaled by f(x) (x along the canonical axis).
template <class F>
CanonicalModel scaleHeights(CanonicalModel c, F f) {
  for (int k = 0; k < kCanonSections; ++k) {
    const double s = f((k + 0.5) / kCanonSections);
    c.sections[k].offset *= s;
    c.sections[k].a *= std::abs(s);
    for (glm::dvec2& p : c.sections[k].shape) p.x *= s;
  }
  for (glm::dvec2& p : c.outline) p.y *= f(p.x);
  for (CanonicalFin& fin : c.fins) fin.attach.y *= f(fin.attach.x);
  return c;
}

// Centre line raised by g(x) body lengths.
template <class G>
CanonicalModel raiseCentre(CanonicalModel c, G g) {
  for (int k = 0; k < kCanonSections; ++k) c.sections[k].offset += g((k + 0.5) / kCanonSections);
  for (glm::dvec2& p : c.outline) p.y += g(p.x);
  for (CanonicalFin& fin : c.fins) fin.attach.y += g(fin.attach.x);
  return c;
}

struct Setup {
  std::unique_ptr<Context> context = createHeadlessContext();
  std::vector<std::string> names;
  std::vector<CanonicalModel> models;
  Mask target;
  double paperFinalE = -1.0;

  Setup() {
    const auto t0 = std::chrono::steady_clock::now();
    const fs::path data = FISH_DATA_DIR;
    for (const char* fish : {"clown_loach_01", "clownfish", "coraltrout", "dolphinfish", "giraffe_cichlid_01",
                             "moonwrasse", "yellow_gourami_01"}) {
      const Project project = segmentFish(data / fish);
      models.push_back(toCanonical(buildModel(project, ModelParams{})));
      names.push_back(fish);
      if (std::string(fish) == "giraffe_cichlid_01") target = resampleMask(project.part(Part::Body).mask, kTargetW, kTargetH);
    }
    auto byName = [&](const char* n) {
      for (std::size_t i = 0; i < names.size(); ++i)
        if (names[i] == n) return models[i];
      return models[0];
    };
    models.push_back(scaleHeights(byName("clownfish"), [](double x) { return 1.3 - 0.6 * x; }));
    names.push_back("clownfish_taper");
    models.push_back(raiseCentre(byName("dolphinfish"), [](double x) { return 0.04 * std::sin(3.14159265358979 * x); }));
    names.push_back("dolphinfish_arched");
    models.push_back(scaleHeights(byName("coraltrout"), [](double x) { return 0.7 + 0.6 * x; }));
    names.push_back("coraltrout_taper");
    models.push_back(scaleHeights(byName("moonwrasse"), [](double) { return -1.0; }));
    names.push_back("moonwrasse_flip");
    std::printf("renderer: %s\ndatabase: %zu models built in %.1f s; target %dx%d, %zu px inside\n",
                context->description().c_str(), models.size(),
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), target.width,
                target.height, target.area());
    // Each model alone against the target (E and IoU of its silhouette; tilt of its body axis in the photo).
    BodyBlendObjective objective(pointers(), target);
    for (std::size_t i = 0; i < models.size(); ++i) {
      std::vector<double> w(models.size(), 0.0);
      w[i] = 1.0;
      std::printf("  %-20s tilt %6.2f deg  alone: E %6.0f  IoU %.4f\n", names[i].c_str(), models[i].frame.tiltDegrees,
                  objective(w), fish::iou(objective.render(w), objective.evaluator().target()));
    }
  }
  std::vector<const CanonicalModel*> pointers() const {
    std::vector<const CanonicalModel*> p;
    for (const CanonicalModel& m : models) p.push_back(&m);
    return p;
  }
};

Setup& setup() {
  // As `fishmodel fit` does (an explicit LP_NUM_THREADS wins: LP_NUM_THREADS=2 fit_bench times llvmpipe's default
  // on 2 cores).
  preferSingleThreadedRasterizer();
  static Setup s;  // one context and database for the whole run
  return s;
}

// One E evaluation at the uniform start (outline blend + ~80 triangles + count), per counting path.
Mask cropToBox(const Mask& m) {
  const PixelBox b = maskBounds(m);
  Mask out(b.width(), b.height());
  for (int y = 0; y < b.height(); ++y)
    for (int x = 0; x < b.width(); ++x) out.set(x, y, m.at(b.x0 + x, b.y0 + y));
  return out;
}

void BM_Evaluate(benchmark::State& state, CountPath path, int divide = 1) {
  Setup& s = setup();
  const Mask target = divide == 1 ? s.target : divide < 0 ? cropToBox(s.target)
                                             : resampleMask(s.target, kTargetW / divide, kTargetH / divide);
  BodyBlendObjective objective(s.pointers(), target, path);
  std::vector<double> w(s.models.size(), 1.0 / double(s.models.size()));
  double e = 0;
  int i = 0;
  for (auto _ : state) {
    w[i % w.size()] += (i % 2 ? -1e-3 : 1e-3);  // a new shape every call, as in the fit
    ++i;
    e = objective(w);
  }
  state.counters["E"] = e;
}
BENCHMARK_CAPTURE(BM_Evaluate, readback, CountPath::Readback)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Evaluate, occlusion, CountPath::OcclusionQuery)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_Evaluate, compute, CountPath::Compute)->Unit(benchmark::kMicrosecond)->UseRealTime();
// For comparison, no GPU: geom's CPU count of the same outline (fish::cpuSilhouetteXor, per-row prefix sums).
void BM_EvaluateCpuOracle(benchmark::State& state) {
  Setup& s = setup();
  const BodyBlendBasis basis = makeBodyBlendBasis(s.pointers());
  const XorTarget target = makeXorTarget(s.target);
  std::vector<double> w(s.models.size(), 1.0 / double(s.models.size()));
  std::vector<glm::dvec2> outline, raster;
  double e = 0;
  int i = 0;
  for (auto _ : state) {
    w[i % w.size()] += (i % 2 ? -1e-3 : 1e-3);
    ++i;
    blendBodyOutline(basis, w, true, outline);
    placeInBox(outline, target.box, true, raster);
    e = double(cpuSilhouetteXor(raster, target));
  }
  state.counters["E"] = e;
}
BENCHMARK(BM_EvaluateCpuOracle)->Unit(benchmark::kMicrosecond)->UseRealTime();
// The same E on the target cropped to its bounding box (the only pixels that can differ).
BENCHMARK_CAPTURE(BM_Evaluate, readback_cropped, CountPath::Readback, -1)->Unit(benchmark::kMicrosecond)->UseRealTime();
// The fixed cost: the same at a quarter of the size each way (85x53), readback path.
BENCHMARK_CAPTURE(BM_Evaluate, readback_85x53, CountPath::Readback, 4)->Unit(benchmark::kMicrosecond)->UseRealTime();

// Method (a), the paper's setting.
void BM_PaperFit(benchmark::State& state) {
  Setup& s = setup();
  BodyFitResult r;
  for (auto _ : state) {
    BodyFitOptions opt;
    opt.method = std::string(kPaperMethod);
    opt.eps = 0.001;
    opt.step = 0.00002;
    opt.iterations = 315;
    r = fitBodyBlend(s.pointers(), s.target, opt);
  }
  s.paperFinalE = r.errors.back();
  state.counters["seconds"] = r.seconds;
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["ms_per_eval"] = 1e3 * r.seconds / double(r.evaluations);
  state.counters["E0"] = r.errors.front();
  state.counters["E_final"] = r.errors.back();
  state.counters["IoU"] = r.iou;
  std::printf("paper (a): %.3f s, %lld evaluations, %.3f ms/eval, E %g -> %g, IoU %.4f\n", r.seconds,
              static_cast<long long>(r.evaluations), 1e3 * r.seconds / double(r.evaluations), r.errors.front(),
              r.errors.back(), r.iou);
}
BENCHMARK(BM_PaperFit)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// Method (b) as `fishmodel fit` runs it (fitBodyBlend: facing, weights on the simplex, then the joint tilt): when it
// first reaches (a)'s final E (run after BM_PaperFit) and its own end, with evaluations counted by
// BodyFitResult::evaluationsAt.
void BM_SimplexFit(benchmark::State& state, bool jointTilt) {
  Setup& s = setup();
  double reachSeconds = -1.0;
  long long reachEvaluations = -1;
  BodyFitResult r;
  for (auto _ : state) {
    BodyFitOptions opt;
    opt.method = std::string(kSimplexMethod);
    opt.jointTilt = jointTilt;
    const auto t0 = std::chrono::steady_clock::now();
    opt.callback = [&](int, double e, std::span<const double>) {
      if (reachSeconds < 0 && s.paperFinalE >= 0 && e <= s.paperFinalE)
        reachSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return true;
    };
    r = fitBodyBlend(s.pointers(), s.target, opt);
  }
  for (std::size_t i = 0; i < r.errors.size(); ++i)
    if (s.paperFinalE >= 0 && r.errors[i] <= s.paperFinalE) {
      reachEvaluations = static_cast<long long>(r.evaluationsAt[i]);
      break;
    }
  state.counters["seconds"] = r.seconds;
  state.counters["evaluations"] = double(r.evaluations);
  state.counters["E_final"] = r.errors.back();
  state.counters["IoU"] = r.iou;
  state.counters["tilt_deg"] = r.tiltDegrees;
  state.counters["reach_paper_E_s"] = reachSeconds;
  state.counters["reach_paper_E_evals"] = double(reachEvaluations);
  std::printf("simplex (b)%s: %.3f s, %lld evaluations, %d iterations, E %g -> %g, IoU %.4f, tilt %.4f deg; reached "
              "the paper's final E %g after %.3f s and %lld evaluations (-1: never)\n",
              jointTilt ? "" : " without tilt", r.seconds, static_cast<long long>(r.evaluations), r.iterations,
              r.errors.front(), r.errors.back(), r.iou, r.tiltDegrees, s.paperFinalE, reachSeconds, reachEvaluations);
}
BENCHMARK_CAPTURE(BM_SimplexFit, joint_tilt, true)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(BM_SimplexFit, weights_only, false)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
BENCHMARK_MAIN();
