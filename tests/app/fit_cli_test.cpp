// `fishmodel db add|list` and `fishmodel fit` as outside checks use them, run as child processes: the database round
// trip, recovery of a known blend (weights and IoU), the --iterations 0 baseline, the saved model's render (saved =
// fitted, at the mask's size and at --size), --head / --models / --top-k, and every bad input's exit code with no
// output left behind (or an existing one untouched).
//
// Models: three synthetic body-only fish (tests/gl/synthetic_fish.h: analytic profiles, built by fish::buildModel,
// no GrabCut), so the suite is fast and deterministic. Target: the blend w* of their body outlines
// (fish::blendBodyOutline) placed in a box of a 341x213 frame and rasterized by geom's CPU rasterizer.
#include <gtest/gtest.h>

#include <unistd.h>

#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geom/blend.h"
#include "geom/image.h"
#include "gl/synthetic_fish.h"
#include "io/model_file.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

struct Result {
  int status = -1;
  std::string out, err;
  nlohmann::json json() const { return nlohmann::json::parse(out, nullptr, false); }
};

using test::slurp;

using test::writeBytes;

std::string quote(const std::string& s) { return test::shellQuote(s); }
std::string quote(const fs::path& p) { return test::shellQuote(p.string()); }

const std::vector<double> k_truth = {0.6, 0.3, 0.1};  // the known blend of models a, b, c
const std::vector<test::FishShape> k_shapes = {
    {0.35, 0.6, 0.12, 0.0}, {0.22, 0.4, 0.35, 0.25}, {0.5, 0.75, 0.06, -0.2}};

class FitCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // Per process: CTest runs each discovered test in its own process, several at once (ctest -j).
    s_dir = fs::path(FISH_BINARY_DIR) / ("fit_cli_test_tmp_" + std::to_string(::getpid()));
    fs::remove_all(s_dir);
    fs::create_directories(s_dir / "models");
    for (std::size_t i = 0; i < k_shapes.size(); ++i) {
      const FishModel m = test::buildSyntheticFish(k_shapes[i]);
      io::saveModel(m, s_dir / "models" / (std::string(1, char('a' + i)) + ".glb"));
      s_canonical.push_back(toCanonical(m));
    }
    // Target: the blend k_truth placed in a box of a 341x213 frame.
    std::vector<const CanonicalModel*> ptrs;
    for (const CanonicalModel& c : s_canonical) ptrs.push_back(&c);
    std::vector<glm::dvec2> outline, raster;
    blendBodyOutline(makeBodyBlendBasis(ptrs), k_truth, true, outline);
    placeInBox(outline, RasterBox{30, 40, 310, 170}, true, raster);
    s_target = rasterizePolygon(raster, 341, 213);
    writeMask(s_dir / "target.png", s_target);
    writeMask(s_dir / "empty.png", Mask(341, 213));
    writeMask(s_dir / "full.png", Mask(341, 213, 255));
    // Another version: the fishmodel extras' version field changed in place (same length, so the GLB stays whole).
    std::string bytes = slurp(s_dir / "models" / "a.glb");
    const std::size_t fm = bytes.find("\"fishmodel\"");
    ASSERT_NE(fm, std::string::npos);
    std::size_t at = bytes.find("\"version\"", fm);
    ASSERT_NE(at, std::string::npos);
    at = bytes.find_first_of("0123456789", at);
    ASSERT_EQ(bytes[at], '1');
    bytes[at] = '7';
    writeBytes(s_dir / "v7.glb", bytes);
  }
  static void TearDownTestSuite() { fs::remove_all(s_dir); }

  static void writeMask(const fs::path& p, const Mask& m) {
    const std::vector<std::uint8_t> png = seg::encodePng(m);
    writeBytes(p, std::string(png.begin(), png.end()));
  }

  // Runs fishmodel with `args` (already shell-quoted) with no display; stdout and stderr captured.
  static Result run(const std::string& args) {
    const fs::path o = s_dir / "stdout.txt", e = s_dir / "stderr.txt";
    const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + quote(std::string(FISHMODEL_EXE)) + " " + args +
                            " >" + quote(o) + " 2>" + quote(e) + " </dev/null";
    const int st = std::system(cmd.c_str());
    Result r;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    r.out = slurp(o);
    r.err = slurp(e);
    return r;
  }

  // A database folder holding the given models of a, b, c.
  static fs::path makeDb(const std::string& name, const std::vector<std::string>& models) {
    const fs::path db = s_dir / name;
    fs::remove_all(db);
    fs::create_directories(db);
    for (const std::string& m : models) {
      const Result r = run("db add " + quote(s_dir / "models" / (m + ".glb")) + " --db " + quote(db));
      EXPECT_EQ(r.status, 0) << r.err;
    }
    return db;
  }

  static inline fs::path s_dir;
  static inline std::vector<CanonicalModel> s_canonical;
  static inline Mask s_target;
};

