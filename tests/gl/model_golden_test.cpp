// Golden images of the textured sample model (data/sample): the side view in the photo frame and the
// three-quarter preset, compared with a max and a mean per-pixel threshold (after Magnum's image comparisons).
//
// The goldens are tests/gl/golden/*.png, written by this test on llvmpipe. After an intended change to the
// renderer, the segmentation or the model builder, regenerate them and look at them before committing:
//   FISH_UPDATE_GOLDEN=1 build/tests/gl/gl_model_golden_test
// On a mismatch the actual image and a diff (|actual - golden| x 4 per channel) are written to
// <build>/tests/gl/failures/.
#include <algorithm>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "gl_test_context.h"
#include "io/atomic_file.h"
#include "sample_model.h"
#include "seg/image_io.h"

namespace fish::gl::test {
namespace {

namespace fs = std::filesystem;

struct Thresholds {
  int max = 0;       // largest per-pixel difference (max over the channels, 0..255)
  double mean = 0;   // mean of that over all pixels
};

// Thresholds per driver. llvmpipe (Mesa 22.3, LLVM 15) reproduces the goldens it wrote bit for bit, with 256-bit
// (AVX2) and 128-bit (LP_NATIVE_VECTOR_WIDTH=128) code paths alike: measured max 0, mean 0, so it gets no
// tolerance; a difference there is a real change. No other driver has been measured (no GPU was available): they
// get thresholds that are a guess, loose because rasterization tie-breaks, derivatives and texture filtering all
// differ between drivers (an edge pixel can change completely, so the max bounds nothing there; the mean does).
Thresholds thresholdsFor(const std::string& renderer) {
  if (renderer.find("llvmpipe") != std::string::npos) return {0, 0.0};
  return {255, 2.0};
}

bool updateGoldens() {
  const char* v = std::getenv("FISH_UPDATE_GOLDEN");
  return v != nullptr && std::string(v) == "1";
}

class ModelGoldenTest : public GlTest {
 protected:
  static void SetUpTestSuite() {
    GlTest::SetUpTestSuite();
    try {
      s_model = std::make_unique<FishModel>(buildSampleModel());
    } catch (const Error& e) {
      s_modelError = e.what();
    }
  }
  static void TearDownTestSuite() {
    s_model.reset();
    GlTest::TearDownTestSuite();
  }

  void compareWithGolden(const Image& actual, const std::string& name) {
    const fs::path golden = fs::path(FISH_SOURCE_DIR) / "tests" / "gl" / "golden" / (name + ".png");
    if (updateGoldens()) {
      fs::create_directories(golden.parent_path());
      io::writeFileAtomic(golden, seg::encodePng(actual));
      std::printf("%s: golden rewritten (%s)\n", name.c_str(), golden.c_str());
      return;
    }
    ASSERT_TRUE(fs::exists(golden)) << golden << " is missing; run with FISH_UPDATE_GOLDEN=1 to create it";
    const Image expected = seg::decodePng(seg::readFileBytes(golden), golden.string());
    ASSERT_EQ(expected.width, actual.width) << name;
    ASSERT_EQ(expected.height, actual.height) << name;
    const int ec = expected.channels, ac = actual.channels;
    ASSERT_GE(ec, 3);
    Image diff(actual.width, actual.height, 3);
    int maxDiff = 0;
    double sum = 0;
    std::size_t differing = 0;
    for (int y = 0; y < actual.height; ++y)
      for (int x = 0; x < actual.width; ++x) {
        int d = 0;
        for (int c = 0; c < 4; ++c) {
          const int e = c < ec ? expected.pixels[(std::size_t(y) * expected.width + x) * ec + c] : 255;
          const int a = c < ac ? actual.pixels[(std::size_t(y) * actual.width + x) * ac + c] : 255;
          d = std::max(d, std::abs(a - e));
          if (c < 3) diff.at(x, y)[c] = static_cast<std::uint8_t>(std::min(255, 4 * std::abs(a - e)));
        }
        maxDiff = std::max(maxDiff, d);
        sum += d;
        differing += d != 0;
      }
    const double mean = sum / double(actual.width * actual.height);
    const std::string renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
    const Thresholds t = thresholdsFor(renderer);
    std::printf("%s on %s: max difference %d (threshold %d), mean %.4f (threshold %.4f), %zu pixels differ\n",
                name.c_str(), renderer.c_str(), maxDiff, t.max, mean, t.mean, differing);
    if (maxDiff > t.max || mean > t.mean) {
      const fs::path dir = fs::path(FISH_BINARY_DIR) / "tests" / "gl" / "failures";
      fs::create_directories(dir);
      io::writeFileAtomic(dir / (name + "_actual.png"), seg::encodePng(actual));
      io::writeFileAtomic(dir / (name + "_diff.png"), seg::encodePng(diff));
      ADD_FAILURE() << name << ": max " << maxDiff << " > " << t.max << " or mean " << mean << " > " << t.mean
                    << "; actual and diff written to " << dir;
    }
  }

