// `fishmodel` as outside checks use it: the segment contract on the shared photos and every bad input of the issue,
// each with its message, exit code and no output left behind.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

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

std::string quote(const std::string& s) { return test::shellQuote(s); }

class Cli : public ::testing::Test {
 protected:
  fs::path tmp;
  void SetUp() override {
    tmp = fs::temp_directory_path() /
          ("fish_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(tmp);
    fs::create_directories(tmp);
  }
  void TearDown() override { fs::remove_all(tmp); }

  // Runs fishmodel with `args` (already shell-quoted where needed) with no display.
  Result run(const std::string& args) {
    const fs::path o = tmp / "stdout.txt", e = tmp / "stderr.txt";
    const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + quote(FISHMODEL_EXE) + " " + args + " >" +
                            quote(o.string()) + " 2>" + quote(e.string()) + " </dev/null";
    const int st = std::system(cmd.c_str());
    Result r;
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    r.out = slurp(o);
    r.err = slurp(e);
    fs::remove(o);
    fs::remove(e);
    return r;
  }

  static std::string fish(const std::string& name, const std::string& file) {
    return quote((fs::path(FISH_DATA_DIR) / name / file).string());
  }
  static std::string partArg(const std::string& fishName, const std::string& part) {
    return "--part " + quote(part + "=" + (fs::path(FISH_DATA_DIR) / fishName / ("scribble_" + part + ".png")).string());
  }

  static void writeBytes(const fs::path& p, const std::string& bytes) { test::writeBytes(p, bytes); }

  // A bad input: expected status, a message naming the problem on one line, and no output folder created.
  void expectRefused(const std::string& args, int status, const std::string& needle, const fs::path& out) {
    const Result r = run(args);
    EXPECT_EQ(r.status, status) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << "stderr: " << r.err;
    EXPECT_EQ(r.err.rfind("fishmodel: ", 0), 0u) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(out)) << "partial output left behind";
  }
};

TEST_F(Cli, HelpAndVersion) {
  Result r = run("--help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("segment"), std::string::npos);
  r = run("--version");
  EXPECT_EQ(r.status, 0);
  EXPECT_EQ(r.out.rfind("fishmodel ", 0), 0u);
  r = run("segment --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--part NAME=SCRIBBLE.png"), std::string::npos);
  r = run("edit --help");
  EXPECT_EQ(r.status, 0);
}

TEST_F(Cli, UsageErrorsExit64) {
  const fs::path out = tmp / "out";
  const std::string photo = fish("clownfish", "photo.png");
  expectRefused("frobnicate", 64, "unknown command", out);
  expectRefused("segment", 64, "missing PHOTO", out);
  expectRefused("segment " + photo + " -o " + quote(out.string()), 64, "--part", out);
  expectRefused("segment " + photo + " " + partArg("clownfish", "body"), 64, "-o", out);
  expectRefused("segment " + photo + " --part tail=x.png -o " + quote(out.string()), 64, "unknown part 'tail'", out);
  expectRefused("segment " + photo + " " + partArg("clownfish", "body") + " " + partArg("clownfish", "body") + " -o " +
                    quote(out.string()),
                64, "given twice", out);
  expectRefused("segment " + photo + " --part body -o " + quote(out.string()), 64, "NAME=SCRIBBLE", out);
  for (const char* it : {"0", "101", "abc", "-3"})
    expectRefused("segment " + photo + " " + partArg("clownfish", "body") + " --iterations " + it + " -o " +
                      quote(out.string()),
                  64, "--iterations", out);
  expectRefused("segment " + photo + " " + partArg("clownfish", "body") + " --bogus -o " + quote(out.string()), 64,
                "unknown option", out);
  expectRefused("edit", 64, "edit takes one", out);
}