TEST_F(FitCliTest, DbAddListRoundTrip) {
  const fs::path db = s_dir / "db_roundtrip";
  Result r = run("db add " + quote(s_dir / "models" / "a.glb") + " --db " + quote(db));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.json()["name"], "a");
  r = run("db add " + quote(s_dir / "models" / "b.glb") + " --name second --db " + quote(db));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.json()["name"], "second");
  EXPECT_EQ(r.json()["models"], 2);
  r = run("db list --db " + quote(db));
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = r.json();
  ASSERT_TRUE(j["models"].is_array());
  ASSERT_EQ(j["models"].size(), 2u);
  EXPECT_EQ(j["models"][0]["name"], "a");
  EXPECT_EQ(j["models"][1]["name"], "second");
  EXPECT_EQ(j["models"][0]["broken"], false);
  EXPECT_TRUE(fs::exists(db / "second.glb"));

  // An explicit name that is taken, a file that is no model, another model version: refused, nothing added.
  r = run("db add " + quote(s_dir / "models" / "c.glb") + " --name second --db " + quote(db));
  EXPECT_EQ(r.status, 64) << r.err;
  writeBytes(s_dir / "garbage.glb", "not a glb at all");
  r = run("db add " + quote(s_dir / "garbage.glb") + " --db " + quote(db));
  EXPECT_EQ(r.status, 65) << r.err;
  r = run("db add " + quote(s_dir / "v7.glb") + " --db " + quote(db));
  EXPECT_EQ(r.status, 65) << r.err;
  EXPECT_NE(r.err.find("version"), std::string::npos) << r.err;
  r = run("db list --db " + quote(db));
  EXPECT_EQ(r.json()["models"].size(), 2u);
  // list of a missing folder, bad subcommands.
  EXPECT_EQ(run("db list --db " + quote(s_dir / "nowhere")).status, 66);
  EXPECT_EQ(run("db frobnicate --db " + quote(db)).status, 64);
  EXPECT_EQ(run("db add --db " + quote(db)).status, 64);
  EXPECT_EQ(run("db add " + quote(s_dir / "models" / "c.glb") + " --name ../x --db " + quote(db)).status, 64);
}

