// The blend fit on fish it has never seen (issue 9), through the CLI as a user runs it: leave-one-out on the 7
// shared fish. For each target fish the database is the other 6 fish (`fishmodel build` on their photos and
// scribbles) plus 5 canonical-frame variants of each (tests/support/fit_loo.h), the target its `fishmodel segment`
// body mask; `fishmodel fit` with --head auto at the photo's size and at --size 341x213, then `fishmodel render OUT.glb
// --silhouette --body-only [--size 341x213]` against the (resampled) target. Asserted for every target, both sizes:
//   - saved = fitted: the re-rendered IoU is the reported one within 0.005;
//   - above the uniform weights and never worse than the best single model (0.002 of slack: the GPU and the CPU
//     rasteriser may break ties on edges differently), both aligned the same way with the chosen facing (the
//     weights held, iterations 0, fitted in-process with the CPU objective);
// and over the 7: the re-rendered IoU's floor and mean (kFloor* below; the goals are printed next to them).
// The facing --head auto takes is asserted for every target: it comes from segment's caudal_mask.png beside the
// target's body_mask.png (the end away from the caudal fin, the builder's rule). By E alone two or three of the
// seven would be fitted mirrored (their E is lower turned round: yellow_gourami_01 is deepest at its tail,
// dolphinfish resembles it turned round, coraltrout is nearly a tie); FitCliTest covers that fallback. One test per method and size, each process building
// the data at most once (cached in the build folder, keyed by the fishmodel executable, so the other test processes
// reuse it). Label "heavy": 2 to 3 minutes each in a Release build on the shared 2-core machine; tools/sanitize.sh
// skips the label.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app_test_util.h"
#include "geom/blend.h"
#include "geom/fit.h"
#include "geom/image.h"
#include "io/model_file.h"
#include "seg/image_io.h"
#include "support/fit_loo.h"

namespace fs = std::filesystem;
using namespace fish;

namespace {

// Floors asserted (what this implementation reaches, with a margin) and the goals (printed).
constexpr double kFloorEach = 0.885, kGoalEach = 0.90;
constexpr double kFloorMean = 0.92, kGoalMean = 0.93;
constexpr int kGoalFacing = 7;
constexpr double kSavedTolerance = 0.005, kOneHotSlack = 0.002;

const std::vector<Part> kPartsInOrder = {Part::Body, Part::Dorsal, Part::Adipose, Part::Caudal,
                                         Part::Anal, Part::Pelvic, Part::Pectoral};

std::string exeStamp() {
  struct stat st {};
  if (::stat(FISHMODEL_EXE, &st) != 0) return "?";
  return std::to_string(st.st_size) + " " + std::to_string(st.st_mtim.tv_sec) + "." +
         std::to_string(st.st_mtim.tv_nsec) + " variants 1";
}

struct LooData {
  fs::path dir;
  std::vector<std::string> names;
  std::vector<CanonicalModel> canonical;  // as the database loads them (toCanonical of the .glb)
  fs::path db(std::size_t t) const { return dir / ("db_" + names[t]); }
  fs::path mask(std::size_t t) const { return dir / ("seg_" + names[t]) / "body_mask.png"; }
};

// Builds the cache folder: every fish's model and body mask through the CLI, then each target's database.
void buildCache(const fs::path& dir, const std::vector<std::string>& names) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  std::vector<CanonicalModel> canonical;
  for (const std::string& name : names) {
    const fs::path src = fs::path(FISH_DATA_DIR) / name;
    std::vector<std::string> parts;
    for (const Part p : kPartsInOrder) {
      const fs::path s = src / ("scribble_" + std::string(partName(p)) + ".png");
      if (fs::exists(s, ec)) parts.insert(parts.end(), {"--part", std::string(partName(p)) + "=" + s.string()});
    }
    std::vector<std::string> build = {"build", (src / "photo.png").string()};
    build.insert(build.end(), parts.begin(), parts.end());
    build.insert(build.end(), {"-o", (dir / (name + ".glb")).string()});
    const test::ChildResult b = test::runFishmodel(build, dir, false, 300);
    ASSERT_EQ(b.status, 0) << name << ": " << b.err;
    std::vector<std::string> segment = {"segment", (src / "photo.png").string()};
    segment.insert(segment.end(), parts.begin(), parts.end());
    segment.insert(segment.end(), {"-o", (dir / ("seg_" + name)).string()});
    const test::ChildResult s = test::runFishmodel(segment, dir, false, 300);
    ASSERT_EQ(s.status, 0) << name << ": " << s.err;
    canonical.push_back(toCanonical(io::loadModel(dir / (name + ".glb"))));
  }
  for (std::size_t t = 0; t < names.size(); ++t) {
    const fs::path db = dir / ("db_" + names[t]);
    fs::create_directories(db, ec);
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (i == t) continue;
      fs::copy_file(dir / (names[i] + ".glb"), db / (names[i] + ".glb"), fs::copy_options::overwrite_existing, ec);
      ASSERT_FALSE(ec) << ec.message();
      for (const test::NamedModel& v : test::looVariants(names[i], canonical[i]))
        io::saveModel(fromCanonical(v.model), db / (v.name + ".glb"));
    }
  }
  std::ofstream(dir / "stamp.txt") << exeStamp();
}

