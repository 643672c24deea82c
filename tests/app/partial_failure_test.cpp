// Failures part way through a command (issue 8, classes 1 and 8): a file-size limit (RLIMIT_FSIZE, with SIGXFSZ
// ignored by fishmodel so writes fail with EFBIG), a full file system (a small tmpfs, when this runs as root and may
// mount one), a later part that fails, and two `segment` runs racing on one folder. Every pre-existing file is
// compared by SHA-256 afterwards and no stage or temporary file may be left. Also: an -o that is a symbolic link is
// followed (its target replaced, the link kept), and the no-argument default writes what it reports.
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "app/app_test_util.h"
#include "geom/image.h"
#include "io/io_test_model.h"
#include "io/model_file.h"
#include "io/sha256.h"
#include "seg/image_io.h"

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace fish;

namespace {

const fs::path kSample = fs::path(FISH_SOURCE_DIR) / "data" / "sample";

// relative path -> SHA-256 of every regular file below `dir` (hidden ones included), "<folder>" for folders.
std::map<std::string, std::string> hashes(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (auto it = fs::recursive_directory_iterator(dir); it != fs::recursive_directory_iterator(); ++it) {
    const std::string rel = it->path().lexically_relative(dir).string();
    if (it->is_directory())
      out[rel] = "<folder>";
    else
      out[rel] = io::sha256Hex(std::string_view(test::slurp(it->path())));
  }
  return out;
}

std::vector<std::string> sampleParts() {
  std::vector<std::string> a;
  for (const char* p : {"body", "caudal", "anal", "pelvic"}) {
    a.push_back("--part");
    a.push_back(std::string(p) + "=" + (kSample / (std::string("scribble_") + p + ".png")).string());
  }
  return a;
}
std::vector<std::string> segmentSample(const fs::path& out, std::vector<std::string> parts = sampleParts()) {
  std::vector<std::string> a = {"segment", (kSample / "photo.png").string()};
  a.insert(a.end(), parts.begin(), parts.end());
  a.insert(a.end(), {"-o", out.string()});
  return a;
}
std::uint64_t sampleInputBytes() {
  return test::folderBytes(kSample);
}

test::ChildOptions fileSizeLimit(rlim_t bytes) {
  test::ChildOptions opt;
  opt.limits = {{RLIMIT_FSIZE, bytes}};
  return opt;
}

void expectFailedCleanly(const test::ChildResult& r, int code, const std::string& needle) {
  EXPECT_EQ(r.signal, 0) << "killed by signal " << r.signal << ": " << r.err;
  EXPECT_EQ(r.status, code) << r.err;
  EXPECT_NE(r.err.find(needle), std::string::npos) << "'" << needle << "' not in: " << r.err;
  EXPECT_EQ(r.err.rfind("fishmodel: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
}

class PartialFailure : public test::ScratchTest {
 protected:
  // The outputs of one successful run into a fresh folder (the reference for what a run writes).
  std::map<std::string, std::string> reference(const std::vector<std::string>& parts, const std::string& name) {
    const fs::path ref = scratch / name;
    const test::ChildResult r = test::runFishmodel(segmentSample(ref, parts), scratch);
    EXPECT_EQ(r.status, 0) << r.err;
    return hashes(ref);
  }
};

// The built test model's .glb written to `path`; returns its bytes.
std::vector<std::uint8_t> writeBuiltModel(const fs::path& path) {
  const FishModel model = io::test::makeBuiltModel();
  const std::vector<std::uint8_t> glb = io::encodeModelGlb(model, bodyMesh(model), finMeshes(model));
  test::writeBytes(path, std::string(glb.begin(), glb.end()));
  return glb;
}

// A folder holding an earlier run's outputs and a file of the user's.
void writeOldOutputs(const fs::path& out) {
  fs::create_directories(out);
  for (const char* p : {"body", "caudal", "anal", "pelvic"}) {
    test::writeBytes(out / (std::string(p) + "_mask.png"), std::string("old mask of ") + p);
    test::writeBytes(out / (std::string(p) + "_texture.png"), std::string("old texture of ") + p);
  }
  test::writeBytes(out / "contours.json", "{\"old\": true}\n");
  test::writeBytes(out / "notes.txt", "the user's own notes");
}

// Limits that stop the writes at different files (the masks are ~1 KB, the body texture ~97 KB): each run fails
// with 74 and the folder keeps every old file with its old bytes; nothing is added.
TEST_F(PartialFailure, SegmentIntoAnExistingFolderUnderAFileSizeLimitKeepsEveryFile) {
  const fs::path out = scratch / "out";
  writeOldOutputs(out);
  const auto before = hashes(out);
  // (Not below ~1 KB: the limit caps the stderr capture file too.)
  for (rlim_t limit : {rlim_t{1000}, rlim_t{2000}, rlim_t{4096}, rlim_t{50000}}) {
    SCOPED_TRACE("RLIMIT_FSIZE " + std::to_string(limit));
    const test::ChildResult r = test::runFishmodel(segmentSample(out), scratch, fileSizeLimit(limit));
    expectFailedCleanly(r, 74, "File too large");
    EXPECT_EQ(hashes(out), before);
    test::expectPeakRssWithinBudget(r, sampleInputBytes());
  }
}

TEST_F(PartialFailure, SegmentIntoANewFolderUnderAFileSizeLimitCreatesNothing) {
  test::writeBytes(scratch / "keep.txt", "x");
  const auto before = hashes(scratch);
  for (const fs::path& out : {scratch / "out", scratch / "a" / "b" / "out"}) {
    for (rlim_t limit : {rlim_t{1000}, rlim_t{4096}, rlim_t{50000}}) {
      SCOPED_TRACE(out.string() + " RLIMIT_FSIZE " + std::to_string(limit));
      const test::ChildResult r = test::runFishmodel(segmentSample(out), scratch, fileSizeLimit(limit));
      expectFailedCleanly(r, 74, "File too large");
      EXPECT_EQ(hashes(scratch), before);  // no folder, no stage, no parent folders
    }
  }
}

// A later part whose GrabCut finds nothing (its strokes lie inside the body): 65, the folder as it was.
TEST_F(PartialFailure, SegmentWithALatePartThatFailsKeepsEveryFile) {
  const fs::path out = scratch / "out";
  writeOldOutputs(out);
  const auto before = hashes(out);
  LabelMap inside(566, 256);
  for (int x = 250; x < 300; ++x) inside.set(x, 128, Label::Foreground);
  const std::vector<std::uint8_t> png = seg::encodeScribble(inside);
  test::writeBytes(scratch / "inside.png", std::string(png.begin(), png.end()));
  std::vector<std::string> parts = sampleParts();
  parts.insert(parts.end(), {"--part", "dorsal=" + (scratch / "inside.png").string()});
  const test::ChildResult r = test::runFishmodel(segmentSample(out, parts), scratch);
  expectFailedCleanly(r, 65, "dorsal");
  EXPECT_EQ(hashes(out), before);
}

// The success path over old outputs: every output has the bytes of a fresh run, the user's file is kept, no stage.
TEST_F(PartialFailure, SegmentOverOldOutputsReplacesThemAll) {
  const auto want = reference(sampleParts(), "ref");
  const fs::path out = scratch / "out";
  writeOldOutputs(out);
  const test::ChildResult r = test::runFishmodel(segmentSample(out), scratch);
  ASSERT_EQ(r.status, 0) << r.err;
  auto got = hashes(out);
  EXPECT_EQ(got.erase("notes.txt"), 1u);
  EXPECT_EQ(test::slurp(out / "notes.txt"), "the user's own notes");
  EXPECT_EQ(got, want);
}

// build, render, fit and db add under file-size limits: the old output is untouched, no temporary is left.
TEST_F(PartialFailure, SingleFileWritersUnderAFileSizeLimitKeepTheOldFile) {
  const std::vector<std::uint8_t> glb = writeBuiltModel(scratch / "m.glb");
  fs::create_directories(scratch / "out");
  test::writeBytes(scratch / "out" / "m.glb", "previous model");
  test::writeBytes(scratch / "out" / "p.png", "previous picture");
  fs::create_directories(scratch / "db");
  test::writeBytes(scratch / "db" / "a.glb", std::string(glb.begin(), glb.end()));
  {
    const test::ChildResult r = test::runFishmodel({"db", "list", "--db", (scratch / "db").string()}, scratch);
    ASSERT_EQ(r.status, 0) << r.err;  // the index exists before the limits start
  }
  const auto before = hashes(scratch);
  std::vector<std::string> buildArgs = {"build", (kSample / "photo.png").string()};
  const std::vector<std::string> parts = sampleParts();
  buildArgs.insert(buildArgs.end(), parts.begin(), parts.end());
  buildArgs.insert(buildArgs.end(), {"-o", (scratch / "out" / "m.glb").string()});
  const std::vector<std::vector<std::string>> commands = {
      buildArgs,
      {"render", (scratch / "m.glb").string(), "-o", (scratch / "out" / "p.png").string(), "--size", "300x200"},
      {"db", "add", (scratch / "m.glb").string(), "--db", (scratch / "db").string()}};
  for (const std::vector<std::string>& cmd : commands)
    for (rlim_t limit : {rlim_t{1000}, rlim_t{8192}}) {
      SCOPED_TRACE(cmd[0] + " RLIMIT_FSIZE " + std::to_string(limit));
      const test::ChildResult r = test::runFishmodel(cmd, scratch, fileSizeLimit(limit));
      expectFailedCleanly(r, 74, "File too large");
      EXPECT_EQ(hashes(scratch), before);
    }
}

// Two segment runs to one folder at once (a new one they both create, then an existing one): the folder ends as one
// of the two serial outcomes, never a mix of files from both runs, and no stage is left.
TEST_F(PartialFailure, TwoSegmentsToOneFolderNeverMix) {
  const std::vector<std::string> bodyOnly = {"--part", "body=" + (kSample / "scribble_body.png").string()};
  const auto a = reference(bodyOnly, "refA");
  const auto b = reference(sampleParts(), "refB");
  ASSERT_NE(a.at("contours.json"), b.at("contours.json"));
  // B then A: A's files over B's, B's other parts stay.
  std::map<std::string, std::string> bThenA = b;
  for (const auto& [k, v] : a) bThenA[k] = v;
  for (int round = 0; round < 6; ++round) {
    SCOPED_TRACE("round " + std::to_string(round));
    const fs::path out = scratch / ("out" + std::to_string(round));
    if (round % 2) writeOldOutputs(out);
    std::vector<test::RunningChild> running = {
        test::startFishmodel(segmentSample(out, bodyOnly), scratch, {}, "_a"),
        test::startFishmodel(segmentSample(out), scratch, {}, "_b")};
    for (const test::RunningChild& c : running) {
      const test::ChildResult r = test::waitFishmodel(c);
      EXPECT_EQ(r.status, 0) << r.err;
      EXPECT_TRUE(r.err.empty()) << r.err;
    }
    auto got = hashes(out);
    // Old outputs are all replaced by B's in either order; the user's file stays.
    if (round % 2) {
      EXPECT_EQ(got.erase("notes.txt"), 1u);
    }
    EXPECT_TRUE(got == b || got == bThenA) << "the folder is a mix of both runs (" << got.size() << " files)";
  }
}

// An -o that is a symbolic link to a regular file: the target gets the new bytes, the link stays a link.
TEST_F(PartialFailure, OutputLinksAreFollowed) {
  const std::vector<std::uint8_t> glb = writeBuiltModel(scratch / "m.glb");
  fs::create_directories(scratch / "versions");
  test::writeBytes(scratch / "versions" / "v1.png", "old picture");
  fs::create_symlink("versions/v1.png", scratch / "latest.png");
  const test::ChildResult r = test::runFishmodel(
      {"render", (scratch / "m.glb").string(), "-o", (scratch / "latest.png").string(), "--size", "64x48"}, scratch);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(scratch / "latest.png"));
  EXPECT_EQ(fs::read_symlink(scratch / "latest.png"), fs::path("versions/v1.png"));
  const Image img = seg::decodePng(seg::readFileBytes(scratch / "versions" / "v1.png"), "render");
  EXPECT_EQ(img.width, 64);
  EXPECT_EQ(img.height, 48);
  // segment -o a link to a folder: the outputs land in the folder the link names.
  fs::create_directories(scratch / "real");
  fs::create_symlink("real", scratch / "outlink");
  const test::ChildResult s = test::runFishmodel(segmentSample(scratch / "outlink"), scratch);
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_TRUE(fs::is_symlink(scratch / "outlink"));
  EXPECT_TRUE(fs::is_regular_file(scratch / "real" / "body_mask.png"));
}

// A small tmpfs, nearly full: every writer fails with ENOSPC (exit 74) and keeps the old files. Needs root and a
// kernel that lets this process mount (skipped visibly otherwise).
TEST_F(PartialFailure, FullFileSystemKeepsEveryFile) {
  if (::geteuid() != 0) GTEST_SKIP() << "not root: cannot mount a small tmpfs (RLIMIT_FSIZE tests cover the rest)";
  const fs::path mnt = scratch / "mnt";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, "size=512k") != 0)
    GTEST_SKIP() << "mount of a tmpfs not allowed here (" << std::strerror(errno) << ")";
  struct Unmount {
    fs::path p;
    ~Unmount() { ::umount2(p.c_str(), MNT_DETACH); }
  } unmount{mnt};
  const std::vector<std::uint8_t> glb = writeBuiltModel(scratch / "m.glb");
  writeOldOutputs(mnt / "out");
  test::writeBytes(mnt / "m.glb", "previous model");
  test::writeBytes(mnt / "p.png", "previous picture");
  // Fill it up but for a few pages.
  struct statvfs vfs {};
  ASSERT_EQ(::statvfs(mnt.c_str(), &vfs), 0);
  const std::uint64_t freeBytes = std::uint64_t(vfs.f_bavail) * vfs.f_frsize;
  ASSERT_GT(freeBytes, 16384u);
  test::writeBytes(mnt / "filler", std::string(freeBytes - 12288, 'f'));
  const auto before = hashes(mnt);
  std::vector<std::string> buildArgs = {"build", (kSample / "photo.png").string()};
  const std::vector<std::string> parts = sampleParts();
  buildArgs.insert(buildArgs.end(), parts.begin(), parts.end());
  buildArgs.insert(buildArgs.end(), {"-o", (mnt / "m.glb").string()});
  for (const std::vector<std::string>& cmd : std::vector<std::vector<std::string>>{
           segmentSample(mnt / "out"), segmentSample(mnt / "new"), buildArgs,
           {"render", (scratch / "m.glb").string(), "-o", (mnt / "p.png").string(), "--size", "300x200"},
           {"db", "add", (scratch / "m.glb").string(), "--db", (mnt / "db").string()}}) {
    SCOPED_TRACE(cmd[0]);
    const test::ChildResult r = test::runFishmodel(cmd, scratch);
    expectFailedCleanly(r, 74, "No space left on device");
    EXPECT_EQ(hashes(mnt), before);
  }
}

