// `fishmodel build` and `fishmodel render` as outside checks use them, run as child processes: for every fish of the
// shared photo set, build -> render --silhouette must cover the truth mask (IoU >= 0.95) and the body alone the
// body mask `segment` gives; bad inputs give the right exit code and leave no output behind.
#include <gtest/gtest.h>

#include <unistd.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "geom/image.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

struct Result {
  int status = -1;
  std::string out, err;
};

using test::slurp;

using test::writeBytes;

std::string quote(const std::string& s) { return test::shellQuote(s); }
std::string quote(const fs::path& p) { return test::shellQuote(p.string()); }

// Runs fishmodel with `args` (already shell-quoted) with no display; stdout and stderr captured.
Result run(const std::string& args, const fs::path& scratch) {
  const fs::path o = scratch / "stdout.txt", e = scratch / "stderr.txt";
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + quote(std::string(FISHMODEL_EXE)) + " " + args +
                          " >" + quote(o) + " 2>" + quote(e) + " </dev/null";
  const int st = std::system(cmd.c_str());
  Result r;
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(o);
  r.err = slurp(e);
  fs::remove(o);
  fs::remove(e);
  return r;
}

const char* const k_partOrder[] = {"body", "dorsal", "adipose", "caudal", "anal", "pelvic", "pectoral"};


// --part arguments for every scribble of a fish folder, body first, then the fins in the canonical order.
std::string partArgs(const fs::path& dir, std::vector<std::string>* names = nullptr) {
  std::string args;
  for (const char* part : k_partOrder) {
    const fs::path s = dir / (std::string("scribble_") + part + ".png");
    if (!fs::exists(s)) continue;
    args += " --part " + quote(std::string(part) + "=" + s.string());
    if (names) names->push_back(part);
  }
  return args;
}