const LooData& looData() {
  static const LooData data = [] {
    LooData d;
    d.names = test::looFishNames();
    d.dir = fs::path(FISH_BINARY_DIR) / "fit_loo_cache";
    const std::string stamp = exeStamp();
    std::error_code ec;
    if (test::slurp(d.dir / "stamp.txt") != stamp) {
      // Built under a temporary name and renamed into place, so a test process running at the same time never
      // sees half a cache.
      const fs::path tmp = d.dir.string() + ".tmp." + std::to_string(::getpid());
      fs::remove_all(tmp, ec);
      buildCache(tmp, d.names);
      if (test::slurp(d.dir / "stamp.txt") != stamp) {
        fs::remove_all(d.dir, ec);
        fs::rename(tmp, d.dir, ec);  // another process may have won: then its cache is used
      }
      fs::remove_all(tmp, ec);
    }
    for (const std::string& name : d.names) d.canonical.push_back(toCanonical(io::loadModel(d.dir / (name + ".glb"))));
    return d;
  }();
  return data;
}

// The database folder's models as the fit loads them.
std::vector<CanonicalModel> loadDatabase(const fs::path& db) {
  std::vector<fs::path> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(db, ec))
    if (e.path().extension() == ".glb") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  std::vector<CanonicalModel> models;
  for (const fs::path& f : files) models.push_back(toCanonical(io::loadModel(f)));
  return models;
}

struct Row {
  std::string fish;
  bool facingRight = false;
  double left = 0, right = 0, reported = 0, rendered = 0, uniform = 0, oneHot = 0;
};