  static inline std::unique_ptr<FishModel> s_model;
  static inline std::string s_modelError;
};

TEST_F(ModelGoldenTest, TexturedSideView) {
  ASSERT_TRUE(s_model) << s_modelError;
  ModelRenderer r;
  r.setModel(*s_model);
  // Half the photo size: the photo frame scaled down, so texture minification (mipmaps) is in the picture too.
  RenderTarget target = RenderTarget::create({s_model->photoWidth / 2, s_model->photoHeight / 2});
  r.render(target, ViewParams::photoFrame(), RenderStyle());
  compareWithGolden(target.readRgba(), "sample_side");
}

TEST_F(ModelGoldenTest, TexturedThreeQuarterView) {
  ASSERT_TRUE(s_model) << s_modelError;
  ModelRenderer r;
  r.setModel(*s_model);
  const glm::ivec2 size(320, 200);
  RenderTarget target = RenderTarget::create(size);
  r.render(target, r.presetView(ViewPreset::ThreeQuarter, size, true), RenderStyle());
  compareWithGolden(target.readRgba(), "sample_three_quarter");
}

// Eyes draw with the body: a side-view silhouette does not change (they lie inside the body's outline), the
// three-quarter picture changes around the eye only (its bulge catches the light differently).
TEST_F(ModelGoldenTest, EyesDrawWithTheBody) {
  ASSERT_TRUE(s_model) << s_modelError;
  FishModel withEye = *s_model;
  const BodySection& sec = withEye.sections[withEye.sections.size() * 9 / 10];
  withEye.eye = EyeModel{sec.center + 0.3 * sec.a * withEye.axis.normalUp(), 0.3 * sec.a};
  ASSERT_EQ(eyeMeshes(withEye).size(), 2u);
  ModelRenderer plain, eyed;
  plain.setModel(*s_model);
  eyed.setModel(withEye);
  const glm::ivec2 photo(s_model->photoWidth, s_model->photoHeight);
  RenderTarget a = RenderTarget::create(photo), b = RenderTarget::create(photo);
  RenderStyle sil;
  sil.silhouette = true;
  plain.render(a, ViewParams::photoFrame(), sil);
  eyed.render(b, ViewParams::photoFrame(), sil);
  EXPECT_TRUE(readSilhouette(a) == readSilhouette(b));
  const glm::ivec2 size(320, 200);
  RenderTarget c = RenderTarget::create(size), d = RenderTarget::create(size);
  const ViewParams view = plain.presetView(ViewPreset::ThreeQuarter, size, true);
  plain.render(c, view, RenderStyle());
  eyed.render(d, view, RenderStyle());
  const Image ic = c.readRgba(), id = d.readRgba();
  std::size_t differ = 0;
  for (std::size_t i = 0; i < ic.pixels.size(); i += 4) differ += std::memcmp(&ic.pixels[i], &id.pixels[i], 4) != 0;
  std::printf("eye: %zu of %d pixels change in the three-quarter view\n", differ, size.x * size.y);
  EXPECT_GT(differ, 10u);
  EXPECT_LT(differ, std::size_t(size.x * size.y / 50));
}

TEST_F(ModelGoldenTest, OverlaysOnTheSampleModel) {
  // Not a golden: the wireframe and section curves draw on the real model, and a silhouette at photo size covers the
  // truth mask.
  ASSERT_TRUE(s_model) << s_modelError;
  ModelRenderer r;
  r.setModel(*s_model);
  const glm::ivec2 photo(s_model->photoWidth, s_model->photoHeight);
  RenderTarget target = RenderTarget::create(photo);
  RenderStyle style;
  style.silhouette = true;
  r.render(target, ViewParams::photoFrame(), style);
  const Mask sil = readSilhouette(target);
  const Mask truth = seg::loadMask(fs::path(FISH_SOURCE_DIR) / "data" / "sample" / "fish_mask.png");
  const double fishIou = iou(sil, truth);
  std::printf("sample silhouette IoU %.4f\n", fishIou);
  EXPECT_GE(fishIou, 0.95);
  RenderStyle overlays;
  overlays.wireframe = true;
  overlays.sectionCurves = true;
  overlays.highlightSection = 20;
  r.render(target, r.presetView(ViewPreset::ThreeQuarter, photo, true), overlays);
  const Image img = target.readRgba();
  std::size_t section = 0, highlight = 0;
  for (int i = 0; i < img.width * img.height; ++i) {
    const std::uint8_t* p = img.pixels.data() + std::size_t(i) * 4;
    section += p[0] == 255 && p[1] > 200 && p[1] < 230 && p[2] < 40;
    highlight += p[0] == 255 && p[1] > 40 && p[1] < 60 && p[2] > 40 && p[2] < 60;
  }
  EXPECT_GT(section, 500u);
  EXPECT_GT(highlight, 20u);
}

}  // namespace
}  // namespace fish::gl::test
