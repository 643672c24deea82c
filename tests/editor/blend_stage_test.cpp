// The blend stage of the editor, headless: whole EditorApp frames on an EGL surfaceless context (as headless_test.cpp)
// with a model database in a temporary folder. Checks thumbnails (rendered once per hash, not background), database
// edits from the panel and their error messages, live blending into the viewport, Apply as one undo step, and the
// fit to the body mask on the worker thread (recovery of a known blend, cancel).
//
// Models: synthetic body-only fish (tests/gl/synthetic_fish.h, no GrabCut); the fit's target is the blend of known
// weights placed in a 341x213 frame and rasterised by geom's CPU rasteriser, stored as the document's body mask.
#include <chrono>
#include <thread>
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <imgui.h>

#include "editor/commands.h"
#include "editor/editor_app.h"
#include "geom/blend.h"
#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "gl/gl_test_context.h"
#include "gl/synthetic_fish.h"
#include "io/model_file.h"
#include "support/test_support.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;

constexpr glm::ivec2 kDisplay{1280, 800};
const std::vector<double> kTruth = {0.6, 0.3, 0.1};
const std::vector<test::FishShape> kShapes = {{0.35, 0.6, 0.12, 0.0}, {0.22, 0.4, 0.35, 0.25}, {0.5, 0.75, 0.06, -0.2}};
const char* const kNames[] = {"a", "b", "c"};

// One headless context per suite and the no-GL-error check per case come from gl::test::GlTest.
class BlendStageTest : public gl::test::GlTest {
 protected:
  static void SetUpTestSuite() {
    GlTest::SetUpTestSuite();
    for (const test::FishShape& s : kShapes) {
      s_models.push_back(test::buildSyntheticFish(s));
      s_canonical.push_back(toCanonical(s_models.back()));
    }
  }

  void SetUp() override {
    GlTest::SetUp();
    if (HasFatalFailure()) return;
    m_dir = fs::path(FISH_BINARY_DIR) / ("blend_stage_test_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir / "db");
    // The stage opens the default database on first draw: keep it inside the test folder.
    ::setenv("XDG_DATA_HOME", (m_dir / "xdg").c_str(), 1);
    m_target = gl::RenderTarget::create(kDisplay, GL_RGBA8, 0);
    app = std::make_unique<EditorApp>();
    app->setConfirmQuit(false);
  }
  void TearDown() override {
    app.reset();
    m_target = gl::RenderTarget();
    GlTest::TearDown();  // after the GL objects are gone: the case left no GL error
    fs::remove_all(m_dir);
  }

  void frame(int n = 1) {
    const gl::TargetBinding into(m_target);  // the offscreen "window"
    for (int i = 0; i < n; ++i) app->frame(kDisplay, 1.0f / 60.0f);
  }
  // Frames until the database panel has seen a change made outside the editor (it re-reads the folder at most once
  // a second), at most 5 s.
  template <class Pred>
  void frameUntil(Pred done) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (!done() && std::chrono::steady_clock::now() < end) {
      frame();
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
  }
  ImGuiIO& io() { return ImGui::GetIO(); }
  void click(std::optional<glm::vec4> rect) {
    ASSERT_TRUE(rect.has_value()) << "widget not drawn";
    const glm::vec2 c((rect->x + rect->z) * 0.5f, (rect->y + rect->w) * 0.5f);
    io().MousePos = ImVec2(c.x, c.y);
    frame();
    io().MouseDown[0] = true;
    frame();
    io().MouseDown[0] = false;
    frame();
  }
  // A database of the synthetic models (names a, b, c, ...), opened in the blend stage.
  void openDatabase(std::size_t models = 3) {
    for (std::size_t i = 0; i < models; ++i) io::saveModel(s_models[i], m_dir / "db" / (std::string(kNames[i]) + ".glb"));
    app->setStage(Stage::Blend);
    ASSERT_TRUE(app->blendStage().openDatabase(*app, m_dir / "db", false)) << app->message();
    frame(3);
  }
  static std::vector<const CanonicalModel*> canonicals() {
    std::vector<const CanonicalModel*> out;
    for (const CanonicalModel& c : s_canonical) out.push_back(&c);
    return out;
  }
  // The document's project gets a body mask of the known blend kTruth, placed in a 341x213 frame.
  void setBlendTarget() {
    std::vector<glm::dvec2> outline, raster;
    blendBodyOutline(makeBodyBlendBasis(canonicals()), kTruth, true, outline);
    placeInBox(outline, RasterBox{30, 40, 310, 170}, true, raster);
    Project p;
    p.part(Part::Body).mask = rasterizePolygon(raster, 341, 213);
    app->document().execute(std::make_unique<ReplaceProjectCommand>(std::move(p), fs::path{}, "Open"));
  }
  BlendStage& stage() { return app->blendStage(); }
  std::size_t dbFiles() const {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(m_dir / "db")) n += e.path().extension() == ".glb" ? 1 : 0;
    return n;
  }

