// Headless editor test: whole EditorApp frames (ImGui + opengl3 backend + CanvasRenderer) on an EGL surfaceless
// context, driven by synthetic input through ImGui's io (MousePos, MouseDown[], KeysDown[] with GLFW key codes),
// checking what the Document recorded and what was drawn.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <glm/geometric.hpp>
#include <imgui.h>

#include "editor/editor_app.h"
#include "editor/view_math.h"
#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"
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

  std::unique_ptr<EditorApp> app;

 private:
  static inline std::unique_ptr<gl::Context> s_context;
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
  const fs::path dir = fs::path(FISH_BINARY_DIR) / "test_tmp" / "editor_headless";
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

  const fs::path dir = fs::path(FISH_BINARY_DIR) / "test_tmp" / "editor_headless";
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

}  // namespace
}  // namespace fish::editor
