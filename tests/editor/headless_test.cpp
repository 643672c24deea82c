// Headless editor test: whole EditorApp frames (ImGui + opengl3 backend + CanvasRenderer) on an EGL surfaceless
// context, driven by synthetic input through ImGui's io (MousePos, MouseDown[], KeysDown[] with GLFW key codes),
// checking what the Document recorded and what was drawn.
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <glm/geometric.hpp>
#include <imgui.h>

#include "editor/commands.h"
#include "editor/editor_app.h"
#include "editor/view_math.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "seg/image_io.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;

const fs::path kSample = fs::path(FISH_SOURCE_DIR) / "data" / "sample";
constexpr glm::ivec2 kDisplay{1280, 800};

class EditorHeadless : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      s_context = gl::createHeadlessContext();
    } catch (const Error& e) {
      s_contextError = e.what();
    }
  }
  static void TearDownTestSuite() { s_context.reset(); }

  void SetUp() override {
    ASSERT_TRUE(s_context) << "no headless GL context: " << s_contextError;
    s_context->makeCurrent();
    ASSERT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR));
    m_target = gl::RenderTarget::create(kDisplay, GL_RGBA8, 0);
    app = std::make_unique<EditorApp>();
  }
  void TearDown() override {
    app.reset();
    m_target = gl::RenderTarget();
    if (s_context) {
      EXPECT_EQ(glGetError(), static_cast<GLenum>(GL_NO_ERROR)) << "the case left a GL error";
    }
  }

  // One frame into the offscreen "window".
  void frame(int n = 1) {
    for (int i = 0; i < n; ++i) {
      m_target.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
      app->frame(kDisplay, 1.0f / 60.0f);
      glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    }
  }
  ImGuiIO& io() { return ImGui::GetIO(); }
  void moveTo(glm::vec2 p) {
    io().MousePos = ImVec2(p.x, p.y);
    frame();
  }
  // Press at a, move to b in `steps` frames, release.
  void drag(int button, glm::vec2 a, glm::vec2 b, int steps = 8) {
    moveTo(a);
    io().MouseDown[button] = true;
    frame();
    for (int i = 1; i <= steps; ++i) moveTo(a + (b - a) * (static_cast<float>(i) / steps));
    io().MouseDown[button] = false;
    frame();
  }
  void key(int glfwKey, bool ctrl = false, bool shift = false) {
    io().KeyCtrl = ctrl;
    io().KeyShift = shift;
    io().KeysDown[glfwKey] = true;
    frame();
    io().KeysDown[glfwKey] = false;
    io().KeyCtrl = false;
    io().KeyShift = false;
    frame();
  }
  void type(const std::string& text) {
    for (char c : text) io().AddInputCharacter(static_cast<unsigned char>(c));
    frame();
  }
  void openSample() {
    ASSERT_TRUE(app->openPhoto(kSample / "photo.png")) << app->message();
    frame(2);  // the first frame lays out the canvas and fits the photo
  }
  Image screenshot() const { return m_target.readRgba(true); }  // top row first, like the screen

  // The sample photo with body, caudal, anal and pelvic fins segmented from the bundled scribbles. GrabCut runs once
  // per suite; later cases get the stored project as one "Open" command.
  void openSegmentedSample() {
    if (!s_segmented) {
      openSample();
      const std::pair<Part, const char*> parts[] = {{Part::Body, "scribble_body.png"},
                                                    {Part::Caudal, "scribble_caudal.png"},
                                                    {Part::Anal, "scribble_anal.png"},
                                                    {Part::Pelvic, "scribble_pelvic.png"}};
      for (const auto& [part, file] : parts) {
        app->document().settings.currentPart = part;
        ASSERT_TRUE(app->importScribble(kSample / file)) << app->message();
      }
      ASSERT_TRUE(app->segmentAll()) << app->message();
      app->waitForJob();
      ASSERT_TRUE(app->document().project().part(Part::Body).segmented()) << app->message();
      s_segmented = app->document().project();
    } else {
      app->document().execute(std::make_unique<ReplaceProjectCommand>(*s_segmented, fs::path{}, "Open"));
      app->fitToWindow();
    }
    frame(2);
  }
  // openSegmentedSample, then "Build 3D model" (switches to the model stage) and a few frames.
  void buildSampleModel() {
    openSegmentedSample();
    ASSERT_TRUE(app->buildModel()) << app->message();
    ASSERT_EQ(app->stage(), Stage::Model);
    frame(3);
  }
  const FishModel& model() const { return *app->document().model(); }
  // The 3D viewport's own render target, top row first. Workaround: without the glFinish, llvmpipe (Mesa 22.3.6)
  // sometimes handed back the texture's previous contents (seen when the case ran first in its process), while the
  // window's read-back showed the new picture.
  Image viewportImage() const {
    glFinish();
    return app->viewport().target().readRgba(false);
  }
  // Pixels of `img` (RGBA) inside [x0, x1) x [y0, y1) that differ from `bg` by more than 24 in some channel.
  static double fractionUnlike(const Image& img, glm::ivec4 rect, glm::ivec3 bg) {
    std::size_t n = 0, total = 0;
    for (int y = rect.y; y < rect.w; ++y)
      for (int x = rect.x; x < rect.z; ++x) {
        const std::uint8_t* p = img.at(x, y);
        ++total;
        if (std::abs(p[0] - bg.r) > 24 || std::abs(p[1] - bg.g) > 24 || std::abs(p[2] - bg.b) > 24) ++n;
      }
    return total ? static_cast<double>(n) / total : 0.0;
  }

  std::unique_ptr<EditorApp> app;

 private:
  static inline std::unique_ptr<gl::Context> s_context;
  static inline std::optional<Project> s_segmented;
  static inline std::string s_contextError;
  gl::RenderTarget m_target;
};