  std::unique_ptr<EditorApp> app;
  fs::path m_dir;
  static inline std::vector<FishModel> s_models;
  static inline std::vector<CanonicalModel> s_canonical;

 private:
  gl::RenderTarget m_target;
};

TEST_F(BlendStageTest, StageOpensTheDefaultDatabaseAndDrawsItsPanels) {
  app->setStage(Stage::Blend);
  frame(2);
  EXPECT_EQ(app->stage(), Stage::Blend);
  ASSERT_TRUE(stage().catalog().isOpen()) << app->message();
  EXPECT_EQ(stage().catalog().folder(), m_dir / "xdg" / "fishmodel" / "models");
  EXPECT_TRUE(app->databasePanel().itemRect("Open").has_value());
  EXPECT_TRUE(app->blendPanel().itemRect("Normalise").has_value());
  EXPECT_TRUE(app->fitPanel().itemRect("Start").has_value());
  // Empty database, no body mask: Start says why and does nothing.
  EXPECT_FALSE(stage().fitBlocker(*app).empty());
  EXPECT_FALSE(stage().startFit(*app));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_FALSE(stage().fitBusy());
}

TEST_F(BlendStageTest, ThumbnailsAreRenderedOncePerHashAndShowTheModel) {
  openDatabase();
  frame(3);  // kThumbnailsPerFrame per frame
  ASSERT_EQ(stage().thumbnailCount(), 3u);
  EXPECT_EQ(stage().thumbnailRenders(), 3u);
  glFinish();
  for (const io::ModelEntry& e : stage().catalog().entries()) {
    const gl::RenderTarget* t = stage().thumbnail(e);
    ASSERT_NE(t, nullptr) << e.name;
    ASSERT_FALSE(t->empty());
    EXPECT_EQ(t->size(), kThumbnailSize);
    const Image img = t->readRgba();
    const gl::RenderStyle style;
    const glm::ivec3 bg(glm::round(glm::vec3(style.background) * 255.0f));
    std::size_t unlike = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = 0; x < img.width; ++x) {
        const std::uint8_t* p = img.at(x, y);
        if (std::abs(p[0] - bg.r) > 24 || std::abs(p[1] - bg.g) > 24 || std::abs(p[2] - bg.b) > 24) ++unlike;
      }
    EXPECT_GT(unlike, static_cast<std::size_t>(img.width * img.height / 10)) << e.name << ": thumbnail is background";
  }
  frame(5);
  EXPECT_EQ(stage().thumbnailRenders(), 3u);  // cached: never drawn again
  // A rename keeps the bytes (same hash): still no new render; a removed model's thumbnail is freed.
  ASSERT_TRUE(stage().renameModel(*app, "a", "a_renamed"));
  ASSERT_TRUE(stage().removeModel(*app, "c"));
  frame(2);
  EXPECT_EQ(stage().thumbnailRenders(), 3u);
  EXPECT_EQ(stage().thumbnailCount(), 2u);
}

