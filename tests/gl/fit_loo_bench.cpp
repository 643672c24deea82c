// The blend fit on fish it has never seen (issue 9): leave-one-out on the 7 shared fish, both methods, at the
// photo's size and at the paper's 341x213; then a 100-model database and the paper's setting. Prints figures only;
// the quality floors are asserted by tests/app/fit_loo_test.cpp (through the CLI) and nothing here asserts time.
//
// For each target fish: database = the other 6 fish + 5 variants of each (tests/support/fit_loo.h: 36 models, the
// top 12 fitted), target = its segmented body mask (resampled for 341x213). fish::fitBlendToMask with the GPU
// objective and --head auto, as `fishmodel fit` runs it; the saved model (fish::placeBlend, written as .glb and read
// back) is rendered with the project's renderer (side view, silhouette, body only, at the fit size: `fishmodel render
// OUT.glb --silhouette --body-only [--size 341x213]`) and its IoU against the (resampled) target printed next to the
// one the fit reported. Baselines with the same alignment and the chosen facing: uniform weights over the whole
// database (iterations 0) and the best single model (each one-hot start, iterations 0, the best IoU).
//
// Then the timings: a 100-model database (6 fish x 17 variants, the first 100; giraffe_cichlid_01, the target at
// 341x213, is not in it), top 12, --head auto and a known facing, both evaluators; the paper's setting (11 models:
// the 7 fish and 4 variants, 341x213, eps 0.001, t 0.00002, 315 iterations, the facing known and auto), the GPU
// evaluator batched (32 silhouettes per draw) and one per draw, and the CPU rasteriser.
//   build/tests/gl/fit_loo_bench [--quick] [--cpu] [--no-loo] [--no-timings] [--fish NAME] [--top-k K]
//   (--quick: the leave-one-out of simplex at 341x213 only; --cpu: the leave-one-out with the CPU evaluator)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "geom/blend.h"
#include "geom/fit.h"
#include "gl/context.h"
#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "gl/silhouette_evaluator.h"
#include "io/model_file.h"
#include "support/fit_loo.h"

namespace {

using namespace fish;
namespace fs = std::filesystem;

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// `fishmodel render MODEL --silhouette --body-only --size W x H` in-process.
Mask renderBody(const FishModel& model, int width, int height) {
  gl::ModelRenderer renderer;
  renderer.setModel(model);
  gl::RenderStyle style;
  style.silhouette = true;
  style.bodyOnly = true;
  style.background = {0.0f, 0.0f, 0.0f, 0.0f};
  gl::RenderTarget target = gl::RenderTarget::create({width, height});
  renderer.render(target, gl::ViewParams::photoFrame(), style);
  return gl::readSilhouette(target);
}

struct Row {
  std::string fish;
  bool facingRight = false;
  double eLeft = 0, eRight = 0, iou = 0, rendered = 0, uniform = 0, oneHot = 0, seconds = 0;
  std::string oneHotName;
};

}  // namespace