TEST_F(EditorHeadless, LayoutAndFitToWindow) {
  openSample();
  const glm::vec2 cmin = app->canvasMin(), csize = app->canvasSize();
  EXPECT_GT(cmin.x, 100.0f);  // the tool panel is on the left
  EXPECT_GT(cmin.y, 5.0f);    // below the menu bar
  EXPECT_GT(csize.x, 600.0f);
  EXPECT_GT(csize.y, 600.0f);
  EXPECT_LE(cmin.x + csize.x, static_cast<float>(kDisplay.x));
  EXPECT_LT(cmin.y + csize.y, static_cast<float>(kDisplay.y));  // above the status bar
  // Fitted: the whole photo is visible and touches the canvas on one side (up to the margin).
  const glm::vec2 p0 = app->photoToScreen({0, 0}), p1 = app->photoToScreen({566, 256});
  EXPECT_GE(p0.x, cmin.x);
  EXPECT_GE(p0.y, cmin.y);
  EXPECT_LE(p1.x, cmin.x + csize.x);
  EXPECT_LE(p1.y, cmin.y + csize.y);
  EXPECT_NEAR(p1.x - p0.x, csize.x - 16.0f, 1.0f);
  // photo <-> screen round trip
  const glm::vec2 q = app->screenToPhoto(app->photoToScreen({123.25f, 45.5f}));
  EXPECT_NEAR(q.x, 123.25f, 1e-3f);
  EXPECT_NEAR(q.y, 45.5f, 1e-3f);
}

// The canvas region of the final frame shows the photo upright at the reported mapping.
TEST_F(EditorHeadless, CanvasShowsThePhoto) {
  openSample();
  app->document().settings.showStrokes = false;
  moveTo({5.0f, static_cast<float>(kDisplay.y) - 5.0f});  // mouse away from the canvas: no brush outline
  const Image shot = screenshot();
  const Image& photo = app->document().project().photo;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  int n = 0;
  for (int y = 4; y < photo.height; y += 6)
    for (int x = 4; x < photo.width; x += 6) {
      const glm::vec2 s = app->photoToScreen({x + 0.5f, y + 0.5f});
      const int u = static_cast<int>(s.x), v = static_cast<int>(s.y);
      ASSERT_TRUE(u >= 0 && v >= 0 && u < shot.width && v < shot.height);
      for (int c = 0; c < 3; ++c) {
        const double a = photo.at(x, y)[c], b = shot.at(u, v)[c];
        sx += a, sy += b, sxx += a * a, syy += b * b, sxy += a * b;
        ++n;
      }
    }
  const double cov = sxy / n - (sx / n) * (sy / n);
  const double r = cov / std::sqrt((sxx / n - (sx / n) * (sx / n)) * (syy / n - (sy / n) * (sy / n)));
  // Linear filtering at the fitted zoom (~1.9) blends neighbours, so this is not exact; a blank, shifted or
  // upside-down canvas gives r well below 0.5 on this photo.
  EXPECT_GT(r, 0.95) << "canvas vs photo correlation";
}

