// Milliseconds per part update at 800x500 (the benchmark size): the shared coral trout photo and its
// scribbles resized to 800x500. Prints figures only; nothing is asserted.
#include <benchmark/benchmark.h>

#include <filesystem>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "seg/grabcut.h"
#include "seg/image_io.h"

using namespace fish;
namespace fs = std::filesystem;

namespace {

constexpr int k_w = 800, k_h = 500;

struct Fixture {
  Project project;
  Fixture() {
    const fs::path dir = fs::path(FISH_DATA_DIR) / "coraltrout";
    const Image photo = seg::loadPhoto(dir / "photo.png");
    cv::Mat src(photo.height, photo.width, CV_8UC3, const_cast<std::uint8_t*>(photo.pixels.data()));
    project.photo = Image(k_w, k_h, 3);
    cv::Mat dst(k_h, k_w, CV_8UC3, project.photo.pixels.data());
    cv::resize(src, dst, dst.size(), 0, 0, cv::INTER_LINEAR);
    for (Part p : {Part::Body, Part::Caudal, Part::Anal, Part::Pelvic}) {
      const LabelMap l = seg::loadScribble(dir / ("scribble_" + std::string(partName(p)) + ".png"), photo.width,
                                           photo.height);
      cv::Mat ls(l.height, l.width, CV_8U, const_cast<std::uint8_t*>(l.data.data()));
      LabelMap big(k_w, k_h);
      cv::Mat ld(k_h, k_w, CV_8U, big.data.data());
      cv::resize(ls, ld, ld.size(), 0, 0, cv::INTER_NEAREST);
      project.part(p).baseLabels = big;
    }
  }
};

const Fixture& fixture() {
  static const Fixture f;  // loaded once for all benchmarks
  return f;
}

void runPart(benchmark::State& state, Part part, bool coarseToFine, int iterations) {
  Project project = fixture().project;
  seg::GrabCutOptions opt;
  opt.coarseToFine = coarseToFine;
  opt.iterations = iterations;
  if (part != Part::Body) seg::segmentProjectPart(project, Part::Body, opt);
  std::size_t area = 0;
  for (auto _ : state) {
    Project p = project;
    seg::segmentProjectPart(p, part, opt);
    area = p.part(part).mask.area();
  }
  state.counters["area_px"] = static_cast<double>(area);
}

void BM_BodyUpdate(benchmark::State& s) { runPart(s, Part::Body, true, 5); }
void BM_CaudalUpdate(benchmark::State& s) { runPart(s, Part::Caudal, true, 5); }
void BM_BodyUpdateFullResolution(benchmark::State& s) { runPart(s, Part::Body, false, 5); }

}  // namespace

BENCHMARK(BM_BodyUpdate)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_CaudalUpdate)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_BodyUpdateFullResolution)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_MAIN();