// Out of memory (RLIMIT_AS a little above what the program needs to start, a 9-megapixel photo): exit 71 with one
// plain line ("out of memory", or "cannot start a thread" when a thread stack is what does not fit), never 70 or a
// signal, the old outputs kept.
TEST_F(PartialFailure, OutOfMemoryIsExit71) {
  if (test::kUnderAsan) GTEST_SKIP() << "ASan reserves more address space than any limit here";
  // The smallest address-space limit (in MiB) under which `fishmodel --version` starts: shared libraries and their
  // static initialisers need some hundreds of MiB, which differs between machines.
  auto starts = [&](rlim_t mib) {
    test::ChildOptions opt;
    opt.limits = {{RLIMIT_AS, mib << 20}};
    return test::runFishmodel({"--version"}, scratch, opt).status == 0;
  };
  rlim_t lo = 16, hi = 4096;
  ASSERT_TRUE(starts(hi));
  while (hi - lo > 4) {
    const rlim_t mid = (lo + hi) / 2;
    (starts(mid) ? hi : lo) = mid;
  }
  Image photo(3000, 3000, 3);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x)
      for (int c = 0; c < 3; ++c) photo.pixels[(std::size_t(y) * photo.width + x) * 3 + c] = std::uint8_t((x * 7 + c * 50 + y) & 255);
  LabelMap scribble(photo.width, photo.height);
  for (int x = 0; x < photo.width; ++x) scribble.set(x, 2, Label::Background);
  for (int x = 700; x < 2300; ++x) scribble.set(x, 1500, Label::Foreground);
  const std::vector<std::uint8_t> photoPng = seg::encodePng(photo), scribblePng = seg::encodeScribble(scribble);
  test::writeBytes(scratch / "big.png", std::string(photoPng.begin(), photoPng.end()));
  test::writeBytes(scratch / "big_s.png", std::string(scribblePng.begin(), scribblePng.end()));
  const fs::path out = scratch / "out";
  writeOldOutputs(out);
  const auto before = hashes(out);
  // Limits from just above the start-up need to where the whole run fits: each run either succeeds or fails with
  // one plain line, never a signal or "internal error"; at least one runs out of memory (or of thread stacks)
  // inside the work (or while decoding the photo) and exits 71.
  int outOfMemory = 0;
  for (rlim_t margin = 64; margin <= 448; margin += 32) {
    SCOPED_TRACE("RLIMIT_AS " + std::to_string(hi + margin) + " MiB");
    test::ChildOptions opt;
    opt.limits = {{RLIMIT_AS, (hi + margin) << 20}};
    const test::ChildResult r = test::runFishmodel(
        {"segment", (scratch / "big.png").string(), "--part", "body=" + (scratch / "big_s.png").string(), "-o",
         out.string()},
        scratch, opt);
    EXPECT_EQ(r.signal, 0) << r.err;
    if (r.status == 0) break;  // enough memory: the rest would succeed too
    EXPECT_EQ(r.status, 71) << r.err;
    if (r.status == 71) {
      ++outOfMemory;
      EXPECT_TRUE(r.err.find("out of memory") != std::string::npos ||
                  r.err.find("cannot start a thread") != std::string::npos)
          << r.err;
    }
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(hashes(out), before);
  }
  EXPECT_GT(outOfMemory, 0) << "no limit between start-up and success ran out of memory inside the work";
}