TEST_F(EditorHeadless, DragOnCanvasAddsOneStrokeAtPhotoCoordinates) {
  openSample();
  Document& doc = app->document();
  doc.settings.brushRadius = 5.0f;
  const glm::vec2 a{150.0f, 128.0f}, b{350.0f, 120.0f};
  const CanvasPanel::UploadCounts before = app->canvas().uploads();
  drag(ImGuiMouseButton_Left, app->photoToScreen(a), app->photoToScreen(b));

  const auto& strokes = doc.project().part(Part::Body).strokes;
  ASSERT_EQ(strokes.size(), 1u);
  const Stroke& s = strokes[0];
  EXPECT_EQ(s.kind, StrokeKind::Foreground);
  EXPECT_FLOAT_EQ(s.radius, 5.0f);
  ASSERT_GE(s.points.size(), 5u);
  // ImGui floors the mouse position to whole screen pixels, so a point is within one screen pixel (1 / zoom photo
  // pixels per axis) of where the mouse was put.
  const float tol = std::sqrt(2.0f) / app->view().zoom + 1e-3f;
  EXPECT_LT(glm::distance(s.points.front(), a), tol);
  EXPECT_LT(glm::distance(s.points.back(), b), tol);
  for (const glm::vec2 p : s.points) {  // all on the dragged segment
    const float t = glm::dot(p - a, b - a) / glm::dot(b - a, b - a);
    EXPECT_LT(glm::distance(p, a + t * (b - a)), tol);
  }
  EXPECT_EQ(doc.undoLabel(), "Foreground stroke (body)");
  // The stroke's labels were uploaded once; the photo and part map were not touched.
  frame(3);
  EXPECT_EQ(app->canvas().uploads().photo, before.photo);
  EXPECT_EQ(app->canvas().uploads().partMap, before.partMap);
  EXPECT_EQ(app->canvas().uploads().labels, before.labels + 1);
  // And it shows: pixels on the stroke are red now.
  const glm::vec2 mid = app->photoToScreen((a + b) * 0.5f);
  moveTo({5.0f, 790.0f});
  const Image shot = screenshot();
  const std::uint8_t* c = shot.at(static_cast<int>(mid.x), static_cast<int>(mid.y));
  EXPECT_GT(c[0], 180);
  EXPECT_LT(c[1], 90);
  EXPECT_LT(c[2], 90);

  // Ctrl+Z removes it, Ctrl+Y and Ctrl+Shift+Z restore it.
  key(GLFW_KEY_Z, true);
  EXPECT_TRUE(doc.project().part(Part::Body).strokes.empty());
  key(GLFW_KEY_Y, true);
  ASSERT_EQ(doc.project().part(Part::Body).strokes.size(), 1u);
  EXPECT_EQ(doc.project().part(Part::Body).strokes[0], s);
  key(GLFW_KEY_Z, true);
  key(GLFW_KEY_Z, true, true);
  EXPECT_EQ(doc.project().part(Part::Body).strokes.size(), 1u);
}

TEST_F(EditorHeadless, RightButtonPaintsBackgroundMiddlePansWheelZooms) {
  openSample();
  Document& doc = app->document();
  doc.settings.currentPart = Part::Caudal;
  drag(ImGuiMouseButton_Right, app->photoToScreen({20, 20}), app->photoToScreen({60, 20}));
  ASSERT_EQ(doc.project().part(Part::Caudal).strokes.size(), 1u);
  EXPECT_EQ(doc.project().part(Part::Caudal).strokes[0].kind, StrokeKind::Background);

  // Eraser tool on the left button.
  doc.settings.tool = Tool::Eraser;
  drag(ImGuiMouseButton_Left, app->photoToScreen({30, 20}), app->photoToScreen({40, 20}));
  ASSERT_EQ(doc.project().part(Part::Caudal).strokes.size(), 2u);
  EXPECT_EQ(doc.project().part(Part::Caudal).strokes[1].kind, StrokeKind::Erase);

  // Middle drag pans by the mouse motion and adds nothing.
  const gl::CanvasView v0 = app->view();
  drag(ImGuiMouseButton_Middle, {700, 400}, {760, 430});
  EXPECT_NEAR(app->view().offset.x - v0.offset.x, 60.0f, 0.01f);
  EXPECT_NEAR(app->view().offset.y - v0.offset.y, 30.0f, 0.01f);
  EXPECT_EQ(app->view().zoom, v0.zoom);
  // Space + left drag pans too.
  io().KeysDown[GLFW_KEY_SPACE] = true;
  drag(ImGuiMouseButton_Left, {700, 400}, {650, 400});
  io().KeysDown[GLFW_KEY_SPACE] = false;
  frame();
  EXPECT_NEAR(app->view().offset.x - v0.offset.x, 10.0f, 0.01f);
  EXPECT_EQ(doc.project().part(Part::Caudal).strokes.size(), 2u);

  // The wheel zooms around the cursor: the photo point under it stays put.
  const glm::vec2 cursor{800.0f, 450.0f};
  moveTo(cursor);
  const glm::vec2 under = app->screenToPhoto(cursor);
  const float z0 = app->view().zoom;
  io().MouseWheel = 2.0f;
  frame();
  EXPECT_GT(app->view().zoom, z0 * 1.2f);
  const glm::vec2 after = app->screenToPhoto(cursor);
  EXPECT_NEAR(after.x, under.x, 1e-3f);
  EXPECT_NEAR(after.y, under.y, 1e-3f);
  // F fits again.
  key(GLFW_KEY_F);
  EXPECT_NEAR(app->view().zoom, z0, 1e-5f);
}