TEST_F(FitCliTest, RecoversKnownBlendAndRendersIt) {
  const fs::path db = makeDb("db3", {"a", "b", "c"});
  const fs::path out = s_dir / "fit.glb";
  const Result r = run("fit --db " + quote(db) + " --target " + quote(s_dir / "target.png") + " -o " + quote(out));
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = r.json();
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j["method"], "simplex");
  for (const char* key : {"weights", "iterations", "evaluations", "error", "iou", "seconds"})
    EXPECT_TRUE(j.contains(key)) << key;
  const std::vector<double> w = {j["weights"]["a"], j["weights"]["b"], j["weights"]["c"]};
  double l1 = 0.0;
  for (std::size_t i = 0; i < 3; ++i) l1 += std::abs(w[i] - k_truth[i]);
  EXPECT_LE(l1, 0.05) << r.out;
  EXPECT_GE(j["iou"].get<double>(), 0.99) << r.out;
  ASSERT_TRUE(j["error"].is_array());
  EXPECT_EQ(j["error"].size(), std::size_t(j["iterations"].get<int>()) + 1);
  EXPECT_LE(j["error"].back().get<double>(), j["error"].front().get<double>());
  std::fprintf(stderr, "fit: %s\n", r.out.c_str());
  EXPECT_TRUE(j["head_right"].get<bool>());
  ASSERT_TRUE(j["facing"].contains("left") && j["facing"].contains("right")) << r.out;  // --head auto
  EXPECT_LT(j["facing"]["right"].get<double>(), j["facing"]["left"].get<double>());

  // The saved model's body silhouette at the target's size against the fitted silhouette (geom's CPU rasterizer of
  // the fitted outline placed by the reported placement) and against the target (the reported IoU).
  ASSERT_TRUE(fs::exists(out));
  const fs::path png = s_dir / "fit_silhouette.png";
  const Result rr = run("render " + quote(out) + " --silhouette --body-only -o " + quote(png));
  ASSERT_EQ(rr.status, 0) << rr.err;
  const Mask rendered = seg::loadMask(png);
  ASSERT_EQ(rendered.width, s_target.width);
  ASSERT_EQ(rendered.height, s_target.height);
  std::vector<const CanonicalModel*> ptrs;
  for (const CanonicalModel& c : s_canonical) ptrs.push_back(&c);
  std::vector<glm::dvec2> outline, raster;
  blendBodyOutline(makeBodyBlendBasis(ptrs), w, true, outline);
  BodyPlacement placement;
  placement.headRight = j["head_right"].get<bool>();
  placement.tiltDegrees = j["tilt_degrees"].get<double>();
  placement.length = j["placement"]["length"].get<double>();
  placement.heightScale = j["placement"]["height_scale"].get<double>();
  placement.tail = glm::dvec2(j["placement"]["tail"][0].get<double>(), j["placement"]["tail"][1].get<double>()) + 0.5;
  placement.apply(outline, raster);
  const Mask fitted = rasterizePolygon(raster, s_target.width, s_target.height);
  EXPECT_GE(iou(rendered, fitted), 0.995);
  EXPECT_NEAR(iou(rendered, s_target), j["iou"].get<double>(), 0.005);
  std::fprintf(stderr, "render vs fitted IoU %.4f, vs target %.4f\n", iou(rendered, fitted), iou(rendered, s_target));

  // --size: the fit at another resolution (a non-uniform scale of the frame); the saved model rendered at that size
  // gives the reported IoU against the resampled target, and at the mask's own size still fits it.
  const fs::path out2 = s_dir / "fit_small.glb";
  const Result rs = run("fit --db " + quote(db) + " --target " + quote(s_dir / "target.png") +
                        " --size 170x140 -o " + quote(out2));
  ASSERT_EQ(rs.status, 0) << rs.err;
  EXPECT_EQ(rs.json()["size"], nlohmann::json({170, 140}));
  const Result rr2 = run("render " + quote(out2) + " --silhouette --body-only --size 170x140 -o " + quote(png));
  ASSERT_EQ(rr2.status, 0) << rr2.err;
  EXPECT_GE(rs.json()["iou"].get<double>(), 0.97);
  EXPECT_NEAR(iou(seg::loadMask(png), resampleMask(s_target, 170, 140)), rs.json()["iou"].get<double>(), 0.005);
  const Result rr3 = run("render " + quote(out2) + " --silhouette --body-only -o " + quote(png));
  ASSERT_EQ(rr3.status, 0) << rr3.err;
  EXPECT_GE(iou(seg::loadMask(png), s_target), 0.96);
}