TEST_F(BlendStageTest, DatabaseEditsFromThePanelAndBadNames) {
  openDatabase(2);
  ASSERT_EQ(dbFiles(), 2u);
  // Add current model: without one the button is disabled and the action says so.
  EXPECT_FALSE(stage().addCurrentModel(*app, "x"));
  EXPECT_TRUE(app->messageIsError());
  app->document().setModel(s_models[2], "Apply blend");
  EXPECT_FALSE(stage().addCurrentModel(*app, "../bad name"));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_NE(app->message().find("bad model name"), std::string::npos) << app->message();
  EXPECT_FALSE(stage().addCurrentModel(*app, "a"));
  EXPECT_NE(app->message().find("already exists"), std::string::npos) << app->message();
  EXPECT_FALSE(stage().renameModel(*app, "a", "b"));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_EQ(dbFiles(), 2u);  // none of it touched the folder
  EXPECT_TRUE(fs::exists(m_dir / "db" / "a.glb"));
  // The panel's own button adds with the typed name.
  frame();
  ASSERT_TRUE(stage().addCurrentModel(*app, "third"));
  EXPECT_FALSE(app->messageIsError());
  EXPECT_EQ(dbFiles(), 3u);
  frame(2);
  // Remove through the panel: select, Remove..., then confirm in the modal.
  click(app->databasePanel().itemRect("entry/third"));
  click(app->databasePanel().itemRect("Remove"));
  EXPECT_EQ(dbFiles(), 3u);  // only asked so far
  ASSERT_TRUE(ImGui::IsPopupOpen(nullptr, ImGuiPopupFlags_AnyPopupId));
  click(app->databasePanel().itemRect("cancel remove"));
  EXPECT_EQ(dbFiles(), 3u);
  click(app->databasePanel().itemRect("Remove"));
  click(app->databasePanel().itemRect("confirm remove"));
  EXPECT_EQ(dbFiles(), 2u);
  EXPECT_FALSE(fs::exists(m_dir / "db" / "third.glb"));
  // A broken file is listed as broken with its reason; blending around it works, and the UI does not crash on it.
  test::writeBytes(m_dir / "db" / "broken.glb", "not a glb");
  frameUntil([&] { return stage().catalog().find("broken") != nullptr; });
  const io::ModelEntry* broken = stage().catalog().find("broken");
  ASSERT_NE(broken, nullptr);
  EXPECT_TRUE(broken->broken);
  EXPECT_EQ(stage().thumbnail(*broken), nullptr);
  // Opening a folder that is not there: an error message, the open database stays.
  EXPECT_FALSE(stage().openDatabase(*app, m_dir / "nowhere", false));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_EQ(stage().catalog().folder(), m_dir / "db");
}

TEST_F(BlendStageTest, WeightOneThenApplyGivesThatModelAndUndoRestores) {
  openDatabase();
  app->document().setModel(s_models[0], "Apply blend");  // the "old" model
  const FishModel old = *app->document().model();
  frame();
  // Tick b and c with the mouse; c's weight to 0 leaves b alone at weight 1.
  click(app->blendPanel().itemRect("choose/b"));
  click(app->blendPanel().itemRect("choose/c"));
  ASSERT_TRUE(stage().weights().chosen("b"));
  ASSERT_TRUE(stage().weights().chosen("c"));
  EXPECT_EQ(app->modelView().owner, ModelView::Owner::Blend);  // live preview in the viewport
  const int rendersBefore = app->viewport().renderCount();
  stage().weights().set("c", 0.0);
  frame();
  EXPECT_GT(app->viewport().renderCount(), rendersBefore);  // re-rendered in the same frame as the change
  const FishModel expected = fromCanonical(stage().catalog().canonical(*stage().catalog().find("b")));
  ASSERT_TRUE(stage().blended().has_value());
  EXPECT_EQ(stage().blended()->sections, expected.sections);
  EXPECT_EQ(app->modelView().shown(app->document())->sections, expected.sections);
  EXPECT_EQ(app->document().model()->sections, old.sections);  // not applied yet
  click(app->blendPanel().itemRect("Apply"));
  ASSERT_TRUE(app->document().hasModel());
  EXPECT_EQ(app->document().model()->sections, expected.sections);
  EXPECT_EQ(app->document().model()->bodyTexture, expected.bodyTexture);
  EXPECT_EQ(app->document().undoLabel(), "Apply blend");
  EXPECT_NE(app->modelView().owner, ModelView::Owner::Blend);
  ASSERT_TRUE(app->undo());
  EXPECT_EQ(app->document().model()->sections, old.sections);
  ASSERT_TRUE(app->redo());
  EXPECT_EQ(app->document().model()->sections, expected.sections);
}