// Per process: CTest runs each discovered test in its own process, several at once (ctest -j).
fs::path scratchDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("fish_model_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

class ModelCliFish : public ::testing::TestWithParam<std::string> {};

TEST_P(ModelCliFish, BuildThenRenderSilhouetteMatchesTheMasks) {
  const std::string name = GetParam();
  const fs::path dir = fs::path(FISH_DATA_DIR) / name;
  const fs::path tmp = scratchDir(name);
  std::vector<std::string> parts;
  const std::string partList = partArgs(dir, &parts);
  ASSERT_FALSE(parts.empty());
  ASSERT_EQ(parts.front(), "body");

  const fs::path model = tmp / "model.glb";
  Result r = run("build " + quote(dir / "photo.png") + partList + " -o " + quote(model), tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["vertices"].get<long>(), 0);
  EXPECT_GT(j["triangles"].get<long>(), 0);
  EXPECT_EQ(j["parts"].get<std::vector<std::string>>(), parts);
  EXPECT_GE(j["spline_fit"]["mean"].get<double>(), 0.0);
  EXPECT_GE(j["spline_fit"]["max"].get<double>(), j["spline_fit"]["mean"].get<double>());
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
  ASSERT_TRUE(fs::exists(model));
  {
    // 0 errors and 0 warnings from the Khronos validator (infos allowed); fails, never skips, without node.
    const std::string cmd = quote(std::string(FISH_NODE_EXECUTABLE)) + " " +
                            quote(fs::path(FISH_SOURCE_DIR) / "tests" / "io" / "gltf_validate.mjs") +
                            " --no-warnings " + quote(model) + " > " + quote(tmp / "validator.txt") + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << slurp(tmp / "validator.txt");
  }

  const Mask truth = seg::loadMask(dir / "fish_mask.png");
  r = run("render " + quote(model) + " -o " + quote(tmp / "sil.png") + " --silhouette", tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  // 8-bit greyscale PNG (IHDR bit depth 8, colour type 0), 255 inside.
  const std::string silBytes = slurp(tmp / "sil.png");
  ASSERT_GT(silBytes.size(), 26u);
  EXPECT_EQ(int(silBytes[24]), 8);
  EXPECT_EQ(int(silBytes[25]), 0);
  const Mask sil = seg::loadMask(tmp / "sil.png");
  ASSERT_EQ(sil.width, truth.width);
  ASSERT_EQ(sil.height, truth.height);
  EXPECT_EQ(nlohmann::json::parse(r.out)["covered_px"].get<std::size_t>(), sil.area());
  const double fishIou = iou(sil, truth);

  // Body alone against the body mask of `segment` (the body is segmented first in both, so the masks agree).
  r = run("segment " + quote(dir / "photo.png") + " --part " + quote("body=" + (dir / "scribble_body.png").string()) +
              " -o " + quote(tmp / "seg"),
          tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const Mask bodyMask = seg::loadMask(tmp / "seg" / "body_mask.png");
  r = run("render " + quote(model) + " -o " + quote(tmp / "body.png") + " --silhouette --body-only", tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const double bodyIou = iou(seg::loadMask(tmp / "body.png"), bodyMask);

  // Every fin's root lies on the body: the largest root-to-surface distance within 0.5 % of the body length.
  const double gap = j["fin_root_gap"]["percent"].get<double>();
  std::printf("%-20s parts %zu  vertices %6ld  fit mean %.3f max %.3f px  IoU fish %.4f  body %.4f  root gap %.4f %%"
              "  eye %s\n",
              name.c_str(), parts.size(), j["vertices"].get<long>(), j["spline_fit"]["mean"].get<double>(),
              j["spline_fit"]["max"].get<double>(), fishIou, bodyIou, gap, j["eye"].dump().c_str());
  RecordProperty("iou_fish", std::to_string(fishIou));
  RecordProperty("iou_body", std::to_string(bodyIou));
  RecordProperty("fin_root_gap_percent", std::to_string(gap));
  // The fins are solids now: the side view must not grow past the whole-fish truth.
  EXPECT_GE(fishIou, 0.96) << name;
  EXPECT_GE(bodyIou, 0.95) << name;
  EXPECT_GE(gap, 0.0);
  EXPECT_LE(gap, 0.5) << name;
  fs::remove_all(tmp);
}

INSTANTIATE_TEST_SUITE_P(SharedPhotos, ModelCliFish, ::testing::ValuesIn(test::sharedFishNames()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// One model shared by the cases below: clownfish, body + caudal (quick to build).
class ModelCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    s_dir = scratchDir("shared");
    const fs::path fishDir = fs::path(FISH_DATA_DIR) / "clownfish";
    s_build = run("build " + quote(fishDir / "photo.png") + " --part " +
                      quote("body=" + (fishDir / "scribble_body.png").string()) + " --part " +
                      quote("caudal=" + (fishDir / "scribble_caudal.png").string()) + " -o " + quote(s_dir / "m.glb"),
                  s_dir);
  }
  static void TearDownTestSuite() { fs::remove_all(s_dir); }

  void SetUp() override {
    ASSERT_EQ(s_build.status, 0) << s_build.err;
    tmp = s_dir / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::create_directories(tmp);
  }

  static fs::path model() { return s_dir / "m.glb"; }
  static std::string photoAndBody() {
    const fs::path fishDir = fs::path(FISH_DATA_DIR) / "clownfish";
    return quote(fishDir / "photo.png") + " --part " + quote("body=" + (fishDir / "scribble_body.png").string());
  }

  // A refused command: exit status, a one-line message naming the problem, nothing on stdout, no output file.
  void expectRefused(const std::string& args, int status, const std::string& needle, const fs::path& out) {
    const Result r = run(args, tmp);
    EXPECT_EQ(r.status, status) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(r.err.rfind("fishmodel: ", 0), 0u) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(out)) << "output left behind: " << out;
    // No temporary files either.
    for (const auto& e : fs::directory_iterator(tmp))
      EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }

  fs::path tmp;
  static inline fs::path s_dir;
  static inline Result s_build;
};

TEST_F(ModelCli, Help) {
  Result r = run("--help", tmp);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("build"), std::string::npos);
  EXPECT_NE(r.out.find("render"), std::string::npos);
  r = run("build --help", tmp);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--sections K"), std::string::npos);
  EXPECT_NE(r.out.find("--section-points M"), std::string::npos);
  EXPECT_NE(r.out.find("--spline-points N"), std::string::npos);
  r = run("render --help", tmp);
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--view side|front|top|three-quarter"), std::string::npos);
}

TEST_F(ModelCli, BuildParamsAreApplied) {
  const fs::path out = tmp / "k12.glb";
  const std::string params = " --sections 12 --section-points 6 --spline-points 20";
  const Result r = run("build " + photoAndBody() + " -o " + quote(out) + params, tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  // K = 12 sections and 2 x 3 cap rings of S = 32 samples, plus the two end vertices.
  EXPECT_EQ(j["body"]["vertices"].get<long>(), (12 + 6) * 32 + 2);
  EXPECT_EQ(j["vertices"].get<long>(), j["body"]["vertices"].get<long>()) << "no fins, no eye on the clownfish";
  EXPECT_TRUE(j["eye"].is_null());
  EXPECT_EQ(j["fin_root_gap"]["px"].get<double>(), 0.0);
}

// --depth-profile, --fin-thickness, --no-eyes and --length reach the model file; the eye found on the dolphinfish photo (a
// dark disc near the snout) becomes two eye meshes unless --no-eyes.
TEST_F(ModelCli, LookOptionsAreApplied) {
  const fs::path fishDir = fs::path(FISH_DATA_DIR) / "dolphinfish";
  const std::string in = quote(fishDir / "photo.png") + " --part " +
                         quote("body=" + (fishDir / "scribble_body.png").string()) + " --part " +
                         quote("caudal=" + (fishDir / "scribble_caudal.png").string());
  Result r = run("build " + in + " -o " + quote(tmp / "eyes.glb"), tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json withEyes = nlohmann::json::parse(r.out);
  ASSERT_TRUE(withEyes["eye"].is_object()) << r.out;
  EXPECT_GT(withEyes["eye"]["radius"].get<double>(), 2.0);
  const std::string eyesFile = slurp(tmp / "eyes.glb");
  EXPECT_NE(eyesFile.find("\"eye_twin\""), std::string::npos);
  r = run("build " + in + " -o " + quote(tmp / "plain.glb") + " --no-eyes --depth-profile natural --fin-thickness 3 --length 0.5",
          tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json plain = nlohmann::json::parse(r.out);
  EXPECT_TRUE(plain["eye"].is_null());
  EXPECT_LT(plain["vertices"].get<long>(), withEyes["vertices"].get<long>());
  EXPECT_LE(plain["fin_root_gap"]["percent"].get<double>(), 0.5);
  const std::string plainFile = slurp(tmp / "plain.glb");
  EXPECT_EQ(plainFile.find("\"eye_twin\""), std::string::npos);
  EXPECT_NE(plainFile.find("\"depth_profile\":\"natural\""), std::string::npos);
  EXPECT_NE(plainFile.find("\"thickness_percent\":3"), std::string::npos);
  EXPECT_NE(plainFile.find("\"eyes\":false"), std::string::npos);
  EXPECT_NE(plainFile.find("\"length_m\":0.5"), std::string::npos);
  EXPECT_EQ(eyesFile.find("\"length_m\""), std::string::npos);  // the default is not written
  // Three-quarter renders say where their camera was.
  r = run("render " + quote(tmp / "eyes.glb") + " -o " + quote(tmp / "tq.png") + " --view three-quarter --size 80x50",
          tmp);
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json cam = nlohmann::json::parse(r.out)["camera"];
  ASSERT_TRUE(cam.is_object()) << r.out;
  EXPECT_EQ(cam["eye"].size(), 3u);
  EXPECT_EQ(cam["fov_y_degrees"].get<double>(), 30.0);
  EXPECT_TRUE(cam["perspective"].get<bool>());
}

TEST_F(ModelCli, RenderViewsAndSizes) {
  struct Case {
    std::string args;
    int w, h;
  };
  const std::vector<Case> cases = {{"", 286, 234},
                                   {"--size 143x468", 143, 468},
                                   {"--view front --size 120x100", 120, 100},
                                   {"--view top", 286, 234},
                                   {"--view three-quarter --size 200x150", 200, 150},
                                   {"--view three-quarter --silhouette --size 64x48", 64, 48}};
  for (const Case& c : cases) {
    const fs::path out = tmp / "r.png";
    const Result r = run("render " + quote(model()) + " -o " + quote(out) + " " + c.args, tmp);
    ASSERT_EQ(r.status, 0) << c.args << ": " << r.err;
    const Image img = seg::decodePng(seg::readFileBytes(out), "r");
    EXPECT_EQ(img.width, c.w) << c.args;
    EXPECT_EQ(img.height, c.h) << c.args;
    const nlohmann::json j = nlohmann::json::parse(r.out);
    EXPECT_GT(j["covered_px"].get<long>(), c.w * c.h / 20) << c.args << ": the model is in view";
    EXPECT_LT(j["covered_px"].get<long>(), c.w * c.h) << c.args;
    fs::remove(out);
  }
  // Side view at 2x covers about 4x the pixels of the 1x silhouette.
  Result a = run("render " + quote(model()) + " -o " + quote(tmp / "a.png") + " --silhouette", tmp);
  Result b = run("render " + quote(model()) + " -o " + quote(tmp / "b.png") + " --silhouette --size 572x468", tmp);
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  const double ratio = nlohmann::json::parse(b.out)["covered_px"].get<double>() /
                       nlohmann::json::parse(a.out)["covered_px"].get<double>();
  EXPECT_NEAR(ratio, 4.0, 0.1);
}

TEST_F(ModelCli, BadBuildInputs) {
  const fs::path out = tmp / "out.glb";
  const std::string base = "build " + photoAndBody() + " -o " + quote(out);
  expectRefused(base + " --sections 0", 64, "sections", out);
  expectRefused(base + " --sections 100000", 64, "sections", out);
  expectRefused(base + " --section-points 100000", 64, "section", out);
  expectRefused(base + " --section-points 0", 64, "section", out);
  expectRefused(base + " --spline-points 2", 64, "spline", out);
  expectRefused(base + " --sections x", 64, "--sections", out);
  expectRefused(base + " --sections -4", 64, "--sections", out);
  expectRefused(base + " --sections", 64, "needs a value", out);
  expectRefused(base + " --bogus", 64, "unknown option", out);
  expectRefused(base + " --depth-profile flat", 64, "--depth-profile must be paper or natural", out);
  expectRefused(base + " --fin-thickness 0", 64, "--fin-thickness", out);
  expectRefused(base + " --fin-thickness 11", 64, "--fin-thickness", out);
  expectRefused(base + " --fin-thickness nan", 64, "--fin-thickness", out);
  expectRefused(base + " --fin-thickness", 64, "needs a value", out);
  expectRefused(base + " --length 0", 64, "--length must be a number 0.001..100", out);
  expectRefused(base + " --length 101", 64, "--length must be a number 0.001..100", out);
  expectRefused(base + " --length 0.3m", 64, "--length must be a number 0.001..100", out);
  expectRefused(base + " --length inf", 64, "--length must be a number 0.001..100", out);
  expectRefused(base + " --length", 64, "needs a value", out);
  expectRefused("build " + photoAndBody(), 64, "-o", out);
  expectRefused("build -o " + quote(out), 64, "missing PHOTO", out);
  expectRefused("build " + quote(fs::path(FISH_DATA_DIR) / "clownfish" / "photo.png") + " -o " + quote(out), 64,
                "--part", out);
  expectRefused("build " + quote(tmp / "missing.png") + " --part " +
                    quote("body=" + (fs::path(FISH_DATA_DIR) / "clownfish" / "scribble_body.png").string()) + " -o " +
                    quote(out),
                66, "no such file", out);
  expectRefused("build " + photoAndBody() + " -o " + quote(tmp / "no" / "such" / "dir.glb"), 73, "does not exist",
                tmp / "no");
  // A fin without a body.
  const fs::path fishDir = fs::path(FISH_DATA_DIR) / "clownfish";
  expectRefused("build " + quote(fishDir / "photo.png") + " --part " +
                    quote("caudal=" + (fishDir / "scribble_caudal.png").string()) + " -o " + quote(out),
                65, "body", out);

  // An existing model is untouched when a build fails.
  writeBytes(out, "keep me");
  const Result r = run(base + " --sections 0", tmp);
  EXPECT_EQ(r.status, 64);
  const Result r2 = run("build " + quote(fishDir / "photo.png") + " --part " +
                            quote("caudal=" + (fishDir / "scribble_caudal.png").string()) + " -o " + quote(out),
                        tmp);
  EXPECT_EQ(r2.status, 65) << r2.err;
  EXPECT_EQ(slurp(out), "keep me");
}

TEST_F(ModelCli, BadRenderInputs) {
  const fs::path out = tmp / "out.png";
  const std::string m = quote(model());
  expectRefused("render " + quote(tmp / "missing.glb") + " -o " + quote(out), 66, "missing.glb", out);
  const std::string bytes = slurp(model());
  writeBytes(tmp / "cut.glb", bytes.substr(0, bytes.size() / 2));
  expectRefused("render " + quote(tmp / "cut.glb") + " -o " + quote(out), 65, "cut.glb", out);
  writeBytes(tmp / "text.glb", "not a model");
  expectRefused("render " + quote(tmp / "text.glb") + " -o " + quote(out), 65, "text.glb", out);
  expectRefused("render " + quote(tmp) + " -o " + quote(out), 66, "", out);
  fs::remove(tmp / "cut.glb");
  fs::remove(tmp / "text.glb");
  for (const char* size : {"0x0", "0x10", "10x0", "12", "x", "10x", "-1x5", "10x10x", "20000x10", "axb", "16000x16000"})
    expectRefused("render " + m + " -o " + quote(out) + " --size " + size, 64, "--size", out);
  expectRefused("render " + m + " -o " + quote(out) + " --view back", 64, "unknown view 'back'", out);
  expectRefused("render " + m + " -o " + quote(out) + " --view", 64, "needs a value", out);
  expectRefused("render " + m + " -o " + quote(out) + " --frobnicate", 64, "unknown option", out);
  expectRefused("render " + m, 64, "-o", out);
  expectRefused("render -o " + quote(out), 64, "missing MODEL", out);
  expectRefused("render " + m + " -o " + quote(tmp / "nope" / "x.png"), 73, "does not exist", tmp / "nope");
  // An existing output is untouched when a render fails.
  writeBytes(out, "keep me");
  EXPECT_EQ(run("render " + quote(tmp / "missing.glb") + " -o " + quote(out), tmp).status, 66);
  EXPECT_EQ(run("render " + m + " -o " + quote(out) + " --view sideways", tmp).status, 64);
  EXPECT_EQ(slurp(out), "keep me");
}

}  // namespace