int main(int argc, char** argv) {
  bool quick = false, cpuOnly = false, noTimings = false, noLoo = false;
  int topK = kDefaultTopK;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    if (std::strcmp(argv[i], "--cpu") == 0) cpuOnly = true;
    if (std::strcmp(argv[i], "--no-timings") == 0) noTimings = true;
    if (std::strcmp(argv[i], "--no-loo") == 0) noLoo = true;
    if (std::strcmp(argv[i], "--top-k") == 0 && i + 1 < argc) topK = std::atoi(argv[++i]);
    if (std::strcmp(argv[i], "--fish") == 0 && i + 1 < argc) only = argv[++i];
  }
  gl::preferSingleThreadedRasterizer();
  std::unique_ptr<gl::Context> context = gl::createHeadlessContext();
  std::printf("renderer: %s\n", context->description().c_str());
  const auto tb = std::chrono::steady_clock::now();
  std::vector<test::SharedFish> fishes;
  for (const std::string& name : test::looFishNames()) fishes.push_back(test::buildSharedFish(name));
  std::printf("7 shared fish built in %.1f s\n", since(tb));
  const fs::path scratch = fs::temp_directory_path() / ("fit_loo_bench_" + std::to_string(::getpid()));
  std::error_code ec;
  fs::create_directories(scratch, ec);

  for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
    for (const bool paperSize : {false, true}) {
      if (noLoo || (quick && (method != FitMethod::Simplex || !paperSize))) continue;
      std::printf("\n== %s, %s ==\n", std::string(fitMethodName(method)).c_str(),
                  paperSize ? "341x213" : "photo size");
      std::printf("%-19s %-6s %8s %8s %8s %8s %8s %8s %7s %6s  %s\n", "fish", "facing", "E left", "E right", "IoU fit",
                  "IoU glb", "uniform", "one-hot", "seconds", "evals", "best single model");
      std::vector<Row> rows;
      for (std::size_t t = 0; t < fishes.size(); ++t) {
        const test::SharedFish& f = fishes[t];
        if (!only.empty() && f.name != only) continue;
        const std::vector<test::NamedModel> db = test::looDatabase(fishes, t);
        const std::vector<const CanonicalModel*> models = test::modelPointers(db);
        const Mask target = paperSize ? resampleMask(f.body, 341, 213) : f.body;
        std::unique_ptr<SilhouetteObjective> objectivePtr;  // as `fishmodel fit [--evaluator cpu]`
        if (cpuOnly)
          objectivePtr = std::make_unique<CpuSilhouetteObjective>(target);
        else
          objectivePtr = std::make_unique<gl::GpuSilhouetteObjective>(target);
        SilhouetteObjective& objective = *objectivePtr;
        BlendFitOptions o;
        o.topK = topK;
        o.method = method;
        o.photoSize = {f.body.width, f.body.height};
        const BlendFitResult r = fitBlendToMask(models, objective, o);
        Row row;
        row.fish = f.name;
        row.facingRight = r.headRight == test::looHeadRight(f.name);
        row.eLeft = r.errorLeft.value_or(-1);
        row.eRight = r.errorRight.value_or(-1);
        row.iou = r.iou;
        row.seconds = r.seconds;
        const fs::path glb = scratch / (f.name + ".glb");
        io::saveModel(placeBlend(models, r.weights, r.placement, f.body.width, f.body.height), glb);
        row.rendered = iou(renderBody(io::loadModel(glb), target.width, target.height), target);
        // Baselines: the same alignment, weights held.
        BlendFitOptions b = o;
        b.iterations = 0;
        b.facing = r.headRight ? Facing::Right : Facing::Left;
        b.topK = kMaxTopK;
        row.uniform = fitBlendToMask(models, objective, b).iou;
        for (std::size_t i = 0; i < models.size(); ++i) {
          b.start.assign(models.size(), 0.0);
          b.start[i] = 1.0;
          const double v = fitBlendToMask(models, objective, b).iou;
          if (v > row.oneHot) {
            row.oneHot = v;
            row.oneHotName = db[i].name;
          }
        }
        std::printf("%-19s %-6s %8.0f %8.0f %8.4f %8.4f %8.4f %8.4f %7.2f %6lld  %s\n", row.fish.c_str(),
                    row.facingRight ? "right" : "WRONG", row.eLeft, row.eRight, row.iou, row.rendered, row.uniform,
                    row.oneHot, row.seconds, static_cast<long long>(r.evaluations), row.oneHotName.c_str());
        std::fflush(stdout);
        rows.push_back(row);
      }
      double mean = 0, minIou = 1;
      int right = 0;
      for (const Row& row : rows) {
        mean += row.rendered / double(rows.size());
        minIou = std::min(minIou, row.rendered);
        right += row.facingRight;
      }
      std::printf("facing right %d/%zu, re-rendered IoU mean %.4f, min %.4f\n", right, rows.size(), mean, minIou);
    }
  }

  // ---- timings ----
  if (!noTimings) {
    std::vector<test::NamedModel> big;
    for (const test::SharedFish& f : fishes) {
      if (f.name == "giraffe_cichlid_01") continue;
      big.push_back({f.name, f.canonical});
      for (test::NamedModel& v : test::looVariants(f.name, f.canonical, /*heightScales=*/true)) big.push_back(v);
      // More of them: stronger tapers and arches, and flipped variants.
      const double pi = std::numbers::pi;
      big.push_back({f.name + "_taper_tail2", test::scaleHeights(f.canonical, [](double x) { return 0.6 + 0.8 * x; })});
      big.push_back({f.name + "_taper_head2", test::scaleHeights(f.canonical, [](double x) { return 1.4 - 0.8 * x; })});
      auto bow = [pi](double a) { return [pi, a](double x) { return a * std::sin(pi * x); }; };
      big.push_back({f.name + "_arch2", test::raiseCentre(f.canonical, bow(0.06))});
      big.push_back({f.name + "_sag2", test::raiseCentre(f.canonical, bow(-0.06))});
      const CanonicalModel flipped = test::flipVertically(f.canonical);
      big.push_back({f.name + "_flip_taper_tail",
                     test::scaleHeights(flipped, [](double x) { return 0.75 + 0.5 * x; })});
      big.push_back({f.name + "_flip_taper_head",
                     test::scaleHeights(flipped, [](double x) { return 1.25 - 0.5 * x; })});
      big.push_back({f.name + "_flip_arch", test::raiseCentre(flipped, bow(0.03))});
      big.push_back({f.name + "_flip_sag", test::raiseCentre(flipped, bow(-0.03))});
      big.push_back({f.name + "_flip_deep", test::scaleHeights(flipped, [](double) { return 1.15; })});
    }
    big.resize(std::min<std::size_t>(big.size(), 100));
    const test::SharedFish* giraffe = nullptr;
    for (const test::SharedFish& f : fishes)
      if (f.name == "giraffe_cichlid_01") giraffe = &f;
    const Mask target = resampleMask(giraffe->body, 341, 213);
    const std::vector<const CanonicalModel*> models = test::modelPointers(big);
    gl::GpuSilhouetteObjective objective(target);
    CpuSilhouetteObjective cpu(target);
    std::printf("\n== %zu-model database (giraffe_cichlid_01 not in it), target giraffe_cichlid_01 at 341x213 ==\n",
                big.size());
    for (const bool gpu : {true, false})
      for (const Facing facing : {Facing::Auto, Facing::Right})
        for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
          BlendFitOptions o;
          o.method = method;
          o.facing = facing;
          o.photoSize = {giraffe->body.width, giraffe->body.height};
          const BlendFitResult r = fitBlendToMask(models, gpu ? static_cast<SilhouetteObjective&>(objective) : cpu, o);
          std::printf("%s, %-7s --head %-5s: %.3f s, %lld evaluations (%.1f us per E), IoU %.4f, facing %s\n",
                      gpu ? "GPU" : "CPU", std::string(fitMethodName(method)).c_str(),
                      std::string(facingName(facing)).c_str(), r.seconds, static_cast<long long>(r.evaluations),
                      1e6 * r.seconds / double(r.evaluations), r.iou, r.headRight ? "right" : "left");
        }
  }
  if (!noTimings) {
    // The paper's setting: 7 fish + 4 variants, the target giraffe_cichlid_01 in it (as tests/gl/fit_bench.cpp).
    std::vector<test::NamedModel> db;
    for (const test::SharedFish& f : fishes) db.push_back({f.name, f.canonical});
    for (const test::SharedFish& f : fishes) {
      if (db.size() == 11) break;
      if (f.name == "giraffe_cichlid_01" || f.name == "yellow_gourami_01") continue;
      db.push_back(test::looVariants(f.name, f.canonical)[db.size() % 2]);
    }
    const test::SharedFish* giraffe = nullptr;
    for (const test::SharedFish& f : fishes)
      if (f.name == "giraffe_cichlid_01") giraffe = &f;
    const Mask target = resampleMask(giraffe->body, 341, 213);
    const std::vector<const CanonicalModel*> models = test::modelPointers(db);
    std::printf("\n== paper setting: %zu models, 341x213, eps 0.001, t 0.00002, 315 iterations ==\n", db.size());
    for (const bool batched : {true, false}) {
      gl::GpuSilhouetteObjective objective(target);
      objective.setBatched(batched);
      for (const Facing facing : {Facing::Right, Facing::Auto}) {
        BlendFitOptions o;
        o.method = FitMethod::Paper;
        o.facing = facing;
        o.photoSize = {giraffe->body.width, giraffe->body.height};
        const BlendFitResult r = fitBlendToMask(models, objective, o);
        std::printf("paper, %-25s --head %-5s: %.3f s, %lld evaluations (%.1f us per E), E %.0f -> %.0f, IoU %.4f\n",
                    batched ? "batched (32 per draw)" : "one evaluation per draw",
                    std::string(facingName(facing)).c_str(), r.seconds, static_cast<long long>(r.evaluations),
                    1e6 * r.seconds / double(r.evaluations), r.errors.front(), r.errors.back(), r.iou);
      }
    }
    CpuSilhouetteObjective cpu(target);
    for (const Facing facing : {Facing::Right, Facing::Auto}) {
      BlendFitOptions o;
      o.method = FitMethod::Paper;
      o.facing = facing;
      o.photoSize = {giraffe->body.width, giraffe->body.height};
      const BlendFitResult r = fitBlendToMask(models, cpu, o);
      std::printf("paper, %-25s --head %-5s: %.3f s, %lld evaluations (%.1f us per E), E %.0f -> %.0f, IoU %.4f\n",
                  "CPU rasteriser (no GL)", std::string(facingName(facing)).c_str(), r.seconds,
                  static_cast<long long>(r.evaluations), 1e6 * r.seconds / double(r.evaluations), r.errors.front(),
                  r.errors.back(), r.iou);
    }
  }
  fs::remove_all(scratch, ec);
  return 0;
}