TEST_F(BlendStageTest, ZeroSumShowsAMessageAndWeightsStayInRange) {
  openDatabase(2);
  stage().weights().set("a", 0.0);
  stage().weights().set("b", std::nan(""));
  frame();
  EXPECT_EQ(stage().weights().weight("b"), 0.0);
  EXPECT_FALSE(stage().blended().has_value());
  EXPECT_NE(stage().blendError().find("sum to 0"), std::string::npos) << stage().blendError();
  EXPECT_FALSE(stage().applyBlend(*app));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_FALSE(app->document().hasModel());
  // Drag a's slider far beyond its right end: the weight stops at 1.
  stage().weights().set("a", 0.5);
  frame();
  const std::optional<glm::vec4> r = app->blendPanel().itemRect("weight/a");
  ASSERT_TRUE(r.has_value());
  io().MousePos = ImVec2((r->x + r->z) * 0.5f, (r->y + r->w) * 0.5f);
  frame();
  io().MouseDown[0] = true;
  frame();
  io().MousePos = ImVec2(r->z + 500.0f, (r->y + r->w) * 0.5f);
  frame(2);
  io().MouseDown[0] = false;
  frame();
  EXPECT_EQ(stage().weights().weight("a"), 1.0);
  ASSERT_TRUE(stage().blended().has_value());
  // Save and export the blend.
  EXPECT_TRUE(stage().saveBlend(*app, "mix")) << app->message();
  EXPECT_NE(stage().catalog().find("mix"), nullptr);
  EXPECT_FALSE(stage().saveBlend(*app, "mix"));  // taken
  EXPECT_TRUE(app->messageIsError());
  EXPECT_TRUE(stage().exportBlend(*app, m_dir / "blend.glb", false)) << app->message();
  EXPECT_NO_THROW(io::loadModel(m_dir / "blend.glb"));
  EXPECT_TRUE(stage().exportBlend(*app, m_dir / "morph.glb", true)) << app->message();
  EXPECT_GT(fs::file_size(m_dir / "morph.glb"), 1000u);
}

TEST_F(BlendStageTest, FitRecoversAKnownBlendAndApplies) {
  openDatabase();
  setBlendTarget();
  EXPECT_EQ(stage().fitBlocker(*app), "");
  ASSERT_TRUE(stage().startFit(*app)) << app->message();  // simplex, 341x213 (the mask's own size)
  EXPECT_TRUE(stage().fitBusy());
  frame(2);  // the UI keeps drawing while it runs
  stage().waitForFit(*app);
  ASSERT_TRUE(stage().fitOutcome().has_value());
  const FitOutcome& out = *stage().fitOutcome();
  ASSERT_TRUE(out.ok) << out.message;
  EXPECT_FALSE(out.result.cancelled);
  ASSERT_EQ(out.names, (std::vector<std::string>{"a", "b", "c"}));
  double l1 = 0.0;
  for (std::size_t i = 0; i < 3; ++i) l1 += std::abs(out.result.weights[i] - kTruth[i]);
  EXPECT_LE(l1, 0.05);
  EXPECT_GE(out.result.iou, 0.99);
  EXPECT_LT(out.result.errors.back(), out.result.errors.front());
  const FitProgress p = stage().fitProgress();
  EXPECT_EQ(p.errors.size(), out.result.errors.size());
  EXPECT_FALSE(p.running);
  frame(2);
  EXPECT_TRUE(app->fitPanel().itemRect("error curve").has_value());
  // Apply: the weights go to the blend panel, the placed blend becomes the model (one undo step).
  click(app->fitPanel().itemRect("Apply fit"));
  ASSERT_TRUE(app->document().hasModel());
  EXPECT_EQ(app->document().undoLabel(), "Apply fit");
  for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(stage().weights().weight(kNames[i]), out.result.weights[i], 1e-12);
  // The model sits on the photo: its body silhouette at the mask's size covers the target.
  gl::ModelRenderer renderer;
  renderer.setModel(*app->document().model());
  gl::RenderTarget t = gl::RenderTarget::create({341, 213});
  gl::RenderStyle style;
  style.silhouette = true;
  style.bodyOnly = true;
  renderer.render(t, gl::ViewParams{}, style);
  EXPECT_GE(iou(gl::readSilhouette(t), app->document().project().part(Part::Body).mask), 0.97);
  EXPECT_TRUE(stage().saveFit(*app, "fitted")) << app->message();
  EXPECT_NE(stage().catalog().find("fitted"), nullptr);
  ASSERT_TRUE(app->undo());
  EXPECT_FALSE(app->document().hasModel());
}