// --head, --models and --top-k: a facing forced is the only one fitted; the models left out get weight 0; with
// more models than K only K are fitted.
TEST_F(FitCliTest, FacingModelsAndTopK) {
  const fs::path db = makeDb("db3h", {"a", "b", "c"});
  const fs::path out = s_dir / "h.glb";
  const std::string base = "fit --db " + quote(db) + " --target " + quote(s_dir / "target.png") + " -o " + quote(out);
  Result r = run(base + " --head left");
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json j = r.json();
  EXPECT_FALSE(j["head_right"].get<bool>());
  EXPECT_TRUE(j["facing"].contains("left"));
  EXPECT_FALSE(j["facing"].contains("right"));
  const double wrongE = j["facing"]["left"].get<double>();
  r = run(base + " --head right");
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  EXPECT_TRUE(j["head_right"].get<bool>());
  EXPECT_FALSE(j["facing"].contains("left"));
  EXPECT_LT(j["facing"]["right"].get<double>(), wrongE);
  EXPECT_EQ(j["evaluator"], "gpu");
  const double gpuIou = j["iou"].get<double>();

  r = run(base + " --models c,a");
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  EXPECT_EQ(j["weights"]["b"].get<double>(), 0.0);
  EXPECT_EQ(j["fitted"], nlohmann::json({"a", "c"}));
  EXPECT_NEAR(j["weights"]["a"].get<double>() + j["weights"]["c"].get<double>(), 1.0, 1e-9);

  // The CPU evaluator: the same fit within the pixels the two rasterisers break ties on, no GL context needed.
  r = run(base + " --head right --evaluator cpu");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.json()["evaluator"], "cpu");
  EXPECT_NEAR(r.json()["iou"].get<double>(), gpuIou, 0.005);

  r = run(base + " --top-k 2");
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  ASSERT_EQ(j["fitted"].size(), 2u) << r.out;
  double outside = 0.0;
  for (const char* n : {"a", "b", "c"})
    if (std::find(j["fitted"].begin(), j["fitted"].end(), n) == j["fitted"].end())
      outside += j["weights"][n].get<double>();
  EXPECT_EQ(outside, 0.0);
}

