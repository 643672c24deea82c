// `fishmodel blend` run as a child process (app_test_util.h): the blend it writes is the editor's blend (the same
// fish::blend + fish::fromCanonical, compared field by field after loading), a one-hot blend draws the database
// model's own body silhouette, --morph writes a file the Khronos validator accepts with one morph target per chosen
// model and the weights as defaults, and every bad input exits 64/65/66/73 with one line and writes nothing.
//
// Models: three synthetic fish with fins (tests/geom/blend_test_util.h: analytic masks built by fish::buildModel,
// no GrabCut; one faces left), added with `fishmodel db add`.
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "geom/blend.h"
#include "geom/blend_test_util.h"
#include "geom/body_surface.h"
#include "geom/image.h"
#include "geom/model_builder.h"
#include "io/model_file.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

const std::vector<std::string> k_names = {"a", "b", "c"};

class BlendCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_dir = test::freshScratch("blend_cli");
    fs::create_directories(s_dir / "models");
    const std::vector<FishModel> models = {
        test::synthModel({}),
        test::synthModel({.exponent = 3.0, .egg = 0.4, .belly = 1.3, .dorsal = false, .pectoral = true, .red = 40}),
        test::synthModel({.exponent = 2.5, .egg = -0.3, .pectoral = true, .headRight = false, .red = 120})};
    for (std::size_t i = 0; i < models.size(); ++i) {
      io::saveModel(models[i], s_dir / "models" / (k_names[i] + ".glb"));
      const test::ChildResult r = run({"db", "add", (s_dir / "models" / (k_names[i] + ".glb")).string(), "--db",
                                       (s_dir / "db").string()});
      ASSERT_EQ(r.status, 0) << r.err;
    }
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(s_dir, ec);
  }

  static test::ChildResult run(const std::vector<std::string>& args) { return test::runFishmodel(args, s_dir); }
  static fs::path writeWeights(const std::string& name, const std::string& text) {
    const fs::path p = s_dir / name;
    test::writeBytes(p, text);
    return p;
  }
  static std::vector<std::string> blendArgs(const fs::path& weights, const fs::path& out) {
    return {"blend", "--db", (s_dir / "db").string(), "--weights", weights.string(), "-o", out.string()};
  }
  // The blend as the editor makes it, from the database's files.
  static FishModel expectedBlend(const std::vector<std::string>& names, const std::vector<double>& w) {
    std::vector<CanonicalModel> c;
    for (const std::string& n : names) c.push_back(toCanonical(io::loadModel(s_dir / "db" / (n + ".glb"))));
    std::vector<const CanonicalModel*> ptrs;
    for (const CanonicalModel& m : c) ptrs.push_back(&m);
    return fromCanonical(blend(ptrs, w, /*normalise=*/true));
  }
  static Mask renderBodySilhouette(const fs::path& model, const std::string& png) {
    const test::ChildResult r =
        run({"render", model.string(), "-o", (s_dir / png).string(), "--silhouette", "--body-only"});
    EXPECT_EQ(r.status, 0) << r.err;
    return seg::loadMask(s_dir / png);
  }

  static fs::path s_dir;
};
fs::path BlendCliTest::s_dir;

TEST_F(BlendCliTest, HelpDescribesTheCommand) {
  test::ChildResult r = run({"blend", "--help"});
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("usage: fishmodel blend --db DIR --weights W.json -o OUT.glb [--morph]"), std::string::npos);
  EXPECT_NE(r.out.find("largest weight"), std::string::npos);  // the frame rule is documented
  r = run({"--help"});
  EXPECT_NE(r.out.find("  blend ..."), std::string::npos);
}

