// The blend stage's non-GL parts: weights that the UI cannot make invalid, the model catalog over a database folder
// (cache by hash, bad names leave the folder unchanged), blending the chosen models, Document::setModel as one undo
// step, and the fit's target from the body mask. Models: the synthetic fish of tests/geom/blend_test_util.h.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <string>

#include "editor/blend_model.h"
#include "editor/document.h"
#include "geom/blend_test_util.h"
#include "geom/error.h"
#include "io/model_file.h"
#include "support/test_support.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;

class BlendDocumentTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_a = test::synthModel({2.0, 0.0, 1.0, true, true, false, true, 200});
    s_b = test::synthModel({3.5, 0.4, 0.7, true, false, false, true, 40});
  }
  void SetUp() override {
    m_dir = fs::path(FISH_BINARY_DIR) /
            ("blend_document_test_" + std::to_string(::getpid()) + "_" +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }
  // A catalog over a fresh folder holding models a and b.
  ModelCatalog twoModels() {
    ModelCatalog c;
    c.open(m_dir / "db", true);
    EXPECT_EQ(c.add(*s_a, "a"), "a");
    EXPECT_EQ(c.add(*s_b, "b"), "b");
    return c;
  }
  static inline std::optional<FishModel> s_a, s_b;
  fs::path m_dir;
};