// The facing from the caudal fin's mask: --caudal, or segment's caudal_mask.png beside a body_mask.png target. The
// head is the end away from it, whatever E says (a caudal mask on the snout's side makes the fit face left, which
// E alone would never choose here); only that facing is fitted. A caudal mask of another size beside the target is
// not used (both facings fitted, as without one).
TEST_F(FitCliTest, FacingFromTheCaudalMask) {
  const fs::path db = makeDb("db3f", {"a", "b", "c"});
  const fs::path out = s_dir / "f.glb";
  auto blob = [](int x0, int x1, int w = 341, int h = 213) {
    Mask m(w, h);
    for (int y = 80; y < 130; ++y)
      for (int x = x0; x < x1; ++x) m.set(x, y, true);
    return m;
  };
  writeMask(s_dir / "caudal_tail.png", blob(5, 30));     // beyond the target's tail (it faces right)
  writeMask(s_dir / "caudal_snout.png", blob(312, 336));  // beyond its snout
  const std::string base = "fit --db " + quote(db) + " -o " + quote(out);
  const std::string target = " --target " + quote(s_dir / "target.png");

  Result r = run(base + target + " --caudal " + quote(s_dir / "caudal_tail.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json j = r.json();
  EXPECT_TRUE(j["head_right"].get<bool>());
  EXPECT_EQ(j["facing_source"], "caudal");
  EXPECT_EQ(j["caudal_mask"], (s_dir / "caudal_tail.png").string());
  EXPECT_TRUE(j["facing"].contains("right"));
  EXPECT_FALSE(j["facing"].contains("left"));
  const double rightE = j["facing"]["right"].get<double>();

  r = run(base + target + " --caudal " + quote(s_dir / "caudal_snout.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  EXPECT_FALSE(j["head_right"].get<bool>());
  EXPECT_FALSE(j["facing"].contains("right"));
  EXPECT_GT(j["facing"]["left"].get<double>(), rightE);  // E would have said right

  // segment's layout: body_mask.png with caudal_mask.png beside it.
  const fs::path seg = s_dir / "segmented";
  fs::create_directories(seg);
  fs::copy_file(s_dir / "target.png", seg / "body_mask.png", fs::copy_options::overwrite_existing);
  writeMask(seg / "caudal_mask.png", blob(312, 336));
  r = run(base + " --target " + quote(seg / "body_mask.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  EXPECT_FALSE(j["head_right"].get<bool>());
  EXPECT_EQ(j["facing_source"], "caudal");
  EXPECT_EQ(j["caudal_mask"], (seg / "caudal_mask.png").string());
  // --head wins over the file beside the target.
  r = run(base + " --target " + quote(seg / "body_mask.png") + " --head right");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.json()["head_right"].get<bool>());
  EXPECT_EQ(r.json()["facing_source"], "head");
  EXPECT_FALSE(r.json().contains("caudal_mask"));
  // One of another size beside it is not used: both facings fitted, the lower E (right) kept.
  writeMask(seg / "caudal_mask.png", blob(5, 30, 340, 213));
  r = run(base + " --target " + quote(seg / "body_mask.png"));
  ASSERT_EQ(r.status, 0) << r.err;
  j = r.json();
  EXPECT_EQ(j["facing_source"], "error");
  EXPECT_TRUE(j["facing"].contains("left") && j["facing"].contains("right"));
  EXPECT_TRUE(j["head_right"].get<bool>());

  // Bad --caudal: with --head left|right 64, missing 66, another size or empty 65; nothing written.
  writeMask(s_dir / "caudal_small.png", blob(5, 30, 200, 213));
  writeMask(s_dir / "caudal_empty.png", Mask(341, 213));
  const fs::path none = s_dir / "f_none.glb";
  const std::string b2 = "fit --db " + quote(db) + " -o " + quote(none) + target;
  const std::vector<std::pair<std::string, int>> bad = {
      {b2 + " --caudal " + quote(s_dir / "caudal_tail.png") + " --head left", 64},
      {b2 + " --caudal", 64},
      {b2 + " --caudal " + quote(s_dir / "no_such.png"), 66},
      {b2 + " --caudal " + quote(s_dir / "caudal_small.png"), 65},
      {b2 + " --caudal " + quote(s_dir / "caudal_empty.png"), 65},
  };
  for (const auto& [args, code] : bad) {
    r = run(args);
    EXPECT_EQ(r.status, code) << args << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), code == 64 ? 2 : 1) << r.err;  // + the --help hint
    EXPECT_FALSE(fs::exists(none)) << args;
  }
}

// --iterations 0: the weights stay uniform, only the placement is fitted (its steps are the iterations reported).
TEST_F(FitCliTest, IterationsZeroIsTheUniformBaseline) {
  const fs::path db = makeDb("db3b", {"a", "b", "c"});
  const fs::path out = s_dir / "base.glb";
  const Result r = run("fit --db " + quote(db) + " --target " + quote(s_dir / "target.png") +
                       " --iterations 0 -o " + quote(out));
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = r.json();
  for (const char* n : {"a", "b", "c"}) EXPECT_DOUBLE_EQ(j["weights"][n].get<double>(), 1.0 / 3.0);
  EXPECT_EQ(j["error"].size(), std::size_t(j["iterations"].get<int>()) + 1);
  EXPECT_LE(j["error"].back().get<double>(), j["error"].front().get<double>());
  EXPECT_TRUE(fs::exists(out));
  // The paper's method with a few iterations does not increase E here, and the weights stay on the simplex.
  const Result p = run("fit --db " + quote(db) + " --target " + quote(s_dir / "target.png") +
                       " --method paper --iterations 5 -o " + quote(out));
  ASSERT_EQ(p.status, 0) << p.err;
  const nlohmann::json pj = p.json();
  EXPECT_EQ(pj["method"], "paper");
  EXPECT_EQ(pj["error"].size(), std::size_t(pj["iterations"].get<int>()) + 1);
  EXPECT_LE(pj["error"].back().get<double>(), j["error"].back().get<double>());
  double sum = 0.0;
  for (const char* n : {"a", "b", "c"}) {
    EXPECT_GE(pj["weights"][n].get<double>(), 0.0);
    sum += pj["weights"][n].get<double>();
  }
  EXPECT_NEAR(sum, 1.0, 1e-9);
}

TEST_F(FitCliTest, BadInputs) {
  const fs::path db = makeDb("db_bad3", {"a", "b", "c"});
  const fs::path one = makeDb("db_one", {"a"});
  const fs::path empty = makeDb("db_empty", {});
  const fs::path broken = makeDb("db_broken", {"a", "b"});
  fs::copy_file(s_dir / "v7.glb", broken / "v7.glb");  // put there behind the tool's back
  const fs::path out = s_dir / "bad.glb";
  const std::string target = " --target " + quote(s_dir / "target.png");
  writeBytes(s_dir / "w_neg.json", R"({"a": 0.5, "b": -0.25})");
  writeBytes(s_dir / "w_nan.json", R"({"a": NaN, "b": 1})");
  writeBytes(s_dir / "w_zero.json", R"({"a": 0})");
  writeBytes(s_dir / "w_a.json", R"({"a": 1})");  // all of it on a model --models leaves out
  struct Case {
    std::string args;
    int status;
  };
  const std::vector<Case> cases = {
      {"--db " + quote(empty) + target, 65},
      {"--db " + quote(one) + target, 65},
      {"--db " + quote(broken) + target, 65},
      {"--db " + quote(s_dir / "nowhere") + target, 66},
      {"--db " + quote(db) + " --target " + quote(s_dir / "empty.png"), 65},
      {"--db " + quote(db) + " --target " + quote(s_dir / "full.png"), 65},
      {"--db " + quote(db) + " --target " + quote(s_dir / "missing.png"), 66},
      {"--db " + quote(db) + target + " --weights " + quote(s_dir / "w_neg.json"), 65},
      {"--db " + quote(db) + target + " --weights " + quote(s_dir / "w_nan.json"), 65},
      {"--db " + quote(db) + target + " --weights " + quote(s_dir / "w_zero.json"), 65},
      {"--db " + quote(db) + target + " --size 0x0", 64},
      {"--db " + quote(db) + target + " --eps 0", 64},
      {"--db " + quote(db) + target + " --eps -0.001", 64},
      {"--db " + quote(db) + target + " --eps nan", 64},
      {"--db " + quote(db) + target + " --step 0", 64},
      {"--db " + quote(db) + target + " --step -1e-5", 64},
      {"--db " + quote(db) + target + " --method nope", 64},
      {"--db " + quote(db) + target + " --iterations -1", 64},
      {"--db " + quote(db), 64},
      {"--db " + quote(db) + target + " --head up", 64},
      {"--db " + quote(db) + target + " --head", 64},
      {"--db " + quote(db) + target + " --head Left", 64},
      {"--db " + quote(db) + target + " --models a,zzz", 65},
      {"--db " + quote(db) + target + " --models a", 64},
      {"--db " + quote(db) + target + " --models a,a", 64},
      {"--db " + quote(db) + target + " --models a,,b", 64},
      {"--db " + quote(db) + target + " --models ,", 64},
      {"--db " + quote(db) + target + " --models b,c --weights " + quote(s_dir / "w_a.json"), 65},
      {"--db " + quote(db) + target + " --top-k 1", 64},
      {"--db " + quote(db) + target + " --top-k 1001", 64},
      {"--db " + quote(db) + target + " --top-k twelve", 64},
      {"--db " + quote(db) + target + " --top-k -3", 64},
      {"--db " + quote(db) + target + " --evaluator opencl", 64},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    fs::remove(out);
    Result r = run("fit " + c.args + " -o " + quote(out));
    EXPECT_EQ(r.status, c.status) << r.err;
    EXPECT_FALSE(fs::exists(out));
    // One line of message (plus the --help hint for usage errors).
    const std::size_t lines = std::size_t(std::count(r.err.begin(), r.err.end(), '\n'));
    EXPECT_EQ(lines, c.status == 64 ? 2u : 1u) << r.err;
    // An existing output is left untouched.
    writeBytes(out, "previous");
    r = run("fit " + c.args + " -o " + quote(out));
    EXPECT_EQ(r.status, c.status);
    EXPECT_EQ(slurp(out), "previous");
  }
  fs::remove(out);
}

}  // namespace