TEST_F(Cli, SegmentWritesTheContractOutputs) {
  const fs::path out = tmp / "nested" / "out";
  const Result r = run("segment " + fish("clownfish", "photo.png") + " " + partArg("clownfish", "body") + " " +
                       partArg("clownfish", "caudal") + " " + partArg("clownfish", "dorsal") + " -o " +
                       quote(out.string()) + " --iterations 4");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["parts"].size(), 3u);
  const char* order[] = {"body", "caudal", "dorsal"};
  const Mask truth = seg::loadMask(fs::path(FISH_DATA_DIR) / "clownfish" / "fish_mask.png");
  const nlohmann::json contours = nlohmann::json::parse(slurp(out / "contours.json"));
  for (int i = 0; i < 3; ++i) {
    const nlohmann::json& p = j["parts"][i];
    EXPECT_EQ(p["name"], order[i]);
    const Mask m = seg::loadMask(out / (std::string(order[i]) + "_mask.png"));
    EXPECT_EQ(m.width, truth.width);
    EXPECT_EQ(p["area_px"].get<std::size_t>(), m.area());
    EXPECT_GT(p["seconds"].get<double>(), 0.0);
    const auto& pts = contours["parts"][order[i]];
    EXPECT_EQ(p["contour_points"].get<std::size_t>(), pts.size());
    for (const auto& pt : pts) EXPECT_TRUE(m.at(pt[0].get<int>(), pt[1].get<int>()));
    const Image tex = seg::decodePng(seg::readFileBytes(out / (std::string(order[i]) + "_texture.png")), "t");
    ASSERT_EQ(tex.channels, 4);
    std::size_t opaque = 0;
    for (int k = 0; k < tex.width * tex.height; ++k) opaque += tex.pixels[4 * k + 3] == 255;
    EXPECT_EQ(opaque, m.area());
  }
  EXPECT_GT(j["seconds"].get<double>(), 0.0);
}

TEST_F(Cli, BadPhotosAreRefused) {
  const fs::path out = tmp / "out";
  const std::string body = partArg("clownfish", "body");
  auto seg = [&](const fs::path& photo) { return "segment " + quote(photo.string()) + " " + body + " -o " + quote(out.string()); };
  expectRefused(seg(tmp / "missing.png"), 66, "no such file", out);
  writeBytes(tmp / "empty.png", "");
  expectRefused(seg(tmp / "empty.png"), 65, "empty", out);
  writeBytes(tmp / "text.png", "this is not an image at all");
  expectRefused(seg(tmp / "text.png"), 65, "not an image", out);
  expectRefused(seg(tmp), 66, "not a regular file", out);
  // A PNG header claiming 20000 x 20000 pixels (400 MP) followed by nothing: refused from the header.
  std::string huge = std::string("\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR", 16);
  huge += std::string("\0\0\x4e\x20\0\0\x4e\x20\x08\x02\0\0\0", 13);
  writeBytes(tmp / "huge.png", huge);
  expectRefused(seg(tmp / "huge.png"), 65, "megapixel", out);
  // Truncated real photo.
  const std::string real = slurp(fs::path(FISH_DATA_DIR) / "clownfish" / "photo.png");
  writeBytes(tmp / "cut.png", real.substr(0, real.size() / 3));
  expectRefused(seg(tmp / "cut.png"), 65, "cannot decode", out);
}

TEST_F(Cli, BadScribblesAreRefused) {
  const fs::path out = tmp / "out";
  const std::string photo = fish("clownfish", "photo.png");
  // Another size: another fish's scribble.
  expectRefused("segment " + photo + " --part " + quote("body=" + (fs::path(FISH_DATA_DIR) / "coraltrout" / "scribble_body.png").string()) + " -o " + quote(out.string()),
                65, "but the photo is 286x234", out);
  // No foreground: an all-blue scribble border only.
  const LabelMap bgOnly = [] {
    LabelMap l(286, 234);
    for (int x = 0; x < 286; ++x) l.set(x, 0, Label::Background);
    return l;
  }();
  const auto png = seg::encodeScribble(bgOnly);
  writeBytes(tmp / "bg.png", std::string(png.begin(), png.end()));
  expectRefused("segment " + photo + " --part " + quote("body=" + (tmp / "bg.png").string()) + " -o " + quote(out.string()),
                65, "no foreground", out);
  // No background anywhere: red only.
  LabelMap fgOnly(286, 234);
  for (int x = 100; x < 150; ++x) fgOnly.set(x, 120, Label::Foreground);
  const auto png2 = seg::encodeScribble(fgOnly);
  writeBytes(tmp / "fg.png", std::string(png2.begin(), png2.end()));
  expectRefused("segment " + photo + " --part " + quote("body=" + (tmp / "fg.png").string()) + " -o " + quote(out.string()),
                65, "no background", out);
  // A scribble file that is missing.
  expectRefused("segment " + photo + " --part " + quote("body=" + (tmp / "nope.png").string()) + " -o " + quote(out.string()),
                66, "no such file", out);
}