TEST_F(BlendCliTest, WritesTheEditorsBlend) {
  const fs::path out = s_dir / "blend.glb";
  const test::ChildResult r = run(blendArgs(writeWeights("w.json", R"({"a": 5, "b": 3, "c": 2})"), out));
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["models"].get<std::vector<std::string>>(), k_names);
  EXPECT_DOUBLE_EQ(j["weights"]["a"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j["weights"]["b"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(j["weights"]["c"].get<double>(), 0.2);
  EXPECT_FALSE(j["morph"].get<bool>());
  EXPECT_EQ(j["frame"]["model"], "a");  // the largest weight's frame
  EXPECT_GE(j["seconds"].get<double>(), 0.0);

  const FishModel expected = expectedBlend(k_names, {0.5, 0.3, 0.2});
  const FishModel got = io::loadModel(out);
  EXPECT_TRUE(got == expected) << "the saved blend is not fromCanonical(blend(...)) of the database models";
  // Which part differs, when one does.
  EXPECT_TRUE(got.params == expected.params);
  EXPECT_TRUE(got.bodyOutline == expected.bodyOutline);
  EXPECT_TRUE(got.axis == expected.axis);
  EXPECT_TRUE(got.sections == expected.sections);
  EXPECT_TRUE(got.fins == expected.fins);
  EXPECT_TRUE(got.bodyTexture == expected.bodyTexture);
  EXPECT_TRUE(got.eye == expected.eye);
  EXPECT_EQ(j["frame"]["photo"], nlohmann::json({expected.photoWidth, expected.photoHeight}));
  EXPECT_EQ(j["frame"]["head_right"].get<bool>(), expected.axis.headRight);
  EXPECT_DOUBLE_EQ(j["frame"]["length"].get<double>(), expected.axis.length());
  std::vector<std::string> fins;
  std::size_t vertices = bodyMesh(expected).positions.size(), triangles = bodyMesh(expected).triangleCount();
  for (const FinModel& f : expected.fins) fins.push_back(std::string(partName(f.kind)));
  for (const FinMesh& f : finMeshes(expected)) {
    vertices += f.mesh.positions.size();
    triangles += f.mesh.triangleCount();
  }
  EXPECT_EQ(j["fins"].get<std::vector<std::string>>(), fins);
  EXPECT_EQ(j["vertices"].get<std::size_t>(), vertices);
  EXPECT_EQ(j["triangles"].get<std::size_t>(), triangles);
}

TEST_F(BlendCliTest, OneHotBlendDrawsTheModelsOwnBodySilhouette) {
  for (const std::string& name : {std::string("b"), std::string("c")}) {  // c faces left
    SCOPED_TRACE(name);
    const fs::path out = s_dir / ("one_" + name + ".glb");
    test::ChildResult r = run(blendArgs(writeWeights("one.json", "{\"" + name + "\": 1}"), out));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["frame"]["model"], name);
    const Mask blended = renderBodySilhouette(out, "one_blend.png");
    const Mask own = renderBodySilhouette(s_dir / "db" / (name + ".glb"), "one_own.png");
    ASSERT_EQ(blended.width, own.width);
    ASSERT_EQ(blended.height, own.height);
    // The blend is the model resampled to the canonical layout (40 sections, 64 outline points): the same body to
    // within a pixel along its outline.
    const double overlap = iou(blended, own);
    std::printf("%s: one-hot blend vs database model, body silhouette IoU %.4f (%zu vs %zu px)\n", name.c_str(),
                overlap, blended.area(), own.area());
    EXPECT_GE(overlap, 0.98);
    // Listing other models at weight 0 changes nothing: the same file, byte for byte.
    const fs::path listed = s_dir / ("listed_" + name + ".glb");
    r = run(blendArgs(writeWeights("listed.json", "{\"a\": 0, \"" + name + "\": 1}"), listed));
    ASSERT_EQ(r.status, 0) << r.err;
    EXPECT_EQ(test::slurp(listed), test::slurp(out));
  }
}

// The JSON chunk of a .glb (12-byte header, then chunk 0: length, type "JSON", bytes).
nlohmann::json glbJson(const std::string& bytes) {
  if (bytes.size() < 20 || bytes.compare(0, 4, "glTF") != 0 || bytes.compare(16, 4, "JSON") != 0) return {};
  std::uint32_t len = 0;
  std::memcpy(&len, bytes.data() + 12, 4);
  if (20 + std::size_t(len) > bytes.size()) return {};
  return nlohmann::json::parse(bytes.substr(20, len), nullptr, false);
}

TEST_F(BlendCliTest, MorphWritesEveryChosenModelAsATargetTheValidatorAccepts) {
  const fs::path out = s_dir / "morph.glb";
  test::ChildResult r = run(blendArgs(writeWeights("m.json", R"({"a": 1, "b": 3, "c": 0})"), out));
  ASSERT_EQ(r.status, 0) << r.err;
  std::vector<std::string> args = blendArgs(s_dir / "m.json", out);
  args.push_back("--morph");
  r = run(args);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["morph"].get<bool>());
  EXPECT_EQ(j["models"].get<std::vector<std::string>>(), k_names);  // c is chosen at weight 0
  EXPECT_TRUE(j["fins"].empty());
  // The canonical loft: its 40 section rings plus kBodyCapRings at each end, two apexes.
  EXPECT_EQ(j["vertices"].get<int>(), (kCanonSections + 2 * kBodyCapRings) * kCanonSectionSamples + 2);
  EXPECT_EQ(j["triangles"].get<int>(), 2 * (kCanonSections + 2 * kBodyCapRings) * kCanonSectionSamples);
  {
    // 0 errors from the Khronos validator (warnings and infos allowed); fails, never skips, without node.
    const std::string cmd = test::shellQuote(FISH_NODE_EXECUTABLE) + " " +
                            test::shellQuote((fs::path(FISH_SOURCE_DIR) / "tests" / "io" / "gltf_validate.mjs").string()) +
                            " " + test::shellQuote(out.string()) + " > " +
                            test::shellQuote((s_dir / "validator.txt").string()) + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << test::slurp(s_dir / "validator.txt");
  }
  const nlohmann::json g = glbJson(test::slurp(out));
  ASSERT_TRUE(g.is_object());
  ASSERT_EQ(g["meshes"].size(), 1u);
  const nlohmann::json& mesh = g["meshes"][0];
  ASSERT_EQ(mesh["primitives"].size(), 1u);
  EXPECT_EQ(mesh["primitives"][0]["targets"].size(), 3u);
  EXPECT_EQ(mesh["extras"]["targetNames"].get<std::vector<std::string>>(), k_names);
  const std::vector<double> w = mesh["weights"].get<std::vector<double>>();
  ASSERT_EQ(w.size(), 3u);
  EXPECT_DOUBLE_EQ(w[0], 0.25);
  EXPECT_DOUBLE_EQ(w[1], 0.75);
  EXPECT_DOUBLE_EQ(w[2], 0.0);
}