TEST_F(EditorHeadless, GrabCutFromImportedScribbleThenUndoRedo) {
  openSample();
  Document& doc = app->document();
  ASSERT_TRUE(app->importScribble(kSample / "scribble_body.png")) << app->message();
  // Ctrl+Enter: segment the current part off the UI thread; frames keep coming while it runs.
  key(GLFW_KEY_ENTER, true);
  const auto t0 = std::chrono::steady_clock::now();
  int busyFrames = 0;
  while (app->busy() && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
    frame();
    ++busyFrames;
  }
  frame();
  EXPECT_FALSE(app->busy());
  EXPECT_FALSE(app->messageIsError()) << app->message();
  const PartState& body = doc.project().part(Part::Body);
  ASSERT_TRUE(body.segmented()) << app->message();
  EXPECT_GT(body.mask.area(), 10000u);
  EXPECT_GT(body.contour.size(), 100u);
  EXPECT_EQ(doc.undoLabel(), "Segment body");
  key(GLFW_KEY_Z, true);
  EXPECT_FALSE(doc.project().part(Part::Body).segmented());
  key(GLFW_KEY_Y, true);
  EXPECT_TRUE(doc.project().part(Part::Body).segmented());
}

TEST_F(EditorHeadless, SaveAndReopenRestoresTheProject) {
  openSample();
  ASSERT_TRUE(app->importScribble(kSample / "scribble_body.png"));
  drag(ImGuiMouseButton_Left, app->photoToScreen({200, 120}), app->photoToScreen({260, 125}));
  ASSERT_TRUE(app->segmentCurrentPart());
  app->waitForJob();
  ASSERT_TRUE(app->document().project().part(Part::Body).segmented()) << app->message();
  EXPECT_TRUE(app->document().modified());
  const fs::path dir = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "editor_headless";
  fs::create_directories(dir);
  ASSERT_TRUE(app->saveProject(dir / "trout.fishproj")) << app->message();
  EXPECT_FALSE(app->document().modified());
  EXPECT_EQ(app->windowTitle(), "fishmodel - trout.fishproj");
  const Project saved = app->document().project();

  // Clear mask is one undoable step too.
  ASSERT_TRUE(app->clearCurrentMask());
  EXPECT_FALSE(app->document().project().part(Part::Body).segmented());
  EXPECT_EQ(app->windowTitle(), "fishmodel - trout.fishproj *");
  key(GLFW_KEY_Z, true);
  EXPECT_EQ(app->document().project(), saved);

  app = std::make_unique<EditorApp>();
  ASSERT_TRUE(app->openFile(dir / "trout.fishproj")) << app->message();
  frame(2);
  EXPECT_EQ(app->document().project(), saved);
  EXPECT_FALSE(app->document().modified());
  EXPECT_EQ(app->canvas().uploads().partMap, 1);  // the stored masks went to the canvas without re-segmenting
}

TEST_F(EditorHeadless, GrabCutFromPaintedStrokes) {
  openSample();
  Document& doc = app->document();
  doc.settings.brushRadius = 4.0f;
  // Red along the middle of the trout's body, blue around the photo's border.
  drag(ImGuiMouseButton_Left, app->photoToScreen({170, 125}), app->photoToScreen({390, 125}));
  drag(ImGuiMouseButton_Left, app->photoToScreen({250, 100}), app->photoToScreen({250, 150}));
  for (auto [a, b] : {std::pair{glm::vec2{3, 3}, glm::vec2{562, 3}}, {glm::vec2{562, 3}, glm::vec2{562, 252}},
                      {glm::vec2{562, 252}, glm::vec2{3, 252}}, {glm::vec2{3, 252}, glm::vec2{3, 3}}})
    drag(ImGuiMouseButton_Right, app->photoToScreen(a), app->photoToScreen(b));
  ASSERT_EQ(doc.project().part(Part::Body).strokes.size(), 6u);
  ASSERT_TRUE(app->segmentCurrentPart());
  EXPECT_TRUE(app->busy());
  frame(2);  // drawing goes on while busy (the progress bar and Cancel button are in these frames)
  app->waitForJob();
  frame();
  const PartState& body = doc.project().part(Part::Body);
  ASSERT_TRUE(body.segmented()) << app->message();
  EXPECT_GT(body.mask.area(), 5000u);
  EXPECT_LT(body.mask.area(), 566u * 256u / 2);
  // The mask is on the fish: its truth mask covers most of it.
  const Mask truth = seg::loadMask(kSample / "fish_mask.png");
  std::size_t inside = 0;
  for (std::size_t i = 0; i < truth.data.size(); ++i) inside += (body.mask.data[i] && truth.data[i]);
  EXPECT_GT(static_cast<double>(inside) / static_cast<double>(body.mask.area()), 0.9);
}