TEST_F(Cli, EmptyGrabCutResultIsRefused) {
  // The body takes the whole fish; a dorsal stroke inside it then lies entirely on another part.
  const fs::path out = tmp / "out";
  LabelMap l(286, 234);
  for (int x = 120; x < 160; ++x) l.set(x, 117, Label::Foreground);
  const auto png = seg::encodeScribble(l);
  writeBytes(tmp / "inside.png", std::string(png.begin(), png.end()));
  expectRefused("segment " + fish("clownfish", "photo.png") + " " + partArg("clownfish", "body") + " --part " +
                    quote("dorsal=" + (tmp / "inside.png").string()) + " -o " + quote(out.string()),
                65, "dorsal:", out);
}

TEST_F(Cli, UnwritableOutputIsRefusedAndExistingFilesKept) {
  writeBytes(tmp / "file", "keep me");
  const std::string args = "segment " + fish("clownfish", "photo.png") + " " + partArg("clownfish", "body") + " -o ";
  expectRefused(args + quote((tmp / "file").string()), 73, "not a folder", tmp / "nonexistent");
  expectRefused(args + quote((tmp / "file" / "sub").string()), 73, "cannot create folder", tmp / "file" / "sub");
  EXPECT_EQ(slurp(tmp / "file"), "keep me");
}

TEST_F(Cli, EditWithoutDisplayOrInput) {
  Result r = run("edit " + quote((tmp / "missing.png").string()));
  EXPECT_EQ(r.status, 66) << r.err;
  r = run("edit " + fish("clownfish", "photo.png"));
  EXPECT_EQ(r.status, 69) << r.err;
  EXPECT_NE(r.err.find("no display"), std::string::npos);
}

TEST_F(Cli, NoArgumentsWithoutDisplayRunsTheSamplePipeline) {
  const std::string cmd = "cd " + quote(tmp.string()) + " && env -u DISPLAY -u WAYLAND_DISPLAY " + quote(FISHMODEL_EXE) +
                          " >out.json 2>err.txt";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(tmp / "err.txt");
  EXPECT_EQ(slurp(tmp / "err.txt"), "");  // no notice lines: the report is the JSON on stdout
  const nlohmann::json j = nlohmann::json::parse(slurp(tmp / "out.json"))["segment"];
  EXPECT_GE(j["parts"].size(), 2u);
  EXPECT_TRUE(fs::is_regular_file(tmp / "fishmodel-sample" / "fish.glb"));
  EXPECT_TRUE(fs::is_regular_file(tmp / "fishmodel-sample" / "preview.png"));
  const Mask body = seg::loadMask(tmp / "fishmodel-sample" / "body_mask.png");
  const Mask truth = seg::loadMask(fs::path(FISHMODEL_SAMPLE_TRUTH));
  Mask uni(truth.width, truth.height);
  for (const auto& p : j["parts"]) {
    const Mask m = seg::loadMask(tmp / "fishmodel-sample" / (p["name"].get<std::string>() + "_mask.png"));
    for (std::size_t i = 0; i < m.data.size(); ++i) uni.data[i] |= m.data[i];
  }
  EXPECT_GT(body.area(), 0u);
  EXPECT_GE(iou(uni, truth), 0.97);
}

}  // namespace
