// CanvasRenderer against its CPU oracle: canvasBlend for the colour, and the view mapping
// (canvas = photo * zoom + offset, nearest photo texel under each canvas pixel's centre) done on the CPU.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "gl/canvas_renderer.h"
#include "gl/render_target.h"
#include "gl_test_context.h"

namespace fish::gl::test {
namespace {

struct Scene {
  Image photo;
  std::vector<std::uint8_t> owners;
  LabelMap labels;
};

// Random colours; owners cover every part value plus "none" and an out-of-range value; labels all three values.
Scene randomScene(int width, int height, unsigned seed) {
  std::mt19937 rng(seed);
  Scene s;
  s.photo = Image(width, height, 3);
  for (auto& p : s.photo.pixels) p = static_cast<std::uint8_t>(rng());
  s.owners.resize(static_cast<std::size_t>(width) * height);
  for (auto& o : s.owners) {
    const unsigned r = rng() % 12;
    o = static_cast<std::uint8_t>(r <= kPartCount ? r : (r == 8 ? 200 : 0));
  }
  s.labels = LabelMap(width, height);
  for (auto& l : s.labels.data) l = static_cast<std::uint8_t>(rng() % 3);
  return s;
}

std::uint8_t unorm8(float v) { return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

// The CPU picture: same float mapping as canvas.frag, then canvasBlend.
Image expectedCanvas(const Scene& s, glm::ivec2 size, const CanvasView& view, const CanvasStyle& style) {
  Image out(size.x, size.y, 4);
  for (int y = 0; y < size.y; ++y) {
    for (int x = 0; x < size.x; ++x) {
      const glm::vec2 centre(static_cast<float>(x) + 0.5f, static_cast<float>(y) + 0.5f);
      const glm::vec2 photoPos = (centre - view.offset) / view.zoom;
      const int px = static_cast<int>(std::floor(photoPos.x));
      const int py = static_cast<int>(std::floor(photoPos.y));
      std::uint8_t* o = out.at(x, y);
      o[3] = 255;
      if (px < 0 || py < 0 || px >= s.photo.width || py >= s.photo.height) {
        for (int c = 0; c < 3; ++c) o[c] = unorm8(style.background[std::size_t(c)]);
        continue;
      }
      const std::uint8_t* p = s.photo.at(px, py);
      const auto blended = canvasBlend({p[0], p[1], p[2]},
                                       s.owners[static_cast<std::size_t>(py) * s.photo.width + px],
                                       s.labels.at(px, py), style);
      for (int c = 0; c < 3; ++c) o[c] = blended[std::size_t(c)];
    }
  }
  return out;
}

void writePpm(const std::filesystem::path& path, const Image& image) {
  std::ofstream out(path, std::ios::binary);
  out << "P6\n" << image.width << " " << image.height << "\n255\n";
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) out.write(reinterpret_cast<const char*>(image.at(x, y)), 3);
}

// Max per-channel difference (prints it and how many channels differ at all); on failure writes actual,
// expected and diff images into the build tree.
int compareAndReport(const Image& actual, const Image& expected, const std::string& name) {
  EXPECT_EQ(actual.width, expected.width);
  EXPECT_EQ(actual.height, expected.height);
  EXPECT_EQ(actual.channels, 4);
  if (actual.width != expected.width || actual.height != expected.height || actual.channels != 4) return 255;
  int maxDiff = 0;
  long differing = 0;
  Image diff(actual.width, actual.height, 4);
  for (int y = 0; y < actual.height; ++y)
    for (int x = 0; x < actual.width; ++x)
      for (int c = 0; c < 4; ++c) {
        const int d = std::abs(int(actual.at(x, y)[c]) - int(expected.at(x, y)[c]));
        maxDiff = std::max(maxDiff, d);
        differing += d != 0;
        if (c < 3) diff.at(x, y)[c] = static_cast<std::uint8_t>(std::min(255, d * 64));
      }
  std::printf("%s: max difference %d, %ld of %zu channels differ\n", name.c_str(), maxDiff, differing,
              actual.pixels.size());
  if (maxDiff > 1) {
    const auto dir = std::filesystem::path(FISH_BINARY_DIR) / "tests" / "gl" / "failures";
    std::filesystem::create_directories(dir);
    writePpm(dir / (name + "_actual.ppm"), actual);
    writePpm(dir / (name + "_expected.ppm"), expected);
    writePpm(dir / (name + "_diff.ppm"), diff);
    ADD_FAILURE() << name << ": max difference " << maxDiff << "; images written to " << dir;
  }
  return maxDiff;
}

class CanvasRendererTest : public GlTest {
 protected:
  // One renderer per case; the context outlives it (it is made in SetUpTestSuite).
  void renderAndCompare(const Scene& scene, glm::ivec2 size, const CanvasView& view, const CanvasStyle& style,
                        const std::string& name) {
    CanvasRenderer renderer;
    renderer.setPhoto(scene.photo);
    renderer.setPartMap(scene.owners);
    renderer.setLabels(scene.labels);
    const unsigned texture = renderer.render(size, view, style);
    ASSERT_NE(texture, 0u);
    EXPECT_TRUE(glIsTexture(texture));
    const Image actual = renderer.readPixels();
    // Tolerance 1: the oracle mirrors Mesa llvmpipe 22.3's unorm8 conversions (times 1/255 on fetch, ties to
    // even on store) and matches it exactly (0 channels differ, printed). The GL spec allows other drivers to
    // round differently in the last bit, which moves values sitting on n + 0.5 by one.
    EXPECT_LE(compareAndReport(actual, expectedCanvas(scene, size, view, style), name), 1);
  }
};

TEST_F(CanvasRendererTest, CanvasBlendAnalyticCases) {
  CanvasStyle style;
  const std::array<std::uint8_t, 3> photo = {10, 120, 240};
  EXPECT_EQ(canvasBlend(photo, 0, Label::Unmarked, style), photo);
  EXPECT_EQ(canvasBlend(photo, 200, Label::Unmarked, style), photo) << "owner beyond the part count is no part";

  style.maskOpacity = 1.0f;
  for (Part p : kAllParts)
    EXPECT_EQ(canvasBlend(photo, static_cast<std::uint8_t>(1 + partIndex(p)), Label::Unmarked, style), partColor(p));
  style.maskOpacity = 0.0f;
  EXPECT_EQ(canvasBlend(photo, 3, Label::Unmarked, style), photo);

  style.strokeOpacity = 1.0f;
  EXPECT_EQ(canvasBlend(photo, 3, Label::Foreground, style), (std::array<std::uint8_t, 3>{255, 0, 0}));
  EXPECT_EQ(canvasBlend(photo, 3, Label::Background, style), (std::array<std::uint8_t, 3>{0, 0, 255}));
  style.showStrokes = false;
  EXPECT_EQ(canvasBlend(photo, 0, Label::Foreground, style), photo);

  // Half way: (10 + 255) / 2 = 132.5 is a tie and goes to even, 132, as llvmpipe stores it; (120 + 0) / 2 = 60.
  style.showStrokes = true;
  style.strokeOpacity = 0.5f;
  EXPECT_EQ(canvasBlend(photo, 0, Label::Foreground, style), (std::array<std::uint8_t, 3>{132, 60, 120}));
  style.showMasks = false;
  style.maskOpacity = 1.0f;
  EXPECT_EQ(canvasBlend(photo, 1, Label::Unmarked, style), photo);
}

TEST_F(CanvasRendererTest, ZoomOneMatchesTheOracle) {
  const Scene scene = randomScene(37, 23, 1);
  // Larger than the photo: the right and bottom bands are background.
  renderAndCompare(scene, {45, 30}, CanvasView{{0.0f, 0.0f}, 1.0f}, CanvasStyle{}, "zoom1");
}

// Offsets are chosen so no photo texel edge passes through a canvas pixel centre: there the floor() would depend
// on the last bit of the GPU's division.
TEST_F(CanvasRendererTest, ZoomThreeWithOffsetMatchesTheOracle) {
  const Scene scene = randomScene(37, 23, 2);
  renderAndCompare(scene, {100, 80}, CanvasView{{-10.25f, 6.75f}, 3.0f}, CanvasStyle{}, "zoom3");
}

TEST_F(CanvasRendererTest, ZoomedOutIsNearestAndMatchesTheOracle) {
  const Scene scene = randomScene(37, 23, 3);
  renderAndCompare(scene, {30, 20}, CanvasView{{3.25f, 2.75f}, 0.5f}, CanvasStyle{}, "zoom_half");
}

TEST_F(CanvasRendererTest, HiddenOverlaysAndOpaqueOverlaysMatchTheOracle) {
  const Scene scene = randomScene(37, 23, 4);
  CanvasStyle hidden;
  hidden.showMasks = false;
  hidden.showStrokes = false;
  hidden.background = {1.0f, 0.0f, 0.5f};
  renderAndCompare(scene, {50, 40}, CanvasView{{5.25f, 3.25f}, 1.0f}, hidden, "hidden");
  CanvasStyle opaque;
  opaque.maskOpacity = 1.0f;
  opaque.strokeOpacity = 0.3f;
  renderAndCompare(scene, {50, 40}, CanvasView{{0.25f, 0.25f}, 1.5f}, opaque, "opaque");
}

TEST_F(CanvasRendererTest, OutsideThePhotoIsTheBackgroundEverywhere) {
  const Scene scene = randomScene(8, 6, 5);
  CanvasRenderer renderer;
  renderer.setPhoto(scene.photo);
  CanvasStyle style;
  style.background = {0.2f, 0.4f, 0.8f};
  // The photo sits entirely right of the canvas.
  renderer.render({20, 10}, CanvasView{{25.0f, 0.0f}, 2.0f}, style);
  const Image image = renderer.readPixels();
  ASSERT_EQ(image.width, 20);
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) {
      const std::uint8_t* p = image.at(x, y);
      ASSERT_EQ(p[0], 51);
      ASSERT_EQ(p[1], 102);
      ASSERT_EQ(p[2], 204);
      ASSERT_EQ(p[3], 255);
    }
}

TEST_F(CanvasRendererTest, ReadPixelsIsTopRowFirst) {
  // Photo: top row white, the rest black. At zoom 1 the canvas' top row must read back white.
  Image photo(4, 3, 3, 0);
  for (int x = 0; x < 4; ++x) photo.at(x, 0)[0] = photo.at(x, 0)[1] = photo.at(x, 0)[2] = 255;
  CanvasRenderer renderer;
  renderer.setPhoto(photo);
  renderer.render({4, 3}, CanvasView{}, CanvasStyle{});
  const Image image = renderer.readPixels();
  EXPECT_EQ(image.at(2, 0)[0], 255);
  EXPECT_EQ(image.at(2, 1)[0], 0);
  EXPECT_EQ(image.at(2, 2)[0], 0);
}

TEST_F(CanvasRendererTest, SetPhotoResetsOverlays) {
  Scene scene = randomScene(9, 7, 6);
  CanvasRenderer renderer;
  renderer.setPhoto(scene.photo);
  renderer.setPartMap(scene.owners);
  renderer.setLabels(scene.labels);
  renderer.setPhoto(scene.photo);  // same size: the overlays must still be cleared
  renderer.render({9, 7}, CanvasView{}, CanvasStyle{});
  scene.owners.assign(scene.owners.size(), 0);
  scene.labels = LabelMap(9, 7);
  EXPECT_LE(compareAndReport(renderer.readPixels(), expectedCanvas(scene, {9, 7}, CanvasView{}, CanvasStyle{}),
                             "reset"),
            1);
}

TEST_F(CanvasRendererTest, WithoutAPhotoOnlyTheBackgroundIsDrawn) {
  CanvasRenderer renderer;
  CanvasStyle style;
  style.background = {0.0f, 1.0f, 0.0f};
  renderer.render({5, 4}, CanvasView{}, style);
  const Image image = renderer.readPixels();
  ASSERT_EQ(image.width, 5);
  EXPECT_EQ(image.at(4, 3)[1], 255);
  EXPECT_EQ(image.at(0, 0)[0], 0);
}

TEST_F(CanvasRendererTest, RejectsMismatchedOverlaysAndBadViews) {
  CanvasRenderer renderer;
  EXPECT_THROW(renderer.setLabels(LabelMap(3, 3)), fish::Error) << "labels before a photo";
  renderer.setPhoto(Image(4, 3, 3));
  EXPECT_THROW(renderer.setPartMap(std::vector<std::uint8_t>(11)), fish::Error);
  EXPECT_THROW(renderer.setLabels(LabelMap(3, 4)), fish::Error);
  EXPECT_THROW(renderer.setPhoto(Image(4, 3, 1)), fish::Error);
  EXPECT_THROW(renderer.render({4, 4}, CanvasView{{0.0f, 0.0f}, 0.0f}, CanvasStyle{}), fish::Error);
}

TEST_F(CanvasRendererTest, EmptySizeDrawsNothing) {
  CanvasRenderer renderer;
  renderer.setPhoto(Image(4, 3, 3));
  EXPECT_EQ(renderer.render({0, 10}, CanvasView{}, CanvasStyle{}), 0u);
  EXPECT_TRUE(renderer.readPixels().empty());
}

TEST_F(CanvasRendererTest, RenderRestoresTheCallersState) {
  RenderTarget other = RenderTarget::create({8, 8});
  other.framebuffer().bind(GL_DRAW_FRAMEBUFFER);
  glViewport(1, 2, 5, 6);
  glEnable(GL_BLEND);
  glEnable(GL_SCISSOR_TEST);
  glScissor(0, 0, 1, 1);  // would clip the canvas pass to one pixel if left on
  VertexArray vao = VertexArray::create();
  vao.bind();

  const Scene scene = randomScene(6, 5, 7);
  CanvasRenderer renderer;
  renderer.setPhoto(scene.photo);
  renderer.render({6, 5}, CanvasView{}, CanvasStyle{});

  GLint framebuffer = 0, viewport[4] = {}, vertexArray = 0;
  glGetIntegerv(GL_DRAW_FRAMEBUFFER_BINDING, &framebuffer);
  glGetIntegerv(GL_VIEWPORT, viewport);
  glGetIntegerv(GL_VERTEX_ARRAY_BINDING, &vertexArray);
  EXPECT_EQ(GLuint(framebuffer), other.framebuffer().id());
  EXPECT_EQ(viewport[0], 1);
  EXPECT_EQ(viewport[3], 6);
  EXPECT_EQ(GLuint(vertexArray), vao.id());
  EXPECT_TRUE(glIsEnabled(GL_BLEND));
  EXPECT_TRUE(glIsEnabled(GL_SCISSOR_TEST));
  glDisable(GL_BLEND);
  glDisable(GL_SCISSOR_TEST);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);

  Scene expected = scene;
  expected.owners.assign(expected.owners.size(), 0);
  expected.labels = LabelMap(6, 5);
  EXPECT_LE(compareAndReport(renderer.readPixels(), expectedCanvas(expected, {6, 5}, CanvasView{}, CanvasStyle{}),
                             "state"),
            1);
}

}  // namespace
}  // namespace fish::gl::test
