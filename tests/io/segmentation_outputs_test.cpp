#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "geom/contour.h"
#include "geom/error.h"
#include "io/project_file.h"
#include "io_test_project.h"
#include "io_test_util.h"
#include "seg/image_io.h"

namespace fish::io {
namespace {

using json = nlohmann::json;
using test::listDir;
using test::ScratchDir;

// Body and pectoral segmented, the rest not (marks only).
Project twoPartProject() {
  Project p = test::makeFullProject();
  for (Part part : kAllParts) {
    if (part == Part::Body || part == Part::Pectoral) continue;
    PartState& s = p.part(part);
    s.mask = Mask{};
    s.contour.clear();
    s.texture = Image{};
  }
  return p;
}

TEST(SegmentationOutputs, WritesMaskTextureAndContoursOfSegmentedParts) {
  ScratchDir dir;
  const Project p = twoPartProject();
  writeSegmentationOutputs(p, dir / "out");
  EXPECT_EQ(listDir(dir / "out"), (std::set<std::string>{"body_mask.png", "body_texture.png", "pectoral_mask.png",
                                                          "pectoral_texture.png", "contours.json"}));
  for (Part part : {Part::Body, Part::Pectoral}) {
    const std::string name(partName(part));
    SCOPED_TRACE(name);
    const PartState& s = p.part(part);
    // Mask: 1-channel 8-bit PNG, 0/255 (decodePng expands gray to RGB, so check through the header and decodeMask).
    std::vector<std::uint8_t> maskPng = seg::readFileBytes(dir / "out" / (name + "_mask.png"));
    seg::ImageHeader h = seg::readImageHeader(maskPng, "mask");
    EXPECT_EQ(h.format, "png");
    EXPECT_EQ(h.width, test::k_photoW);
    EXPECT_EQ(h.height, test::k_photoH);
    ASSERT_GT(maskPng.size(), 26u);
    EXPECT_EQ(maskPng[24], 8);  // IHDR bit depth
    EXPECT_EQ(maskPng[25], 0);  // IHDR colour type 0 = grey, one channel
    EXPECT_EQ(seg::decodeMask(maskPng, "mask"), s.mask);
    Image tex = seg::decodePng(seg::readFileBytes(dir / "out" / (name + "_texture.png")), "texture");
    EXPECT_EQ(tex.channels, 4);
    EXPECT_EQ(tex, s.texture);
  }
  json c = json::parse(test::readText(dir / "out" / "contours.json"));
  ASSERT_TRUE(c["parts"].is_object());
  EXPECT_EQ(c["parts"].size(), 2u);
  for (Part part : {Part::Body, Part::Pectoral}) {
    const json& pts = c["parts"][std::string(partName(part))];
    const Contour& want = p.part(part).contour;
    ASSERT_EQ(pts.size(), want.size());
    for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(pts[i], json::array({want[i].x, want[i].y}));
  }
}

TEST(SegmentationOutputs, DerivesMissingTextureAndContourFromTheMask) {
  ScratchDir dir;
  Project p = twoPartProject();
  const Image wantTexture = p.part(Part::Body).texture;
  const Contour wantContour = p.part(Part::Body).contour;
  p.part(Part::Body).texture = Image{};
  p.part(Part::Body).contour.clear();
  writeSegmentationOutputs(p, dir.path());
  EXPECT_EQ(seg::decodePng(seg::readFileBytes(dir / "body_texture.png"), "t"), wantTexture);
  json c = json::parse(test::readText(dir / "contours.json"));
  EXPECT_EQ(c["parts"]["body"].size(), wantContour.size());
}

TEST(SegmentationOutputs, NothingSegmentedGivesEmptyContours) {
  ScratchDir dir;
  Project p;
  p.photo = Image(4, 4, 3);
  writeSegmentationOutputs(p, dir / "a" / "b");
  EXPECT_EQ(listDir(dir / "a" / "b"), std::set<std::string>{"contours.json"});
  json c = json::parse(test::readText(dir / "a" / "b" / "contours.json"));
  EXPECT_EQ(c, json::parse(R"({"parts": {}})"));
}

TEST(SegmentationOutputs, OverwritesEarlierOutputs) {
  ScratchDir dir;
  writeSegmentationOutputs(twoPartProject(), dir.path());
  Project p = twoPartProject();
  p.part(Part::Body).mask = Mask(test::k_photoW, test::k_photoH, 255);
  p.part(Part::Body).contour = traceOuterContour(p.part(Part::Body).mask);
  writeSegmentationOutputs(p, dir.path());
  EXPECT_EQ(seg::decodeMask(seg::readFileBytes(dir / "body_mask.png"), "m"), p.part(Part::Body).mask);
  EXPECT_EQ(listDir(dir.path()).size(), 5u);
}

TEST(SegmentationOutputs, UnwritableLocationIsCantCreateAndLeavesNothing) {
  ScratchDir dir;
  test::writeText(dir / "file", "keep");
  for (auto target : {dir / "file" / "out", dir / "file" / "a" / "b", dir / "file"}) {
    SCOPED_TRACE(target.string());
    try {
      writeSegmentationOutputs(twoPartProject(), target);
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::CantCreate) << e.what();
      const std::string msg = e.what();
      EXPECT_NE(msg.find(target.string()), std::string::npos) << msg;
      EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
    }
    EXPECT_EQ(listDir(dir.path()), std::set<std::string>{"file"});
    EXPECT_EQ(test::readText(dir / "file"), "keep");
  }
}

// A write that fails after some outputs were written (the small mask PNGs fit under the file-size limit, the noisy
// texture does not): the files already written, and the folder this call created, are removed again.
Project noisyTextureProject() {
  Project p = twoPartProject();
  p.photo = Image(64, 64, 3);
  std::uint32_t state = 1;
  for (auto& v : p.photo.pixels) v = static_cast<std::uint8_t>((state = state * 1664525u + 1013904223u) >> 24);
  for (Part part : kAllParts) p.part(part) = PartState{};
  p.part(Part::Body).mask = Mask(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 8; x < 60; ++x) p.part(Part::Body).mask.set(x, y, true);
  return p;  // texture and contour derived at write time; the texture PNG is ~10 KB of noise
}

TEST(SegmentationOutputs, FailedWriteRemovesWhatThisCallWrote) {
  ScratchDir dir;
  const Project p = noisyTextureProject();
  const auto out = dir / "out";
  int rc = test::runWithFileSizeLimit(4096, [&] {
    try {
      writeSegmentationOutputs(p, out);
      return 1;
    } catch (const Error& e) {
      return e.code() == ExitCode::IoErr ? 0 : 2;
    }
  });
  EXPECT_EQ(rc, 0);
  EXPECT_TRUE(listDir(dir.path()).empty());  // "out" was created by the call, so it goes too

  // Into an existing folder: other files there are left alone, ours are removed.
  std::filesystem::create_directory(out);
  test::writeText(out / "notes.txt", "mine");
  rc = test::runWithFileSizeLimit(4096, [&] {
    try {
      writeSegmentationOutputs(p, out);
      return 1;
    } catch (const Error& e) {
      return e.code() == ExitCode::IoErr ? 0 : 2;
    }
  });
  EXPECT_EQ(rc, 0);
  EXPECT_EQ(listDir(out), std::set<std::string>{"notes.txt"});
}

TEST(SegmentationOutputs, InconsistentProjectIsRefusedBeforeWriting) {
  ScratchDir dir;
  Project p = twoPartProject();
  p.part(Part::Pectoral).mask = Mask(3, 3);
  EXPECT_THROW(writeSegmentationOutputs(p, dir / "out"), Error);
  EXPECT_TRUE(listDir(dir.path()).empty());
}

}  // namespace
}  // namespace fish::io
