// Editor frame timings on the headless context (llvmpipe here): whole EditorApp::frame calls at 1280x800 (ImGui,
// panels, canvas, the 3D viewport render, the opengl3 backend) with the sample model on screen in the model stage.
// The target is <= 16 ms per frame on llvmpipe. Each iteration ends with glFinish, since llvmpipe
// rasterizes on flush. Prints figures only; nothing is asserted.
// Run: build/tests/editor/editor_bench [--benchmark_filter=...]
#include <benchmark/benchmark.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <stdexcept>

#include <imgui.h>

#include "editor/editor_app.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/render_target.h"

namespace {

using namespace fish;
using namespace fish::editor;

const std::filesystem::path kSample = std::filesystem::path(FISH_SOURCE_DIR) / "data" / "sample";
constexpr glm::ivec2 kDisplay{1280, 800};

struct Fixture {
  std::unique_ptr<gl::Context> context = gl::createHeadlessContext();
  gl::RenderTarget window = gl::RenderTarget::create(kDisplay, GL_RGBA8, 0);
  std::unique_ptr<EditorApp> app = std::make_unique<EditorApp>();

  Fixture() {
    if (!app->openPhoto(kSample / "photo.png")) throw std::runtime_error(app->message());
    const std::pair<Part, const char*> parts[] = {{Part::Body, "scribble_body.png"},
                                                  {Part::Caudal, "scribble_caudal.png"},
                                                  {Part::Anal, "scribble_anal.png"},
                                                  {Part::Pelvic, "scribble_pelvic.png"}};
    for (const auto& [part, file] : parts) {
      app->document().settings.currentPart = part;
      if (!app->importScribble(kSample / file)) throw std::runtime_error(app->message());
    }
    app->segmentAll();
    app->waitForJob();
    if (!app->buildModel()) throw std::runtime_error(app->message());
    frame(3);
    const FishModel& m = *app->document().model();
    std::printf("renderer: %s\nsample model: K=%zu sections, M=%d, %zu fins; viewport %dx%d\n",
                context->description().c_str(), m.sections.size(), m.params.sectionPoints, m.fins.size(),
                app->viewport().target().size().x, app->viewport().target().size().y);
  }
  void frame(int n = 1) {
    for (int i = 0; i < n; ++i) {
      window.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
      app->frame(kDisplay, 1.0f / 60.0f);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
      glFinish();
    }
  }
  ImGuiIO& io() { return ImGui::GetIO(); }
};

Fixture& fixture() {
  static Fixture f;  // one context, app and model for the whole run (segmenting is slow)
  return f;
}

void report(benchmark::State& state, const Fixture& f, int renders0) {
  state.counters["viewport_renders"] = f.app->viewport().renderCount() - renders0;
}

// Model stage on screen, nothing changes: the viewport keeps its last image (no 3D render).
void BM_EditorFrameModelIdle(benchmark::State& state) {
  Fixture& f = fixture();
  f.app->setStage(Stage::Model);
  f.io().MousePos = ImVec2(5.0f, 795.0f);
  f.frame(2);
  const int r0 = f.app->viewport().renderCount();
  for (auto _ : state) f.frame();
  report(state, f, r0);
}
BENCHMARK(BM_EditorFrameModelIdle)->Unit(benchmark::kMillisecond)->UseRealTime();

// Orbiting: a left drag in the viewport moves the camera every frame, so every frame renders the textured model
// (with the section curves, the default; range(0) = 0 leaves them out).
void BM_EditorFrameModelOrbit(benchmark::State& state) {
  Fixture& f = fixture();
  f.app->setStage(Stage::Model);
  f.app->document().settings.sectionCurves = state.range(0) != 0;
  const glm::vec2 c = f.app->viewport().screenMin() + 0.5f * f.app->viewport().screenSize();
  f.io().MousePos = ImVec2(c.x, c.y);
  f.frame();
  f.io().MouseDown[0] = true;
  f.frame();
  const int r0 = f.app->viewport().renderCount();
  int i = 0;
  for (auto _ : state) {
    const float dx = (i++ % 40 < 20) ? 4.0f : -4.0f;  // back and forth
    f.io().MousePos.x += dx;
    f.frame();
  }
  report(state, f, r0);
  f.io().MouseDown[0] = false;
  f.frame();
  f.app->document().settings.sectionCurves = true;
}
BENCHMARK(BM_EditorFrameModelOrbit)->ArgName("sections")->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

// Dragging a cross-section control point: every frame moves the point on the preview, re-lofts the body
// (BodyLoft), overwrites the renderer's body buffers, rebuilds the (paired) fin meshes and renders.
void BM_EditorFrameSectionDrag(benchmark::State& state) {
  Fixture& f = fixture();
  f.app->setStage(Stage::Model);
  f.frame();
  const glm::vec2 p = f.app->sectionPanel().controlPointScreen(2);
  f.io().MousePos = ImVec2(p.x, p.y);
  f.frame();
  f.io().MouseDown[0] = true;
  f.frame();
  const int r0 = f.app->viewport().renderCount();
  int i = 0;
  for (auto _ : state) {
    f.io().MousePos.x = p.x + static_cast<float>(i++ % 20);
    f.frame();
  }
  report(state, f, r0);
  f.io().MouseDown[0] = false;
  f.frame();
  f.app->undo();
}
BENCHMARK(BM_EditorFrameSectionDrag)->Unit(benchmark::kMillisecond)->UseRealTime();

// For comparison: the segmentation stage (photo canvas with masks and spline overlays), idle.
void BM_EditorFrameSegmentationIdle(benchmark::State& state) {
  Fixture& f = fixture();
  f.app->setStage(Stage::Segmentation);
  f.io().MousePos = ImVec2(5.0f, 795.0f);
  f.frame(2);
  for (auto _ : state) f.frame();
}
BENCHMARK(BM_EditorFrameSegmentationIdle)->Unit(benchmark::kMillisecond)->UseRealTime();

// For comparison: an empty editor (no photo): menu, panels and text only.
void BM_EditorFrameEmpty(benchmark::State& state) {
  Fixture& f = fixture();
  EditorApp empty;
  for (auto _ : state) {
    f.window.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
    empty.frame(kDisplay, 1.0f / 60.0f);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glFinish();
  }
}
BENCHMARK(BM_EditorFrameEmpty)->Unit(benchmark::kMillisecond)->UseRealTime();

// For comparison: what the driver alone costs per frame at this size: clear the window target and finish.
void BM_WindowClearOnly(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    f.window.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
    glViewport(0, 0, kDisplay.x, kDisplay.y);
    glClearColor(0.1f, 0.1f, 0.11f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glFinish();
  }
}
BENCHMARK(BM_WindowClearOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