TEST_F(BlendStageTest, PaperFitDecreasesEAndCancelStopsEarly) {
  openDatabase();
  setBlendTarget();
  FitSettings& s = stage().fitSettings();
  s.paper = true;
  s.iterations = 5;
  ASSERT_TRUE(stage().startFit(*app)) << app->message();
  stage().waitForFit(*app);
  ASSERT_TRUE(stage().fitOutcome() && stage().fitOutcome()->ok) << app->message();
  const auto& e = stage().fitOutcome()->result.errors;
  // The start, then every iteration: the placement's steps and the 5 of the paper's method.
  ASSERT_EQ(e.size(), std::size_t(stage().fitOutcome()->result.iterations) + 1);
  EXPECT_GE(stage().fitOutcome()->result.iterations, 5);
  EXPECT_LT(e.back(), e.front());
  // A long paper run, cancelled as soon as it has started: it stops well before its budget.
  s.iterations = 100000;
  ASSERT_TRUE(stage().startFit(*app));
  EXPECT_FALSE(stage().startFit(*app));  // one at a time
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (stage().fitProgress().iteration < 1) {
    ASSERT_TRUE(stage().fitBusy()) << "the fit ended before its first iteration: " << app->message();
    ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "no iteration within 60 s";
    frame();
  }
  click(app->fitPanel().itemRect("Cancel"));
  stage().waitForFit(*app);
  ASSERT_TRUE(stage().fitOutcome().has_value());
  EXPECT_TRUE(stage().fitOutcome()->result.cancelled);
  EXPECT_LT(stage().fitOutcome()->result.iterations, 100000);
  EXPECT_FALSE(stage().fitBusy());
  // Bad parameters never start.
  s.eps = 0.0;
  EXPECT_FALSE(stage().startFit(*app));
  EXPECT_TRUE(app->messageIsError());
}

// The fit uses the ticked models (all when none is ticked; one alone is refused) and the document's facing: with no
// model both facings are fitted, after Apply only the applied model's.
TEST_F(BlendStageTest, FitUsesTheTickedModelsAndTheDocumentsFacing) {
  openDatabase();
  setBlendTarget();
  stage().weights().choose("a", true);
  EXPECT_NE(stage().fitBlocker(*app).find("tick at least 2"), std::string::npos) << stage().fitBlocker(*app);
  EXPECT_FALSE(stage().startFit(*app));
  stage().weights().choose("a", false);
  stage().weights().choose("b", true);
  stage().weights().choose("c", true);
  EXPECT_EQ(stage().fitBlocker(*app), "");
  ASSERT_TRUE(stage().startFit(*app)) << app->message();
  stage().waitForFit(*app);
  ASSERT_TRUE(stage().fitOutcome() && stage().fitOutcome()->ok) << app->message();
  const BlendFitResult& r = stage().fitOutcome()->result;
  EXPECT_EQ(r.weights[0], 0.0);  // a is not ticked
  EXPECT_EQ(r.fitted, (std::vector<std::size_t>{1, 2}));
  EXPECT_TRUE(r.errorLeft.has_value() && r.errorRight.has_value()) << "no model yet: both facings";
  EXPECT_TRUE(r.headRight);
  ASSERT_TRUE(stage().applyFit(*app)) << app->message();
  ASSERT_TRUE(app->document().hasModel());
  EXPECT_EQ(fitFacing(app->document().model(), app->document().modelParams()), Facing::Right);
  ASSERT_TRUE(stage().startFit(*app)) << app->message();
  stage().waitForFit(*app);
  ASSERT_TRUE(stage().fitOutcome() && stage().fitOutcome()->ok) << app->message();
  EXPECT_FALSE(stage().fitOutcome()->result.errorLeft.has_value()) << "the document's facing is known";
  EXPECT_TRUE(stage().fitOutcome()->result.errorRight.has_value());
  // fitFacing without a model: the parameters' override, else auto.
  ModelParams params;
  EXPECT_EQ(fitFacing(std::nullopt, params), Facing::Auto);
  params.headRight = false;
  EXPECT_EQ(fitFacing(std::nullopt, params), Facing::Left);
}

TEST_F(BlendStageTest, FitNeedsABodyMaskAndTwoModels) {
  openDatabase(1);
  setBlendTarget();
  EXPECT_NE(stage().fitBlocker(*app).find("at least 2"), std::string::npos) << stage().fitBlocker(*app);
  EXPECT_FALSE(stage().startFit(*app));
  io::saveModel(s_models[1], m_dir / "db" / "b.glb");
  frameUntil([&] { return stage().catalog().find("b") != nullptr; });
  EXPECT_EQ(stage().fitBlocker(*app), "");
  app->document().execute(std::make_unique<ReplaceProjectCommand>(Project{}, fs::path{}, "Open"));
  EXPECT_NE(stage().fitBlocker(*app).find("body mask"), std::string::npos);
  EXPECT_FALSE(stage().startFit(*app));
  EXPECT_TRUE(app->messageIsError());
}

}  // namespace
}  // namespace fish::editor