// Without a display and without arguments: segment, build and render on the bundled sample, each output where the
// report says, nothing on stderr.
TEST_F(PartialFailure, DefaultPipelineWritesWhatItReports) {
  test::ChildOptions opt;
  opt.cwd = scratch;
  const test::ChildResult r = test::runFishmodel({}, scratch, opt);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  const json j = json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(fs::path(j["folder"].get<std::string>()), scratch / "fishmodel-sample");
  const json& o = j["outputs"];
  ASSERT_EQ(o["masks"].size(), j["segment"]["parts"].size());
  for (const json& m : o["masks"]) EXPECT_TRUE(fs::is_regular_file(m.get<std::string>())) << m;
  for (const json& t : o["textures"]) EXPECT_TRUE(fs::is_regular_file(t.get<std::string>())) << t;
  EXPECT_TRUE(fs::is_regular_file(o["contours"].get<std::string>()));
  const FishModel model = io::loadModel(o["model"].get<std::string>());
  EXPECT_EQ(model.fins.size(), j["build"]["parts"].size() - 1);
  const Image preview = seg::decodePng(seg::readFileBytes(o["preview"].get<std::string>()), "preview");
  EXPECT_EQ(preview.width, model.photoWidth);
  EXPECT_EQ(j["render"]["view"], "three-quarter");
  std::size_t covered = 0;
  for (int i = 0; i < preview.width * preview.height; ++i) covered += preview.pixels[std::size_t(i) * 4 + 3] != 0;
  EXPECT_EQ(covered, j["render"]["covered_px"].get<std::size_t>());
  EXPECT_GT(covered, 1000u);
  test::expectPeakRssWithinBudget(r, sampleInputBytes());
}

}  // namespace