struct BadCase {
  std::string name;
  std::vector<std::string> args;  // "@W" = the case's weights file, "@O" = its output, "@DB" = the database
  std::string weights;            // the weights file's content ("" = no file)
  int status;
  std::string needle;
};

TEST_F(BlendCliTest, BadInputExitsWithOneLineAndWritesNothing) {
  const std::vector<std::string> std = {"blend", "--db", "@DB", "--weights", "@W", "-o", "@O"};
  auto with = [&](std::vector<std::string> a, const std::string& extra) {
    a.push_back(extra);
    return a;
  };
  const std::vector<BadCase> cases = {
      {"NegativeWeight", std, R"({"a": 1, "b": -0.5})", 65, "weight of 'b' must be a finite number >= 0"},
      {"HugeWeightOutOfRange", std, R"({"a": 1e999})", 65, "not valid JSON"},  // nlohmann: out of range
      {"NaNIsNotJson", std, R"({"a": NaN})", 65, "not valid JSON"},
      {"StringWeight", std, R"({"a": "1"})", 65, "weight of 'a' must be a finite number >= 0"},
      {"UnknownName", std, R"({"a": 1, "zebra": 1})", 65, "no model 'zebra' in the database"},
      {"AllZero", std, R"({"a": 0, "b": 0})", 65, "the weights are all 0"},
      {"EmptyObject", std, "{}", 65, "no weights"},
      {"BrokenJson", std, R"({"a": 1,)", 65, "not valid JSON"},
      {"NotAnObject", std, "[1, 2]", 65, "must be a JSON object"},
      {"MissingWeightsFile", std, "", 66, "w.json"},
      {"MissingDatabase", {"blend", "--db", "@DB/nowhere", "--weights", "@W", "-o", "@O"}, R"({"a": 1})", 66, ""},
      {"OutputIsAFolder", {"blend", "--db", "@DB", "--weights", "@W", "-o", "@DB"}, R"({"a": 1})", 73,
       "is a folder"},
      {"OutputIsADevice", {"blend", "--db", "@DB", "--weights", "@W", "-o", "/dev/null"}, R"({"a": 1})", 73,
       "not a regular file"},
      {"OutputFolderMissing", {"blend", "--db", "@DB", "--weights", "@W", "-o", "@DB/no/such/out.glb"},
       R"({"a": 1})", 73, "does not exist"},
      {"MissingOutput", {"blend", "--db", "@DB", "--weights", "@W"}, R"({"a": 1})", 64, "missing -o"},
      {"MissingWeights", {"blend", "--db", "@DB", "-o", "@O"}, "", 64, "missing --weights"},
      {"UnknownOption", with(std, "--frobnicate"), R"({"a": 1})", 64, "unknown option '--frobnicate'"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path dir = s_dir / ("bad_" + c.name);
    fs::create_directories(dir);
    const fs::path weights = dir / "w.json", out = dir / "out.glb";
    if (!c.weights.empty()) test::writeBytes(weights, c.weights);
    test::writeBytes(out, "an older file that must stay as it is");
    std::vector<std::string> args;
    for (std::string a : c.args) {
      for (const auto& [key, value] : {std::pair<std::string, std::string>{"@W", weights.string()},
                                       {"@O", out.string()}, {"@DB", (s_dir / "db").string()}})
        if (a.starts_with(key)) a = value + a.substr(key.size());
      args.push_back(a);
    }
    const test::FolderSnapshot before = test::snapshotFolder(dir), dbBefore = test::snapshotFolder(s_dir / "db");
    const test::ChildResult r = run(args);
    EXPECT_EQ(r.status, c.status) << r.err;
    EXPECT_EQ(r.signal, 0);
    EXPECT_TRUE(r.out.empty()) << r.out;
    const std::string firstLine = r.err.substr(0, r.err.find('\n'));
    EXPECT_TRUE(firstLine.starts_with("fishmodel: ")) << r.err;
    EXPECT_NE(firstLine.find(c.needle), std::string::npos) << r.err;
    // One line, plus the usage hint for usage errors.
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), c.status == 64 ? 2 : 1) << r.err;
    test::expectSameFolder(before, test::snapshotFolder(dir));
    test::expectSameFolder(dbBefore, test::snapshotFolder(s_dir / "db"), {"index.json"});
  }
}

}  // namespace
