// Segmentation of every fish of the shared photo set with the user-drawn scribbles, judged against the whole-fish
// truth mask (there is no truth for the body/fin split: parts must be disjoint and fins smaller than the body).
#include <filesystem>
#include <iostream>

#include <gtest/gtest.h>

#include "geom/contour.h"
#include "geom/error.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {


class DatasetTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DatasetTest, UnionMatchesTruthAndPartsAreDisjoint) {
  const fs::path dir = fs::path(FISH_DATA_DIR) / GetParam();
  Project project;
  project.photo = seg::loadPhoto(dir / "photo.png");
  const Mask truth = seg::loadMask(dir / "fish_mask.png");
  std::vector<Part> order;
  for (Part p : kAllParts) {
    const fs::path s = dir / ("scribble_" + std::string(partName(p)) + ".png");
    if (!fs::exists(s)) continue;
    project.part(p).baseLabels = seg::loadScribble(s, project.photo.width, project.photo.height);
    order.push_back(p);
  }
  ASSERT_FALSE(order.empty());
  ASSERT_EQ(order.front(), Part::Body);
  seg::GrabCutOptions opt;
  for (Part p : order) seg::segmentProjectPart(project, p, opt);

  Mask uni(truth.width, truth.height);
  std::vector<int> owners(truth.data.size(), 0);
  const std::size_t bodyArea = project.part(Part::Body).mask.area();
  for (Part p : order) {
    const PartState& s = project.part(p);
    ASSERT_EQ(s.mask.width, truth.width);
    for (std::size_t i = 0; i < s.mask.data.size(); ++i)
      if (s.mask.data[i]) {
        ++owners[i];
        uni.data[i] = 255;
      }
    EXPECT_GT(s.mask.area(), 0u) << partName(p);
    if (p != Part::Body) {
      EXPECT_LT(s.mask.area(), bodyArea) << partName(p) << " is not smaller than the body";
    }
    EXPECT_GE(s.contour.size(), 4u) << partName(p);
    EXPECT_GT(signedArea(s.contour), 0.0) << partName(p);
    std::cout << "  " << GetParam() << " " << partName(p) << ": " << s.mask.area() << " px\n";
  }
  EXPECT_EQ(std::count_if(owners.begin(), owners.end(), [](int c) { return c > 1; }), 0) << "parts overlap";
  const double score = iou(uni, truth);
  std::cout << "  " << GetParam() << " union IoU = " << score << "\n";
  EXPECT_GE(score, 0.97);
}

INSTANTIATE_TEST_SUITE_P(Fish, DatasetTest, ::testing::ValuesIn(test::sharedFishNames()),
                         [](const auto& info) { return info.param; });

}  // namespace
