// Render timings of the sample model (data/sample) on the headless context (llvmpipe here): an editor frame at
// 1280x800 (textured, three-quarter view, with and without overlays), a silhouette at photo size (the optimizer's
// inner loop: render + read-back), and the per-drag path (body mesh re-upload; loft + re-upload).
// Prints figures only; nothing is asserted. Run: build/tests/gl/render_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <memory>

#include "geom/model_builder.h"
#include "geom/section_edit.h"
#include "gl/context.h"
#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "sample_model.h"

namespace {

using namespace fish;
using namespace fish::gl;

struct Fixture {
  std::unique_ptr<Context> context = createHeadlessContext();
  FishModel model = fish::gl::test::buildSampleModel();
  ModelRenderer renderer;
  Fixture() {
    renderer.setModel(model);
    std::printf("renderer: %s\nsample model: %zu body vertices, %zu triangles, %zu fin meshes\n",
                context->description().c_str(), renderer.bodyVertexCount(), renderer.bodyTriangleCount(),
                renderer.finCount());
  }
};

Fixture& fixture() {
  static Fixture f;  // one context and model for the whole run (creating them is slow)
  return f;
}

void frame(benchmark::State& state, bool wireframe, bool sections, bool textured = true) {
  Fixture& f = fixture();
  const glm::ivec2 size(1280, 800);
  RenderTarget target = RenderTarget::create(size);
  const ViewParams view = f.renderer.presetView(ViewPreset::ThreeQuarter, size, true);
  RenderStyle style;
  style.wireframe = wireframe;
  style.sectionCurves = sections;
  style.textured = textured;
  for (auto _ : state) {
    f.renderer.render(target, view, style);
    glFinish();  // llvmpipe rasterizes on flush: time the whole frame
  }
}

void BM_Frame1280x800ThreeQuarter(benchmark::State& state) { frame(state, false, false); }
BENCHMARK(BM_Frame1280x800ThreeQuarter)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Frame1280x800ThreeQuarterWireframe(benchmark::State& state) { frame(state, true, false); }
BENCHMARK(BM_Frame1280x800ThreeQuarterWireframe)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Frame1280x800ThreeQuarterSections(benchmark::State& state) { frame(state, false, true); }
BENCHMARK(BM_Frame1280x800ThreeQuarterSections)->Unit(benchmark::kMillisecond)->UseRealTime();

// The fixed cost of a frame: clearing colour and depth at 1280x800, no model.
void BM_EmptyFrame1280x800(benchmark::State& state) {
  fixture();
  ModelRenderer empty;
  const glm::ivec2 size(1280, 800);
  RenderTarget target = RenderTarget::create(size);
  OrbitCamera cam;
  for (auto _ : state) {
    empty.render(target, ViewParams::fromOrbit(cam), RenderStyle());
    glFinish();
  }
}
BENCHMARK(BM_EmptyFrame1280x800)->Unit(benchmark::kMillisecond)->UseRealTime();

// Without textures: how much of the frame is texture filtering.
void BM_Frame1280x800ThreeQuarterUntextured(benchmark::State& state) { frame(state, false, false, false); }
BENCHMARK(BM_Frame1280x800ThreeQuarterUntextured)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SilhouettePhotoSize(benchmark::State& state) {
  Fixture& f = fixture();
  RenderTarget target = RenderTarget::create({f.model.photoWidth, f.model.photoHeight});
  RenderStyle style;
  style.silhouette = true;
  for (auto _ : state) {
    f.renderer.render(target, ViewParams::photoFrame(), style);
    glFinish();
  }
}
BENCHMARK(BM_SilhouettePhotoSize)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SilhouettePhotoSizeWithReadBack(benchmark::State& state) {
  Fixture& f = fixture();
  RenderTarget target = RenderTarget::create({f.model.photoWidth, f.model.photoHeight});
  RenderStyle style;
  style.silhouette = true;
  for (auto _ : state) {
    f.renderer.render(target, ViewParams::photoFrame(), style);
    benchmark::DoNotOptimize(readSilhouette(target));
  }
}
BENCHMARK(BM_SilhouettePhotoSizeWithReadBack)->Unit(benchmark::kMillisecond)->UseRealTime();

// Body mesh re-upload with unchanged counts (glNamedBufferSubData), as on every control-point drag.
void BM_BodyMeshReupload(benchmark::State& state) {
  Fixture& f = fixture();
  MeshData mesh = bodyMesh(f.model);
  for (auto _ : state) {
    mesh.positions[0].x += 1e-3f;  // a different mesh each time
    f.renderer.updateBodyMesh(mesh);
    glFinish();
  }
  state.counters["vertices"] = double(mesh.positions.size());
  f.renderer.setModel(f.model);
}
BENCHMARK(BM_BodyMeshReupload)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The whole drag path: move a section control point, re-loft incrementally (geom BodyLoft), re-upload.
void BM_DragLoftAndReupload(benchmark::State& state) {
  Fixture& f = fixture();
  FishModel model = f.model;
  BodyLoft loft;
  loft.build(model);
  const int k = int(model.sections.size()) / 2;
  const glm::dvec2 p0 = model.sections[std::size_t(k)].shape.control[1];
  int i = 0;
  for (auto _ : state) {
    moveSectionControlPoint(model, k, 1, p0 + glm::dvec2(0.0, 0.5 * double(i++ % 8)));
    f.renderer.updateBodyMesh(loft.build(model));
    glFinish();
  }
  f.renderer.setModel(f.model);
}
BENCHMARK(BM_DragLoftAndReupload)->Unit(benchmark::kMicrosecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