TEST_F(EditorHeadless, UnreadablePhotoShowsMessageAndLeavesDocumentUnchanged) {
  openSample();
  Document& doc = app->document();
  drag(ImGuiMouseButton_Left, app->photoToScreen({150, 128}), app->photoToScreen({200, 128}));
  const Project before = doc.project();
  const std::uint64_t rev = doc.revision();
  const std::size_t undo = doc.undoCount();

  const fs::path dir = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "editor_headless";
  fs::create_directories(dir);
  const fs::path bad = dir / "not_a_photo.png";
  std::ofstream(bad) << "definitely not a PNG";

  // Through the UI: Ctrl+O opens the path modal; type the path, press Enter.
  key(GLFW_KEY_O, true);
  frame();  // the modal appears and focuses its text field
  io().KeyCtrl = true;
  io().KeysDown[GLFW_KEY_A] = true;  // select all of the suggested folder, then type over it
  frame();
  io().KeysDown[GLFW_KEY_A] = false;
  io().KeyCtrl = false;
  frame();
  type(bad.string());
  key(GLFW_KEY_ENTER);
  frame();
  EXPECT_TRUE(app->messageIsError());
  EXPECT_NE(app->message().find("not_a_photo.png"), std::string::npos) << app->message();
  EXPECT_EQ(doc.project(), before);
  EXPECT_EQ(doc.revision(), rev);
  EXPECT_EQ(doc.undoCount(), undo);

  // Directly, a missing file and a scribble of the wrong size.
  EXPECT_FALSE(app->openFile(dir / "missing.png"));
  EXPECT_TRUE(app->messageIsError());
  const fs::path small = dir / "small.png";
  {
    const std::vector<std::uint8_t> png = seg::encodeScribble(LabelMap(8, 8));
    std::ofstream(small, std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
  }
  EXPECT_FALSE(app->importScribble(small));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_EQ(doc.project(), before);
  frame(2);  // the message is drawn in the status bar without trouble
}

TEST_F(EditorHeadless, SegmentationErrorShowsInStatusBar) {
  openSample();
  Document& doc = app->document();
  doc.settings.currentPart = Part::Dorsal;
  drag(ImGuiMouseButton_Right, app->photoToScreen({10, 10}), app->photoToScreen({100, 10}));  // background only
  const Project before = doc.project();
  ASSERT_TRUE(app->segmentCurrentPart());
  app->waitForJob();
  frame();
  EXPECT_TRUE(app->messageIsError());
  EXPECT_FALSE(app->message().empty());
  EXPECT_EQ(doc.project(), before);
}

TEST_F(EditorHeadless, IterationsSliderDragIsOneCommand) {
  openSample();
  Document& doc = app->document();
  const glm::vec4 r = app->tools().iterationsSliderRect();
  ASSERT_GT(r.z - r.x, 50.0f);
  const float y = (r.y + r.w) * 0.5f;
  const std::size_t undo = doc.undoCount();
  // A drag along the slider over many frames: the value follows, but only the release pushes a command.
  moveTo({r.x + 2.0f, y});
  io().MouseDown[0] = true;
  frame();
  for (int i = 1; i <= 12; ++i) moveTo({r.x + 2.0f + (r.z - r.x - 4.0f) * 0.3f * i / 12.0f, y});
  EXPECT_EQ(doc.undoCount(), undo);
  EXPECT_EQ(doc.project().segmentation.iterations, 5);
  io().MouseDown[0] = false;
  frame(2);
  ASSERT_EQ(doc.undoCount(), undo + 1);
  EXPECT_EQ(doc.undoLabel(), "Iterations");
  const int value = doc.project().segmentation.iterations;
  EXPECT_GT(value, 20);
  EXPECT_LT(value, 40);
  key(GLFW_KEY_Z, true);
  EXPECT_EQ(doc.project().segmentation.iterations, 5);
  key(GLFW_KEY_Y, true);
  EXPECT_EQ(doc.project().segmentation.iterations, value);
}

TEST_F(EditorHeadless, IdleFramesUploadNothing) {
  openSample();
  const CanvasPanel::UploadCounts u = app->canvas().uploads();
  EXPECT_EQ(u.photo, 1);
  frame(10);
  EXPECT_EQ(app->canvas().uploads().photo, u.photo);
  EXPECT_EQ(app->canvas().uploads().partMap, u.partMap);
  EXPECT_EQ(app->canvas().uploads().labels, u.labels);
  // Switching part uploads that part's labels once.
  key(GLFW_KEY_2);
  EXPECT_EQ(app->document().settings.currentPart, Part::Dorsal);
  frame(3);
  EXPECT_EQ(app->canvas().uploads().labels, u.labels + 1);
}

// --- model stage

// The 3D viewport shows the textured model: its own render target is neither empty nor all model, and the window
// shows that image where the viewport is.
TEST_F(EditorHeadless, ModelViewportShowsTheModel) {
  buildSampleModel();
  const ViewportPanel& vp = app->viewport();
  ASSERT_FALSE(vp.target().empty());
  EXPECT_GT(vp.renderCount(), 0);
  const glm::ivec2 size = vp.target().size();
  EXPECT_EQ(size, glm::ivec2(glm::round(vp.screenSize())));
  const Image img = viewportImage();  // the renderer stores the top row first
  const glm::ivec3 bg(41, 41, 46);               // RenderStyle::background (0.16, 0.16, 0.18) in 8 bits
  const double covered = fractionUnlike(img, {0, 0, size.x, size.y}, bg);
  EXPECT_GT(covered, 0.05) << "the viewport is (nearly) empty";
  EXPECT_LT(covered, 0.9);
  // Textured: the model's pixels are not one flat colour.
  double sum = 0, sumSq = 0;
  std::size_t n = 0;
  for (int y = 0; y < size.y; ++y)
    for (int x = 0; x < size.x; ++x) {
      const std::uint8_t* p = img.at(x, y);
      if (std::abs(p[0] - bg.r) <= 24 && std::abs(p[1] - bg.g) <= 24 && std::abs(p[2] - bg.b) <= 24) continue;
      sum += p[1];
      sumSq += double(p[1]) * p[1];
      ++n;
    }
  ASSERT_GT(n, 0u);
  const double mean = sum / n;
  EXPECT_GT(std::sqrt(sumSq / n - mean * mean), 8.0) << "no texture detail in the model";
  // The window shows the viewport image at the viewport's rectangle.
  const Image shot = screenshot();
  const glm::ivec2 v0(vp.screenMin()), v1 = v0 + glm::ivec2(vp.screenSize());
  EXPECT_NEAR(fractionUnlike(shot, {v0.x, v0.y, v1.x, v1.y}, bg), covered, 0.05);
  // Idle frames do not render again; a style toggle does, once.
  const int renders = vp.renderCount();
  frame(5);
  EXPECT_EQ(vp.renderCount(), renders);
  app->document().settings.wireframe = true;
  frame(3);
  EXPECT_EQ(vp.renderCount(), renders + 1);
  EXPECT_NE(viewportImage(), img);
}

// The headless editor test: a cross-section control point dragged with synthetic mouse input changes the
// body mesh (live, during the drag), the whole drag is one undo step, undo restores the model and mesh exactly,
// redo re-applies it.
TEST_F(EditorHeadless, DragSectionControlPointIsOneUndoStep) {
  buildSampleModel();
  Document& doc = app->document();
  doc.settings.currentSection = static_cast<int>(model().sections.size()) / 2;
  frame(2);
  const FishModel original = model();
  const MeshData mesh0 = bodyMesh(original);
  const std::size_t undo0 = doc.undoCount();
  const Image view0 = viewportImage();
  const std::uint64_t uploads0 = app->modelView().uploads;

  // Control point 2 of M = 8 is the side point (largest depth), drawn to the right of the centre.
  const glm::vec2 p = app->sectionPanel().controlPointScreen(2);
  ASSERT_GE(p.x, 0.0f) << "the section panel drew no control points";
  const glm::vec2 q = p + glm::vec2(40.0f, 0.0f);
  moveTo(p);
  io().MouseDown[0] = true;
  frame();
  ASSERT_TRUE(app->sectionPanel().dragging());
  for (int i = 1; i <= 8; ++i) moveTo(p + (q - p) * (i / 8.0f));
  // Mid-drag: the viewport shows the preview (uploaded and rendered every motion frame, at the reduced interactive
  // resolution) but the Document has not changed yet.
  EXPECT_GE(app->modelView().uploads, uploads0 + 8);
  EXPECT_LT(app->viewport().target().size().x, view0.width);
  EXPECT_NE(viewportImage(), view0);
  EXPECT_EQ(doc.undoCount(), undo0);
  EXPECT_EQ(model(), original);
  io().MouseDown[0] = false;
  frame(2);
  EXPECT_FALSE(app->sectionPanel().dragging());
  ASSERT_EQ(doc.undoCount(), undo0 + 1);
  EXPECT_EQ(doc.undoLabel(), "Drag section point");
  const FishModel edited = model();
  EXPECT_NE(edited, original);
  const int k = doc.settings.currentSection;
  // Moved right by 40 screen px = 40 / scale section units of depth (symmetric: point 6 mirrored).
  const double dv = 40.0 / app->sectionPanel().pixelsPerUnit() / original.params.depthScale;
  EXPECT_NEAR(edited.sections[k].shape.control[2].y - original.sections[k].shape.control[2].y, dv, 0.05 * dv);
  EXPECT_NEAR(edited.sections[k].shape.control[6].y - original.sections[k].shape.control[6].y, -dv, 0.05 * dv);
  const MeshData mesh1 = bodyMesh(edited);
  EXPECT_NE(mesh1.positions, mesh0.positions);

  // Back at full resolution, the viewport shows the edited model; undo shows the original picture again.
  const Image viewEdited = viewportImage();
  EXPECT_EQ(viewEdited.width, view0.width);
  EXPECT_NE(viewEdited, view0);

  key(GLFW_KEY_Z, true);
  EXPECT_EQ(model(), original);
  EXPECT_EQ(bodyMesh(model()), mesh0);
  EXPECT_EQ(viewportImage(), view0);
  key(GLFW_KEY_Y, true);
  EXPECT_EQ(model(), edited);
  EXPECT_EQ(bodyMesh(model()), mesh1);
  EXPECT_EQ(viewportImage(), viewEdited);
}

// Orbit (left drag), zoom (wheel), presets, and a click on the body in the side view picks the section under it.
TEST_F(EditorHeadless, ViewportOrbitZoomAndClickPicksSection) {
  buildSampleModel();
  const ViewportPanel& vp = app->viewport();
  const glm::vec2 c = vp.screenMin() + 0.5f * vp.screenSize();
  const gl::OrbitCamera cam0 = vp.viewParams().orbit;
  const std::size_t undo0 = app->document().undoCount();
  drag(ImGuiMouseButton_Left, c, c + glm::vec2(50.0f, 0.0f));
  EXPECT_NEAR(vp.viewParams().orbit.yawDegrees, cam0.yawDegrees - 50.0f * 0.4f, 1.0f);
  moveTo(c);
  io().MouseWheel = 2.0f;
  frame();
  io().MouseWheel = 0.0f;
  frame();
  EXPECT_LT(vp.viewParams().orbit.distance, cam0.distance);
  EXPECT_EQ(app->document().undoCount(), undo0);  // views are not document edits

  app->requestViewPreset(gl::ViewPreset::Side);
  frame(2);
  EXPECT_EQ(vp.viewParams().orbit.yawDegrees, 0.0f);
  gl::ModelRenderer* r = app->modelRenderer();
  ASSERT_NE(r, nullptr);
  const glm::ivec2 size = vp.target().size();
  const gl::CameraMatrices cm = gl::cameraMatrices(vp.viewParams(), size, r->photoFrame(), r->bounds());
  for (int k : {5, 20, 33}) {
    const glm::vec3 w(photoToWorld(model(), model().sections[k].center, 0.0));
    const glm::vec3 px = gl::worldToPixel(cm, size, w);
    const glm::vec2 screen = vp.screenMin() + glm::vec2(px) * (vp.screenSize() / glm::vec2(size));
    moveTo(screen);
    io().MouseDown[0] = true;
    frame();
    io().MouseDown[0] = false;
    frame();
    EXPECT_EQ(app->document().settings.currentSection, k);
  }
}

// The fitted splines and their control points over the photo (toggle), and a click on the photo in the model stage
// picks a section.
TEST_F(EditorHeadless, SplinesOverPhotoAndPhotoClickPicksSection) {
  buildSampleModel();
  Document& doc = app->document();
  app->setStage(Stage::Segmentation);
  doc.settings.showMasks = false;
  doc.settings.showContours = false;
  doc.settings.showStrokes = false;
  doc.settings.showSplines = false;
  moveTo({5.0f, static_cast<float>(kDisplay.y) - 5.0f});
  frame();
  const Image without = screenshot();
  doc.settings.showSplines = true;
  frame();
  const Image with = screenshot();
  // Yellow-ish body outline pixels appear along the outline: sample the screen at the outline's points.
  int changed = 0, samples = 0;
  for (const glm::dvec2& q : model().bodyOutline.sample(64)) {
    const glm::ivec2 s(glm::round(app->photoToScreen(glm::vec2(q) + 0.5f)));
    ++samples;
    if (std::memcmp(with.at(s.x, s.y), without.at(s.x, s.y), 3) != 0) ++changed;
  }
  EXPECT_GT(changed, samples * 3 / 4);

  app->setStage(Stage::Model);
  frame(2);
  const int k = 12;
  const glm::vec2 screen = app->photoToScreen(glm::vec2(model().sections[k].center) + 0.5f);
  moveTo(screen);
  io().MouseDown[0] = true;
  frame();
  io().MouseDown[0] = false;
  frame();
  EXPECT_EQ(doc.settings.currentSection, k);
  EXPECT_EQ(doc.project().part(Part::Body).strokes.size(), 0u);  // the model stage does not paint
}

// File > Save model, then `fishmodel edit MODEL.glb` (openFile): the model stage opens editable on the model.
TEST_F(EditorHeadless, SaveModelThenOpenItEditable) {
  buildSampleModel();
  const fs::path dir = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "editor_headless_model";
  fs::create_directories(dir);
  const fs::path path = dir / "sample.glb";
  ASSERT_TRUE(app->saveModel(path)) << app->message();
  const FishModel saved = model();

  app = std::make_unique<EditorApp>();
  ASSERT_TRUE(app->openFile(path)) << app->message();
  EXPECT_EQ(app->stage(), Stage::Model);
  frame(3);
  ASSERT_TRUE(app->document().hasModel());
  EXPECT_EQ(model(), saved);
  EXPECT_GT(app->viewport().renderCount(), 0);
  EXPECT_EQ(app->document().project().photo.width, saved.photoWidth);
  // Still editable: a section drag is one step.
  const glm::vec2 p = app->sectionPanel().controlPointScreen(2);
  drag(ImGuiMouseButton_Left, p, p + glm::vec2(20.0f, 0.0f));
  EXPECT_EQ(app->document().undoLabel(), "Drag section point");
  EXPECT_NE(model(), saved);
  key(GLFW_KEY_Z, true);
  EXPECT_EQ(model(), saved);

  // A file that is not a model: the status bar says so and nothing changes.
  std::ofstream(dir / "junk.glb") << "junk";
  const std::size_t undo = app->document().undoCount();
  EXPECT_FALSE(app->openFile(dir / "junk.glb"));
  EXPECT_TRUE(app->messageIsError());
  EXPECT_EQ(app->document().undoCount(), undo);
  EXPECT_EQ(model(), saved);
}

// Parameter and fin changes through the app are one command each.
TEST_F(EditorHeadless, ModelParamsAreOneCommandEach) {
  buildSampleModel();
  Document& doc = app->document();
  const FishModel built = model();
  ModelParams p = doc.modelParams();
  p.sections = 20;
  ASSERT_TRUE(app->setModelParams(p, "Sections"));
  frame(2);
  EXPECT_EQ(model().sections.size(), 20u);
  ASSERT_FALSE(model().fins.empty());
  ASSERT_TRUE(app->setFinSettings(0, FinSettings{5.0, 0.0, 30.0, 0.0}));
  frame(2);
  key(GLFW_KEY_Z, true);
  key(GLFW_KEY_Z, true);
  EXPECT_EQ(model(), built);
}

// A fin slider: the fin follows the slider live while it is held (preview, no command yet); the release pushes one
// command; undo restores the model.
TEST_F(EditorHeadless, FinSliderDragPreviewsLiveAndIsOneCommand) {
  buildSampleModel();
  Document& doc = app->document();
  const FishModel built = model();
  ASSERT_FALSE(built.fins.empty());
  const std::string fin(partName(built.fins[0].kind));
  // Open the fin's section of the panel.
  const std::optional<glm::vec4> header = app->modelTools().itemRect(fin);
  ASSERT_TRUE(header) << "no header for " << fin;
  const glm::vec2 hc((header->x + header->z) * 0.5f, (header->y + header->w) * 0.5f);
  moveTo({header->x + 30.0f, hc.y});
  io().MouseDown[0] = true;
  frame();
  io().MouseDown[0] = false;
  frame(2);
  const std::optional<glm::vec4> r = app->modelTools().itemRect(fin + "/Opening");
  ASSERT_TRUE(r) << "the fin's sliders did not open";
  const float y = (r->y + r->w) * 0.5f, x0 = (r->x + r->z) * 0.5f;  // opening 0 sits mid-slider
  const std::size_t undo0 = doc.undoCount();
  const std::uint64_t uploads0 = app->modelView().uploads;
  moveTo({x0, y});
  io().MouseDown[0] = true;
  frame();
  for (int i = 1; i <= 6; ++i) moveTo({x0 + 10.0f * i, y});
  EXPECT_EQ(doc.undoCount(), undo0);
  EXPECT_EQ(model(), built);
  EXPECT_GT(app->modelView().uploads, uploads0);  // the fins were re-uploaded from the preview
  ASSERT_TRUE(app->modelView().preview);
  EXPECT_GT(app->modelView().preview->fins[0].settings.openingDegrees, 5.0);
  io().MouseDown[0] = false;
  frame(2);
  EXPECT_FALSE(app->modelView().preview);
  ASSERT_EQ(doc.undoCount(), undo0 + 1);
  EXPECT_EQ(doc.undoLabel(), "Fin placement");
  EXPECT_GT(model().fins[0].settings.openingDegrees, 5.0);
  key(GLFW_KEY_Z, true);
  EXPECT_EQ(model(), built);
}

}  // namespace
}  // namespace fish::editor
