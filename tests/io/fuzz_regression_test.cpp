// Every fuzzer regression input (tests/fuzz/regressions/<target>/, see docs/fuzzing.md) through the same loader and
// contract as its fuzz target, in the normal build (and under ASan + UBSan in tools/sanitize.sh): the loader either
// accepts the file or throws fish::Error(DataErr), never another code, exception type or crash; what loads saves
// and loads again. New regression files are picked up without changing this test.
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "geom/error.h"
#include "geom/fish_model.h"
#include "geom/model_builder.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "seg/image_io.h"
#include "support/test_support.h"

namespace {

namespace fs = std::filesystem;
using fish::ExitCode;

std::vector<fs::path> regressionFiles(const std::string& target) {
  const fs::path dir = fs::path(FISH_SOURCE_DIR) / "tests" / "fuzz" / "regressions" / target;
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() != ".md") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

std::span<const std::uint8_t> bytesOf(const std::string& s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
}

// Runs `load` on every regression file of `target`; it returns normally or throws fish::Error(DataErr), and a file
// named valid-* (a seed kept as a known good input) must load.
template <class F>
void forEachRegression(const std::string& target, F&& load) {
  const std::vector<fs::path> files = regressionFiles(target);
  // An empty folder (git keeps none) tests nothing: say so instead of passing.
  if (files.empty()) GTEST_SKIP() << "no regression inputs in tests/fuzz/regressions/" << target << " yet";
  for (const fs::path& file : files) {
    SCOPED_TRACE(file.string());
    const std::string bytes = fish::test::slurp(file);
    std::string message;
    const ExitCode code = fish::test::codeOf([&] {
      try {
        load(bytes);
      } catch (const fish::Error& e) {
        message = e.what();
        throw;
      }
    });
    EXPECT_TRUE(code == ExitCode::Ok || code == ExitCode::DataErr) << "exit status " << static_cast<int>(code);
    if (file.filename().string().rfind("valid-", 0) == 0) EXPECT_EQ(code, ExitCode::Ok) << message;
  }
}

TEST(FuzzRegression, Model) {
  forEachRegression("model", [](const std::string& bytes) {
    const fish::FishModel m = fish::io::decodeModelGlb(bytesOf(bytes), "regression.glb");
    fish::MeshData body;
    std::vector<fish::FinMesh> fins;
    try {
      body = fish::bodyMesh(m);
      fins = fish::finMeshes(m);
    } catch (const fish::Error&) {
      return;  // the mesh builders may refuse a model (saveModel reports it)
    }
    const std::vector<std::uint8_t> again = fish::io::encodeModelGlb(m, body, fins);
    EXPECT_NO_THROW(fish::io::decodeModelGlb(again, "resaved.glb"));
  });
}

TEST(FuzzRegression, Project) {
  forEachRegression("project", [](const std::string& text) {
    const fish::Project p = fish::io::parseProject(text, "regression.fishproj");
    EXPECT_NO_THROW(fish::io::parseProject(fish::io::serializeProject(p), "resaved.fishproj"));
  });
}

TEST(FuzzRegression, Photo) {
  forEachRegression("photo", [](const std::string& bytes) {
    const fish::Image photo = fish::seg::decodePhoto(bytesOf(bytes), "regression-photo");
    EXPECT_EQ(photo.channels, 3);
    const fish::seg::ImageHeader h = fish::seg::readImageHeader(bytesOf(bytes), "regression-photo");
    EXPECT_EQ(photo.width, h.displayWidth());
    EXPECT_EQ(photo.height, h.displayHeight());
  });
}

// The oom-* photos are a few hundred bytes whose headers state a small size to our check and 30000x30000 to the
// decoder (which then allocated 2.7 GB): the header check must now refuse them or see their real size, which is
// over the megapixel limit, so that decoding never starts.
TEST(FuzzRegression, PhotoHeaderRefusesOutOfMemoryInputs) {
  int seen = 0;
  for (const fs::path& file : regressionFiles("photo")) {
    if (file.filename().string().rfind("oom-", 0) != 0) continue;
    SCOPED_TRACE(file.string());
    ++seen;
    const std::string bytes = fish::test::slurp(file);
    try {
      const fish::seg::ImageHeader h = fish::seg::readImageHeader(bytesOf(bytes), "regression-photo");
      EXPECT_GT(static_cast<std::uint64_t>(h.width) * static_cast<std::uint64_t>(h.height),
                fish::seg::kMaxPhotoPixels);
    } catch (const fish::Error& e) {
      EXPECT_EQ(e.code(), ExitCode::DataErr) << e.what();
    }
  }
  EXPECT_GE(seen, 4);
}

TEST(FuzzRegression, Scribble) {
  forEachRegression("scribble", [](const std::string& bytes) {
    const fish::seg::ImageHeader h = fish::seg::readImageHeader(bytesOf(bytes), "regression-scribble");
    const fish::LabelMap labels =
        fish::seg::decodeScribble(bytesOf(bytes), "regression-scribble", h.displayWidth(), h.displayHeight());
    EXPECT_EQ(labels.width, h.displayWidth());
    EXPECT_EQ(labels.height, h.displayHeight());
  });
}

}  // namespace
