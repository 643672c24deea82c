// The model builder on the shared photo set: the whole-fish truth masks (fish_mask.png, fins included) traced as
// the body, and one fish segmented into parts with its scribbles.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include <glm/geometric.hpp>

#include "geom/contour.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {


class TruthMaskModel : public ::testing::TestWithParam<std::string> {};

TEST_P(TruthMaskModel, HeadDirectionAndClosedMesh) {
  const fs::path dir = fs::path(FISH_DATA_DIR) / GetParam();
  Project p;
  PartState& body = p.part(Part::Body);
  body.mask = seg::loadMask(dir / "fish_mask.png");
  body.contour = traceOuterContour(body.mask);
  const FishModel m = buildModel(p, ModelParams{});
  // ../shared/data/fish/README.md: every fish faces right except clown_loach_01.
  const bool expectRight = GetParam() != "clown_loach_01";
  EXPECT_EQ(m.axis.headRight, expectRight) << GetParam();
  EXPECT_EQ(headRightFromOutline(m.bodyOutline), expectRight) << GetParam();
  EXPECT_LE(std::abs(m.axis.tiltDegrees), 20.0);
  EXPECT_LT(m.fitMeanError, 1.5) << GetParam();
  const MeshData mesh = bodyMesh(m);
  EXPECT_EQ(boundaryEdgeCount(mesh), 0u);
  EXPECT_EQ(eulerCharacteristic(mesh), 2);
  EXPECT_TRUE(isOutwardOriented(mesh));
  std::printf("%-20s head %s tilt %6.2f deg  fit mean %.3f max %.3f px  sections %zu\n", GetParam().c_str(),
              m.axis.headRight ? "right" : "left ", m.axis.tiltDegrees, m.fitMeanError, m.fitMaxError,
              m.sections.size());
}

INSTANTIATE_TEST_SUITE_P(SharedFish, TruthMaskModel, ::testing::ValuesIn(test::sharedFishNames("fish_mask.png")),
                         [](const auto& info) { return info.param; });

// Segmented parts (GrabCut with the user scribbles): the caudal fin decides the head; fins attach.
TEST(SegmentedModel, ClownLoachFromScribbles) {
  const fs::path dir = fs::path(FISH_DATA_DIR) / "clown_loach_01";
  if (!fs::exists(dir / "photo.png")) GTEST_SKIP() << "no shared data";
  Project p;
  p.photo = seg::loadPhoto(dir / "photo.png");
  std::vector<Part> order;
  for (Part part : kAllParts) {
    const fs::path s = dir / ("scribble_" + std::string(partName(part)) + ".png");
    if (!fs::exists(s)) continue;
    p.part(part).baseLabels = seg::loadScribble(s, p.photo.width, p.photo.height);
    order.push_back(part);
  }
  for (Part part : order) seg::segmentProjectPart(p, part, seg::GrabCutOptions{});
  const FishModel m = buildModel(p, ModelParams{});
  EXPECT_FALSE(m.axis.headRight);
  EXPECT_EQ(m.fins.size(), order.size() - 1);
  EXPECT_EQ(m.bodyTexture.width, p.photo.width);
  for (const FinModel& f : m.fins) {
    EXPECT_GT(glm::length(f.baseB - f.baseA), 2.0) << partName(f.kind);
    EXPECT_EQ(f.texture.width, p.photo.width);
    std::printf("%-9s base (%.0f,%.0f)-(%.0f,%.0f) depth %.1f fit %.2f/%.2f px\n", std::string(partName(f.kind)).c_str(),
                f.baseA.x, f.baseA.y, f.baseB.x, f.baseB.y, f.depth, f.fitMeanError, f.fitMaxError);
  }
  const MeshData mesh = bodyMesh(m);
  EXPECT_TRUE(isOutwardOriented(mesh));
  EXPECT_EQ(eulerCharacteristic(mesh), 2);
  for (const FinMesh& f : finMeshes(m)) EXPECT_GT(f.mesh.triangleCount(), 0u);
}

}  // namespace
