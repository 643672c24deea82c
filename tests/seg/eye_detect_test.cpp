// seg::detectEye: a synthetic fish with an eye of known place and size; a stripe's rounded end is not an eye; the
// shared photos against eye positions read off the photos by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <optional>

#include <glm/geometric.hpp>

#include "geom/contour.h"
#include "geom/model_builder.h"
#include "seg/eye_detect.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

// A 400 x 200 photo: a light elliptical body (centre (200, 100), 150 x 50, head right) on a dark background, with
// `paint` drawing on top of it; the body is segmented by its ellipse.
template <class Paint>
FishModel syntheticFish(Paint paint) {
  Project p;
  p.photo = Image(400, 200, 3);
  PartState& body = p.part(Part::Body);
  body.mask = Mask(400, 200);
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 400; ++x) {
      const double u = (x - 200) / 150.0, v = (y - 100) / 50.0;
      const bool in = u * u + v * v <= 1.0;
      body.mask.set(x, y, in);
      std::uint8_t* px = p.photo.at(x, y);
      const std::uint8_t g = in ? static_cast<std::uint8_t>(180 + 20 * std::sin(x * 0.3)) : 40;
      px[0] = px[1] = px[2] = g;
      paint(x, y, px);
    }
  body.contour = traceOuterContour(body.mask);
  body.texture = seg::cutoutTexture(p.photo, body.mask);
  ModelParams params;
  params.headRight = true;
  return buildModel(p, params);
}

void disc(int x, int y, std::uint8_t* px, double cx, double cy, double r, std::uint8_t g) {
  if (std::hypot(x - cx, y - cy) <= r) px[0] = px[1] = px[2] = g;
}

TEST(EyeDetect, FindsADarkDiscInTheHead) {
  const FishModel m = syntheticFish([](int x, int y, std::uint8_t* px) { disc(x, y, px, 318, 92, 7, 25); });
  const std::optional<EyeModel> eye = seg::detectEye(m);
  ASSERT_TRUE(eye);
  EXPECT_NEAR(eye->center.x, 318, 1.0);
  EXPECT_NEAR(eye->center.y, 92, 1.0);
  EXPECT_NEAR(eye->radius, 7, 1.5);
}

TEST(EyeDetect, APupilInALightIrisGivesTheWholeEye) {
  // A dark band (as on a clown loach) with a light iris ringed in black and a dark pupil in it.
  const FishModel m = syntheticFish([](int x, int y, std::uint8_t* px) {
    if (x > 300 && x < 340) px[0] = px[1] = px[2] = 60;
    disc(x, y, px, 320, 95, 10, 20);
    disc(x, y, px, 320, 95, 8.5, 150);
    disc(x, y, px, 320, 95, 3.5, 30);
  });
  const std::optional<EyeModel> eye = seg::detectEye(m);
  ASSERT_TRUE(eye);
  EXPECT_NEAR(eye->center.x, 320, 1.0);
  EXPECT_NEAR(eye->center.y, 95, 1.0);
  EXPECT_GE(eye->radius, 7.5);  // the iris' edge (8.5) or the black ring's (10), not the pupil's (3.5)
  EXPECT_LE(eye->radius, 11.5);
}

TEST(EyeDetect, NoEyeNoFalseOne) {
  // Nothing dark in the head; a dark stripe with a rounded end (a half disc) and a dark disc in the tail half.
  const FishModel m = syntheticFish([](int x, int y, std::uint8_t* px) {
    if (x > 300 && x < 316 && y < 100) px[0] = px[1] = px[2] = 30;
    disc(x, y, px, 308, 100, 8, 30);
    disc(x, y, px, 120, 100, 8, 20);
  });
  const std::optional<EyeModel> eye = seg::detectEye(m);
  EXPECT_FALSE(eye) << eye->center.x << "," << eye->center.y << " r " << eye->radius;
  FishModel bare = m;
  bare.bodyTexture = Image();
  EXPECT_FALSE(seg::detectEye(bare));
}

// The shared photos: eye centres and radii read off the photos by hand (photo pixels). The clownfish's head is
// dark all over (no eye to see); the coral trout's eye is a light ring and the moon wrasse's a faint blur, which the
// detector does not find today: a find must be the eye, a miss is reported.
TEST(EyeDetect, SharedPhotos) {
  struct Truth {
    double x, y, r;
  };
  const std::map<std::string, std::optional<Truth>> truth = {
      {"clown_loach_01", Truth{143, 130, 10}}, {"clownfish", std::nullopt},
      {"coraltrout", Truth{467, 151, 10}},     {"dolphinfish", Truth{335, 110, 5}},
      {"giraffe_cichlid_01", Truth{360, 135, 7}}, {"moonwrasse", Truth{296, 51, 5}},
      {"yellow_gourami_01", Truth{439, 117, 15}}};
  int found = 0, eyes = 0;
  for (const std::string& name : test::sharedFishNames()) {
    SCOPED_TRACE(name);
    const fs::path dir = fs::path(FISH_DATA_DIR) / name;
    Project p;
    p.photo = seg::loadPhoto(dir / "photo.png");
    for (Part part : {Part::Body, Part::Caudal}) {  // the caudal fin decides the head
      const fs::path s = dir / ("scribble_" + std::string(partName(part)) + ".png");
      if (!fs::exists(s)) continue;
      p.part(part).baseLabels = seg::loadScribble(s, p.photo.width, p.photo.height);
      seg::segmentProjectPart(p, part, seg::GrabCutOptions{});
    }
    const FishModel m = buildModel(p, ModelParams{});
    const std::optional<EyeModel> eye = seg::detectEye(m);
    const auto it = truth.find(name);
    ASSERT_NE(it, truth.end()) << "no hand-read eye for " << name;
    if (it->second) ++eyes;
    std::printf("%-20s eye %s", name.c_str(), eye ? "" : "none");
    if (eye) std::printf("(%.1f, %.1f) r %.1f", eye->center.x, eye->center.y, eye->radius);
    if (it->second) std::printf("   hand: (%.0f, %.0f) r %.0f", it->second->x, it->second->y, it->second->r);
    std::printf("\n");
    if (!eye) continue;
    ASSERT_TRUE(it->second) << "an eye where there is none to see";
    EXPECT_LE(glm::length(eye->center - glm::dvec2(it->second->x, it->second->y)), 0.5 * it->second->r);
    EXPECT_NEAR(eye->radius, it->second->r, 0.5 * it->second->r);
    ++found;
  }
  std::printf("eyes found on %d of the %d photos that show one\n", found, eyes);
  EXPECT_GE(found, 4);
}

}  // namespace