TEST(BlendWeightsTest, UiWeightsAreAlwaysFiniteAndInRange) {
  EXPECT_EQ(clampWeight(std::numeric_limits<double>::quiet_NaN()), 0.0);
  EXPECT_EQ(clampWeight(-0.5), 0.0);
  EXPECT_EQ(clampWeight(3.0), 1.0);
  EXPECT_EQ(clampWeight(std::numeric_limits<double>::infinity()), 1.0);
  EXPECT_EQ(clampWeight(0.25), 0.25);
  BlendWeights w;
  w.set("a", -2.0);
  w.set("b", std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(w.chosen("a"));
  EXPECT_EQ(w.weight("a"), 0.0);
  EXPECT_EQ(w.weight("b"), 0.0);
  w.choose("c", true);
  EXPECT_EQ(w.weight("c"), 1.0);  // a newly ticked model starts at 1
  w.set("c", 0.4);
  w.choose("c", true);  // ticking again keeps the weight
  EXPECT_EQ(w.weight("c"), 0.4);
  w.renamed("c", "d");
  EXPECT_FALSE(w.chosen("c"));
  EXPECT_EQ(w.weight("d"), 0.4);
  w.choose("d", false);
  EXPECT_FALSE(w.chosen("d"));
}

TEST_F(BlendDocumentTest, CatalogAddsRenamesRemovesAndRefusesBadNames) {
  ModelCatalog c = twoModels();
  ASSERT_EQ(c.entries().size(), 2u);
  const std::vector<io::ModelEntry> before = c.entries();
  const std::uint64_t rev = c.revision();
  test::expectError([&] { c.add(*s_a, "../evil"); }, ExitCode::Usage, {"bad model name"});
  test::expectError([&] { c.add(*s_a, "b"); }, ExitCode::Usage, {"already exists"});
  test::expectError([&] { c.rename("a", "b"); }, ExitCode::Usage, {"already exists"});
  test::expectError([&] { c.rename("a", "-x"); }, ExitCode::Usage, {"bad model name"});
  test::expectError([&] { c.remove("zzz"); }, ExitCode::Usage, {"no model named"});
  c.refresh();
  EXPECT_EQ(c.entries(), before);  // nothing changed on disk
  EXPECT_EQ(c.revision(), rev);
  c.rename("a", "alpha");
  EXPECT_EQ(c.find("a"), nullptr);
  ASSERT_NE(c.find("alpha"), nullptr);
  EXPECT_TRUE(fs::exists(m_dir / "db" / "alpha.glb"));
  c.remove("b");
  EXPECT_EQ(c.entries().size(), 1u);
  EXPECT_FALSE(fs::exists(m_dir / "db" / "b.glb"));
  EXPECT_GT(c.revision(), rev);
}

TEST_F(BlendDocumentTest, CanonicalFormsAreCachedByHash) {
  ModelCatalog c = twoModels();
  const CanonicalModel* first = &c.canonical(*c.find("a"));
  EXPECT_EQ(c.cachedModels(), 1u);
  EXPECT_EQ(&c.canonical(*c.find("a")), first);  // no second load
  EXPECT_EQ(*first, toCanonical(io::loadModel(c.find("a")->file)));
  // Renaming keeps the bytes, so the cache entry survives; removing drops it.
  c.rename("a", "a2");
  EXPECT_EQ(&c.canonical(*c.find("a2")), first);
  c.remove("a2");
  EXPECT_EQ(c.cachedModels(), 0u);
}

TEST_F(BlendDocumentTest, WeightOneOnOneModelIsThatModelAndZeroSumIsAnError) {
  ModelCatalog c = twoModels();
  BlendWeights w;
  w.set("a", 0.0);
  w.set("b", 1.0);
  const BlendInputs in = gatherBlend(c, w);
  ASSERT_EQ(in.names, (std::vector<std::string>{"a", "b"}));
  const FishModel blended = blendChosen(in, true);
  const FishModel expected = fromCanonical(c.canonical(*c.find("b")));
  EXPECT_EQ(blended.sections, expected.sections);
  EXPECT_EQ(blended.bodyTexture, expected.bodyTexture);
  EXPECT_EQ(blended.fins.size(), expected.fins.size());
  w.set("b", 0.0);
  test::expectError([&] { blendChosen(gatherBlend(c, w), true); }, ExitCode::DataErr, {"sum to 0"});
  test::expectError([&] { blendChosen(gatherBlend(c, BlendWeights{}), true); }, ExitCode::DataErr, {"no model"});
  // Unnormalised: the weight sum scales the fish.
  w.set("a", 0.5);
  const FishModel half = blendChosen(gatherBlend(c, w), false);
  EXPECT_NEAR(half.axis.length(), 0.5 * fromCanonical(c.canonical(*c.find("a"))).axis.length(), 1e-6);
}

TEST_F(BlendDocumentTest, SetModelIsOneUndoStep) {
  Document doc;
  doc.setModel(*s_a, "Apply blend");
  ASSERT_TRUE(doc.hasModel());
  const std::uint64_t rev = doc.modelRevision();
  doc.setModel(*s_b, "Apply blend");
  EXPECT_EQ(doc.undoCount(), 2u);
  EXPECT_EQ(doc.undoLabel(), "Apply blend");
  EXPECT_EQ(doc.model()->sections, s_b->sections);
  EXPECT_EQ(doc.modelParams(), s_b->params);
  ASSERT_TRUE(doc.undo());
  EXPECT_EQ(doc.model()->sections, s_a->sections);
  EXPECT_GT(doc.modelRevision(), rev);
  ASSERT_TRUE(doc.undo());
  EXPECT_FALSE(doc.hasModel());
  // A broken model is refused and leaves the document unchanged.
  FishModel bad = *s_a;
  bad.sections.clear();
  EXPECT_THROW(doc.setModel(bad, "Apply blend"), Error);
  EXPECT_FALSE(doc.hasModel());
  EXPECT_EQ(doc.undoCount(), 0u);
}

TEST_F(BlendDocumentTest, FitTargetFromTheBodyMask) {
  Project p = test::synthProject({});
  test::expectError([&] { fitTarget(Project{}, kPaperFitSize); }, ExitCode::DataErr, {"no body mask"});
  test::expectError([&] { fitTarget(p, {0, 10}); }, ExitCode::Usage, {"fit size"});
  const Mask t = fitTarget(p, kPaperFitSize);
  EXPECT_EQ(t.width, 341);
  EXPECT_EQ(t.height, 213);
  // The resampled area scales with the pixel area (within the boundary pixels).
  const double scale = (341.0 * 213.0) / (240.0 * 120.0);
  EXPECT_NEAR(static_cast<double>(t.area()), scale * p.part(Part::Body).mask.area(), 0.03 * t.area());
  EXPECT_EQ(fitTarget(p, {240, 120}).data, p.part(Part::Body).mask.data);  // same size: unchanged
  Project full = p;
  full.part(Part::Body).mask = Mask(240, 120, 255);
  test::expectError([&] { fitTarget(full, kPaperFitSize); }, ExitCode::DataErr, {"all inside"});
  Project empty = p;
  empty.part(Part::Body).mask = Mask(240, 120);
  test::expectError([&] { fitTarget(empty, kPaperFitSize); }, ExitCode::DataErr, {"empty"});
}

}  // namespace
}  // namespace fish::editor