void runLeaveOneOut(const std::string& method, bool paperSize) {
  const LooData& d = looData();
  ASSERT_FALSE(::testing::Test::HasFailure());
  const fs::path scratch = test::freshScratch("fit_loo_" + method + (paperSize ? "_341" : "_photo"));
  {
    std::vector<Row> rows;
    for (std::size_t t = 0; t < d.names.size(); ++t) {
      SCOPED_TRACE(d.names[t]);
      const Mask photoMask = seg::loadMask(d.mask(t));
      const Mask target = paperSize ? resampleMask(photoMask, 341, 213) : photoMask;
      std::vector<std::string> sizeArgs;
      if (paperSize) sizeArgs = {"--size", "341x213"};
      const fs::path out = scratch / "fit.glb", png = scratch / "fit.png";
      std::vector<std::string> fit = {"fit",      "--db", d.db(t).string(), "--target", d.mask(t).string(),
                                      "--method", method, "-o",             out.string()};
      fit.insert(fit.end(), sizeArgs.begin(), sizeArgs.end());
      const test::ChildResult f = test::runFishmodel(fit, scratch, false, 600);
      ASSERT_EQ(f.status, 0) << f.err;
      const nlohmann::json j = nlohmann::json::parse(f.out);
      Row row;
      row.fish = d.names[t];
      const bool headRight = j["head_right"].get<bool>();
      row.facingRight = headRight == test::looHeadRight(d.names[t]);
      EXPECT_TRUE(row.facingRight) << "fitted facing the wrong way";
      EXPECT_EQ(j["facing_source"], "caudal");
      EXPECT_EQ(j["caudal_mask"], (d.mask(t).parent_path() / "caudal_mask.png").string());
      row.left = j["facing"].value("left", std::nan(""));
      row.right = j["facing"].value("right", std::nan(""));
      row.reported = j["iou"].get<double>();
      std::vector<std::string> render = {"render", out.string(), "--silhouette", "--body-only", "-o", png.string()};
      render.insert(render.end(), sizeArgs.begin(), sizeArgs.end());
      const test::ChildResult r = test::runFishmodel(render, scratch, false, 120);
      ASSERT_EQ(r.status, 0) << r.err;
      row.rendered = iou(seg::loadMask(png), target);
      EXPECT_NEAR(row.rendered, row.reported, kSavedTolerance) << "the saved model is not the fitted one";

      // Baselines with the chosen facing, in-process with the CPU objective: uniform weights over the whole database
      // and each single model, the weights held and the placement fitted (iterations 0).
      const std::vector<CanonicalModel> db = loadDatabase(d.db(t));
      std::vector<const CanonicalModel*> ptrs;
      for (const CanonicalModel& m : db) ptrs.push_back(&m);
      CpuSilhouetteObjective cpu(target);
      BlendFitOptions base;
      base.iterations = 0;
      base.topK = kMaxTopK;
      base.facing = headRight ? Facing::Right : Facing::Left;
      base.photoSize = {photoMask.width, photoMask.height};
      row.uniform = fitBlendToMask(ptrs, cpu, base).iou;
      EXPECT_GT(row.rendered, row.uniform) << "not above the uniform weights";
      for (std::size_t i = 0; i < ptrs.size(); ++i) {
        base.start.assign(ptrs.size(), 0.0);
        base.start[i] = 1.0;
        row.oneHot = std::max(row.oneHot, fitBlendToMask(ptrs, cpu, base).iou);
      }
      EXPECT_GE(row.reported, row.oneHot - kOneHotSlack) << "worse than the best single model";
      rows.push_back(row);
    }
    double mean = 0.0, least = 1.0;
    int right = 0;
    std::printf("[ figures  ] %s, %s: fish, facing, E left, E right, IoU reported, IoU re-rendered, uniform, best "
                "single model\n",
                method.c_str(), paperSize ? "341x213" : "photo size");
    for (const Row& row : rows) {
      std::printf("[ figures  ]   %-19s %-5s %7.0f %7.0f %.4f %.4f %.4f %.4f\n", row.fish.c_str(),
                  row.facingRight ? "right" : "WRONG", row.left, row.right, row.reported, row.rendered, row.uniform,
                  row.oneHot);
      mean += row.rendered / static_cast<double>(rows.size());
      least = std::min(least, row.rendered);
      right += row.facingRight ? 1 : 0;
    }
    EXPECT_EQ(right, static_cast<int>(rows.size()));
    std::printf("[ figures  ]   facing right %d/%zu (goal %d), IoU min %.4f (floor %.3f, goal %.2f), mean %.4f (floor "
                "%.2f, goal %.2f)\n",
                right, rows.size(), kGoalFacing, least, kFloorEach, kGoalEach, mean, kFloorMean, kGoalMean);
    EXPECT_GE(least, kFloorEach);
    EXPECT_GE(mean, kFloorMean);
  }
  std::error_code ec;
  fs::remove_all(scratch, ec);
}

TEST(FitLeaveOneOut, SimplexPhotoSize) { runLeaveOneOut("simplex", false); }
TEST(FitLeaveOneOut, SimplexPaperSize) { runLeaveOneOut("simplex", true); }
TEST(FitLeaveOneOut, PaperPhotoSize) { runLeaveOneOut("paper", false); }
TEST(FitLeaveOneOut, PaperPaperSize) { runLeaveOneOut("paper", true); }

}  // namespace
