// The blend fit on fish it has never seen (issue 9): leave-one-out on the 7 shared fish, both methods, at the
// photo's size and at the paper's 341x213, then a 100-model database. Prints figures only; the quality thresholds are
// asserted by tests/app/fit_loo_test.cpp (through the CLI) and nothing here asserts time.
//
// For each target fish: database = the other 6 fish + 5 variants of each (tests/support/fit_loo.h: 36 models, the
// top 12 fitted), target = its segmented body mask (resampled for 341x213). fish::fitBlendToMask with the GPU
// objective and --head auto; the saved model (fish::placeBlend, written as .glb and read back) is rendered with the
// project's renderer (side view, silhouette, body only, at the fit size: `fishmodel render OUT.glb --silhouette
// --body-only [--size 341x213]`) and its IoU against the (resampled) target printed next to the one the fit
// reported. Baselines, with the same alignment: uniform weights over the whole database (iterations 0) and the best
// single model (each one-hot start, iterations 0, the best IoU).
//
// Then the timing of a 100-model database (6 fish x 17 variants minus 2, target giraffe_cichlid_01 at 341x213, top
// 12, --head auto and a known facing) and the paper's setting (11 models, 341x213, eps 0.001, t 0.00002, 315
// iterations, the facing known), batched and one evaluation per draw.
//   build/tests/gl/fit_loo_bench [--quick]      (--quick: simplex at 341x213 only)
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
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
  bool quick = false, cpuOnly = false, noTimings = false;
  int topK = kDefaultTopK;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--quick") == 0) quick = true;
    if (std::strcmp(argv[i], "--cpu") == 0) cpuOnly = true;
    if (std::strcmp(argv[i], "--no-timings") == 0) noTimings = true;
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

  if (std::getenv("FIT_RECOVERY")) {
    for (std::size_t t = 0; t < fishes.size(); ++t) {
      std::vector<test::NamedModel> db;
      for (std::size_t i = 0; i < fishes.size(); ++i)
        if (i != t) db.push_back({fishes[i].name, fishes[i].canonical});
      const std::vector<const CanonicalModel*> models = test::modelPointers(db);
      std::vector<double> truth(models.size(), 0.0);
      truth[0] = 0.4, truth[1] = 0.3, truth[3] = 0.2, truth[4] = 0.1;
      std::vector<glm::dvec2> outline, placed;
      blendBodyOutline(makeBodyBlendBasis(models), truth, true, outline);
      BodyPlacement pl;
      pl.headRight = true;
      pl.tiltDegrees = 3.0;
      pl.length = 260.0;
      pl.heightScale = 1.0;
      pl.tail = {40.0, 120.0};
      pl.apply(outline, placed);
      const Mask target = rasterizePolygon(placed, 341, 213);
      CpuSilhouetteObjective objective(target);
      for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
        BlendFitOptions o;
        o.method = method;
        o.topK = std::atoi(std::getenv("FIT_RECOVERY"));
        const BlendFitResult r = fitBlendToMask(models, objective, o);
        double l1 = 0;
        for (std::size_t i = 0; i < truth.size(); ++i) l1 += std::abs(truth[i] - r.weights[i]);
        std::printf("recovery %s %s: IoU %.4f L1 %.4f facing %s tilt %.2f hs %.3f length %.1f E %.0f\n", fishes[t].name.c_str(),
                    std::string(fitMethodName(method)).c_str(), r.iou, l1, r.headRight ? "right" : "left",
                    r.placement.tiltDegrees, r.placement.heightScale, r.placement.length, r.errors.back());
      }
    }
    return 0;
  }
  for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
    for (const bool paperSize : {false, true}) {
      if (quick && (method != FitMethod::Simplex || !paperSize)) continue;
      std::printf("\n== %s, %s ==\n", std::string(fitMethodName(method)).c_str(),
                  paperSize ? "341x213" : "photo size");
      std::printf("%-19s %-6s %8s %8s %8s %8s %8s %8s %7s  %s\n", "fish", "facing", "E left", "E right", "IoU fit",
                  "IoU glb", "uniform", "one-hot", "seconds", "best single model");
      std::vector<Row> rows;
      for (std::size_t t = 0; t < fishes.size(); ++t) {
        const test::SharedFish& f = fishes[t];
        if (!only.empty() && f.name != only) continue;
        const std::vector<test::NamedModel> db = test::looDatabase(fishes, t);
        const std::vector<const CanonicalModel*> models = test::modelPointers(db);
        const Mask target = paperSize ? resampleMask(f.body, 341, 213) : f.body;
        std::unique_ptr<SilhouetteObjective> objectivePtr;
        if (cpuOnly)
          objectivePtr = std::make_unique<CpuSilhouetteObjective>(target);
        else
          objectivePtr = std::make_unique<gl::GpuSilhouetteObjective>(target);
        SilhouetteObjective& objective = *objectivePtr;
        BlendFitOptions o;
        o.topK = topK;
        o.method = method;
        o.photoSize = {f.body.width, f.body.height};
        if (std::getenv("FIT_TRACE"))
          o.callback = [](int it, double e, std::span<const double>) {
            std::printf("%d:%.0f ", it, e);
            return true;
          };
        const BlendFitResult r = fitBlendToMask(models, objective, o);
        o.callback = {};
        if (std::getenv("FIT_TRACE")) std::printf("\n");
        if (!only.empty() && std::getenv("FIT_DUMP")) {  // experiment: both facings' silhouettes
          for (const Facing fc : {Facing::Left, Facing::Right}) {
            BlendFitOptions oc = o;
            oc.facing = fc;
            const BlendFitResult rc = fitBlendToMask(models, objective, oc);
            Mask both(target.width, target.height);
            for (std::size_t i = 0; i < both.data.size(); ++i)
              both.data[i] = static_cast<std::uint8_t>((target.data[i] ? 128 : 0) + (rc.silhouette.data[i] ? 127 : 0));
            const std::vector<std::uint8_t> png = seg::encodePng(both);
            const std::string path = std::string(std::getenv("FIT_DUMP")) + "/" + f.name + "_" +
                                     std::string(facingName(fc)) + ".png";
            if (FILE* fp = std::fopen(path.c_str(), "wb")) {
              std::fwrite(png.data(), 1, png.size(), fp);
              std::fclose(fp);
            }
            std::printf("  %s: E %.0f IoU %.4f tilt %.2f hs %.3f weights:", std::string(facingName(fc)).c_str(),
                        rc.errors.back(), rc.iou, rc.placement.tiltDegrees, rc.placement.heightScale);
            for (std::size_t i = 0; i < rc.weights.size(); ++i)
              if (rc.weights[i] > 0.01) std::printf(" %s %.2f", db[i].name.c_str(), rc.weights[i]);
            std::printf("\n");
          }
        }
        if (!only.empty() && std::getenv("FIT_MULTISTART")) {
          for (const Facing fc : {Facing::Left, Facing::Right}) {
            double bestE = 1e18;
            std::string bestName;
            for (std::size_t i = 0; i < models.size(); ++i) {
              BlendFitOptions oc = o;
              oc.facing = fc;
              oc.start.assign(models.size(), 0.0);
              oc.start[i] = 1.0;
              const BlendFitResult rc = fitBlendToMask(models, objective, oc);
              if (rc.errors.back() < bestE) bestE = rc.errors.back(), bestName = db[i].name;
            }
            std::printf("  multistart %s: best E %.0f from %s\n", std::string(facingName(fc)).c_str(), bestE,
                        bestName.c_str());
          }
        }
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
        std::printf("%-19s %-6s %8.0f %8.0f %8.4f %8.4f %8.4f %8.4f %7.2f  %s\n", row.fish.c_str(),
                    row.facingRight ? "right" : "WRONG", row.eLeft, row.eRight, row.iou, row.rendered, row.uniform,
                    row.oneHot, row.seconds, row.oneHotName.c_str());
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
      // More of them: stronger tapers and arches, and flipped tapers.
      const double pi = std::numbers::pi;
      big.push_back({f.name + "_taper_tail2", test::scaleHeights(f.canonical, [](double x) { return 0.6 + 0.8 * x; })});
      big.push_back({f.name + "_taper_head2", test::scaleHeights(f.canonical, [](double x) { return 1.4 - 0.8 * x; })});
      big.push_back({f.name + "_arch2", test::raiseCentre(f.canonical, [pi](double x) { return 0.06 * std::sin(pi * x); })});
      big.push_back({f.name + "_sag2", test::raiseCentre(f.canonical, [pi](double x) { return -0.06 * std::sin(pi * x); })});
      const CanonicalModel flipped = test::flipVertically(f.canonical);
      big.push_back({f.name + "_flip_taper_tail",
                     test::scaleHeights(flipped, [](double x) { return 0.75 + 0.5 * x; })});
      big.push_back({f.name + "_flip_taper_head",
                     test::scaleHeights(flipped, [](double x) { return 1.25 - 0.5 * x; })});
      big.push_back({f.name + "_flip_arch", test::raiseCentre(flipped, [pi](double x) { return 0.03 * std::sin(pi * x); })});
      big.push_back({f.name + "_flip_sag", test::raiseCentre(flipped, [pi](double x) { return -0.03 * std::sin(pi * x); })});
    }
    big.resize(std::min<std::size_t>(big.size(), 100));
    const test::SharedFish* giraffe = nullptr;
    for (const test::SharedFish& f : fishes)
      if (f.name == "giraffe_cichlid_01") giraffe = &f;
    const Mask target = resampleMask(giraffe->body, 341, 213);
    const std::vector<const CanonicalModel*> models = test::modelPointers(big);
    gl::GpuSilhouetteObjective objective(target);
    std::printf("\n== %zu-model database (giraffe_cichlid_01 not in it), target giraffe_cichlid_01 at 341x213 ==\n",
                big.size());
    for (const Facing facing : {Facing::Auto, Facing::Right}) {
      for (const FitMethod method : {FitMethod::Simplex, FitMethod::Paper}) {
        BlendFitOptions o;
        o.method = method;
        o.facing = facing;
        o.photoSize = {giraffe->body.width, giraffe->body.height};
        const auto t0 = std::chrono::steady_clock::now();
        const BlendFitResult r = fitBlendToMask(models, objective, o);
        std::printf("%-7s --head %-5s: %.3f s (fit %.3f s), %lld evaluations, IoU %.4f, facing %s\n",
                    std::string(fitMethodName(method)).c_str(), std::string(facingName(facing)).c_str(), since(t0),
                    r.seconds, static_cast<long long>(r.evaluations), r.iou, r.headRight ? "right" : "left");
      }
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
    BlendFitOptions o;
    o.method = FitMethod::Paper;
    o.facing = Facing::Right;
    o.photoSize = {giraffe->body.width, giraffe->body.height};
    const BlendFitResult r = fitBlendToMask(models, cpu, o);
    std::printf("paper, CPU rasteriser (no GPU)     --head right: %.3f s, %lld evaluations (%.1f us per E)\n",
                r.seconds, static_cast<long long>(r.evaluations), 1e6 * r.seconds / double(r.evaluations));
  }
  fs::remove_all(scratch, ec);
  return 0;
}
