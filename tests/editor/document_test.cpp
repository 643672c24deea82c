// Pure Document / command tests: no GL, no ImGui.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "editor/commands.h"
#include "editor/document.h"
#include "editor/segmentation_job.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "geom/section_edit.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "seg/image_io.h"
#include "support/test_images.h"
#include "support/test_support.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;

const fs::path kSample = fs::path(FISH_SOURCE_DIR) / "data" / "sample";

// A document on a synthetic photo (a bright disc on a dark background), without touching files.
Project syntheticProject(int w = 64, int h = 48) {
  Project p;
  p.photoPath = "synthetic.png";
  p.photo = Image(w, h, 3, 20);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int dx = x - w / 2, dy = y - h / 2;
      if (dx * dx + dy * dy < (h / 3) * (h / 3)) {
        std::uint8_t* px = p.photo.at(x, y);
        px[0] = 230;
        px[1] = 200;
        px[2] = 60;
      }
    }
  return p;
}

void newDocument(Document& d, Project p = syntheticProject()) {
  d.execute(std::make_unique<ReplaceProjectCommand>(std::move(p), fs::path{}, "New"));
}

Stroke line(StrokeKind k, glm::vec2 a, glm::vec2 b, float r = 2.0f) { return Stroke{k, r, {a, b}}; }

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "editor" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(Document, AddStrokeIsOneUndoStep) {
  Document d;
  newDocument(d);
  const std::uint64_t labels0 = d.labelsRevision(Part::Dorsal);
  const std::uint64_t masks0 = d.masksRevision();
  const std::uint64_t photo0 = d.photoRevision();
  const Stroke s = line(StrokeKind::Foreground, {10, 10}, {30, 20});
  ASSERT_TRUE(d.addStroke(Part::Dorsal, s));
  ASSERT_EQ(d.project().part(Part::Dorsal).strokes.size(), 1u);
  EXPECT_EQ(d.project().part(Part::Dorsal).strokes[0], s);
  EXPECT_TRUE(d.project().part(Part::Body).strokes.empty());
  // Only the dorsal marks changed: the canvas re-uploads that label map and nothing else.
  EXPECT_GT(d.labelsRevision(Part::Dorsal), labels0);
  EXPECT_EQ(d.masksRevision(), masks0);
  EXPECT_EQ(d.photoRevision(), photo0);
  EXPECT_EQ(d.labelsRevision(Part::Body), 1u);  // bumped once by "New" only
  EXPECT_EQ(d.undoLabel(), "Foreground stroke (dorsal)");

  ASSERT_TRUE(d.undo());
  EXPECT_TRUE(d.project().part(Part::Dorsal).strokes.empty());
  EXPECT_EQ(d.redoLabel(), "Foreground stroke (dorsal)");
  ASSERT_TRUE(d.redo());
  ASSERT_EQ(d.project().part(Part::Dorsal).strokes.size(), 1u);
  EXPECT_EQ(d.project().part(Part::Dorsal).strokes[0], s);
}

TEST(Document, RejectsStrokesWithoutPhotoOrGeometry) {
  Document d;
  EXPECT_FALSE(d.addStroke(Part::Body, line(StrokeKind::Foreground, {1, 1}, {2, 2})));
  EXPECT_FALSE(d.canUndo());
  newDocument(d);
  const std::size_t n = d.undoCount();
  EXPECT_FALSE(d.addStroke(Part::Body, Stroke{StrokeKind::Foreground, 0.0f, {{1, 1}}}));
  EXPECT_FALSE(d.addStroke(Part::Body, Stroke{StrokeKind::Foreground, 2.0f, {}}));
  EXPECT_FALSE(d.addStroke(Part::Body, Stroke{StrokeKind::Foreground, 2.0f, {{NAN, 1.0f}}}));
  EXPECT_EQ(d.undoCount(), n);
}

TEST(Document, ClearMarksAndUndo) {
  Document d;
  newDocument(d);
  EXPECT_FALSE(d.clearMarks(Part::Body));  // nothing to clear: no command
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {20, 20}, {40, 24}));
  d.addStroke(Part::Body, line(StrokeKind::Background, {2, 2}, {60, 2}));
  const Project before = d.project();
  ASSERT_TRUE(d.clearMarks(Part::Body));
  EXPECT_FALSE(d.project().part(Part::Body).hasMarks());
  EXPECT_EQ(d.project().labels(Part::Body).count(Label::Unmarked), 64u * 48u);
  d.undo();
  EXPECT_EQ(d.project(), before);
}

TEST(Document, NewCommandClearsRedo) {
  Document d;
  newDocument(d);
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {20, 20}, {40, 24}));
  d.undo();
  ASSERT_TRUE(d.canRedo());
  d.addStroke(Part::Body, line(StrokeKind::Background, {1, 1}, {5, 5}));
  EXPECT_FALSE(d.canRedo());
  EXPECT_EQ(d.project().part(Part::Body).strokes.size(), 1u);
}

TEST(Document, IterationsCommand) {
  Document d;
  newDocument(d);
  EXPECT_EQ(d.project().segmentation.iterations, 5);
  EXPECT_FALSE(d.setIterations(5));  // unchanged: no command
  ASSERT_TRUE(d.setIterations(12));
  EXPECT_EQ(d.project().segmentation.iterations, 12);
  ASSERT_TRUE(d.setIterations(1000));  // clamped
  EXPECT_EQ(d.project().segmentation.iterations, 100);
  d.undo();
  EXPECT_EQ(d.project().segmentation.iterations, 12);
  d.undo();
  EXPECT_EQ(d.project().segmentation.iterations, 5);
  d.redo();
  EXPECT_EQ(d.project().segmentation.iterations, 12);
}

TEST(Document, SegmentationResultIsUndoable) {
  Document d;
  newDocument(d);
  SegmentationResult r{Part::Caudal, Mask(64, 48), {}, Image(64, 48, 4)};
  r.mask.set(3, 4, true);
  r.contour = {{3, 4}};
  const std::uint64_t masks0 = d.masksRevision();
  d.setSegmentation({r}, "Segment caudal");
  EXPECT_EQ(d.project().part(Part::Caudal).mask, r.mask);
  EXPECT_GT(d.masksRevision(), masks0);
  d.undo();
  EXPECT_FALSE(d.project().part(Part::Caudal).segmented());
  // A result of the wrong size is refused and changes nothing.
  const std::uint64_t rev = d.revision();
  EXPECT_THROW(d.setSegmentation({SegmentationResult{Part::Body, Mask(3, 3), {}, Image(3, 3, 4)}}, "bad"), Error);
  EXPECT_EQ(d.revision(), rev);
}

// Every kind of command, then all undone and all redone: each intermediate Project is reproduced exactly.
TEST(Document, NUndosThenNRedosGiveTheSameProject) {
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  std::vector<Project> states{d.project()};
  auto snap = [&] { states.push_back(d.project()); };
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {100, 120}, {300, 130}, 4.0f));
  snap();
  d.addStroke(Part::Body, line(StrokeKind::Background, {5, 5}, {560, 5}, 3.0f));
  snap();
  d.importScribbleFile(Part::Caudal, kSample / "scribble_caudal.png");
  snap();
  d.addStroke(Part::Caudal, line(StrokeKind::Erase, {500, 100}, {520, 140}, 6.0f));
  snap();
  d.setIterations(7);
  snap();
  const int w = d.project().photo.width, h = d.project().photo.height;
  SegmentationResult r{Part::Body, Mask(w, h), {}, Image(w, h, 4)};
  for (int x = 100; x < 200; ++x) r.mask.set(x, 120, true);
  r.contour = traceOuterContour(r.mask);
  d.setSegmentation({r}, "Segment body");
  snap();
  d.clearMarks(Part::Body);
  snap();
  d.openPhotoFile(kSample / "fish_mask.png");  // a different photo: replaces everything
  snap();

  const std::size_t n = states.size() - 1;
  ASSERT_EQ(d.undoCount(), n + 1);  // + the first "Open photo"
  for (std::size_t i = n; i-- > 0;) {
    ASSERT_TRUE(d.undo());
    ASSERT_EQ(d.project(), states[i]) << "after undo to state " << i;
  }
  for (std::size_t i = 1; i <= n; ++i) {
    ASSERT_TRUE(d.redo());
    ASSERT_EQ(d.project(), states[i]) << "after redo to state " << i;
  }
  EXPECT_FALSE(d.canRedo());
}

TEST(Document, HistoryMemoryIsBounded) {
  const std::size_t budget = 64 * 1024;
  Document d(budget);
  newDocument(d);  // ~9 KiB photo
  Stroke s{StrokeKind::Foreground, 2.0f, {}};
  for (int i = 0; i < 200; ++i) s.points.push_back({static_cast<float>(i % 60), 10.0f});  // ~1.6 KiB per stroke
  for (int i = 0; i < 200; ++i) d.addStroke(Part::Body, s);
  EXPECT_EQ(d.project().part(Part::Body).strokes.size(), 200u);
  EXPECT_LE(d.historyBytes(), budget);
  EXPECT_LT(d.undoCount(), 200u);
  EXPECT_GT(d.undoCount(), 10u);
  // The remaining steps still undo in order; the dropped ones stay applied.
  const std::size_t kept = d.undoCount();
  while (d.undo()) {
  }
  EXPECT_EQ(d.project().part(Part::Body).strokes.size(), 200u - kept);
  EXPECT_TRUE(d.modified());  // the state the history began with is gone
  // One command larger than the whole budget is still kept (so the last step can always be undone).
  Document small(16);
  newDocument(small);
  EXPECT_EQ(small.undoCount(), 1u);
  small.addStroke(Part::Body, s);
  EXPECT_EQ(small.undoCount(), 1u);
  small.undo();
  EXPECT_TRUE(small.project().part(Part::Body).strokes.empty());
}

TEST(Document, ModifiedFollowsSaveAndUndo) {
  const fs::path dir = tempDir("modified");
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  EXPECT_FALSE(d.modified());
  EXPECT_EQ(d.displayName(), "photo.png");
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {100, 120}, {300, 130}));
  EXPECT_TRUE(d.modified());
  d.undo();
  EXPECT_FALSE(d.modified());
  d.redo();
  EXPECT_TRUE(d.modified());
  d.saveProjectFile(dir / "a.fishproj");
  EXPECT_FALSE(d.modified());
  EXPECT_EQ(d.filePath(), dir / "a.fishproj");
  EXPECT_EQ(d.displayName(), "a.fishproj");

  Document e;
  e.openFile(dir / "a.fishproj");
  EXPECT_EQ(e.project(), d.project());
  EXPECT_FALSE(e.modified());
  EXPECT_EQ(e.filePath(), dir / "a.fishproj");
}

TEST(Document, BadInputLeavesDocumentUnchanged) {
  const fs::path dir = tempDir("bad_input");
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {100, 120}, {300, 130}));
  const Project before = d.project();
  const std::uint64_t rev = d.revision();
  const std::size_t undo = d.undoCount();

  auto expectCode = [&](auto&& f, ExitCode code) {
    try {
      f();
      ADD_FAILURE() << "no error";
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), code) << e.what();
      EXPECT_FALSE(std::string(e.what()).empty());
    }
    EXPECT_EQ(d.project(), before);
    EXPECT_EQ(d.revision(), rev);
    EXPECT_EQ(d.undoCount(), undo);
  };
  expectCode([&] { d.openPhotoFile(dir / "missing.png"); }, ExitCode::NoInput);
  {
    std::ofstream(dir / "empty.png").flush();
    expectCode([&] { d.openPhotoFile(dir / "empty.png"); }, ExitCode::DataErr);
  }
  {
    std::ofstream(dir / "text.png") << "this is not an image";
    expectCode([&] { d.openPhotoFile(dir / "text.png"); }, ExitCode::DataErr);
    expectCode([&] { d.openProjectFile(dir / "text.png"); }, ExitCode::DataErr);
  }
  // A scribble of another size.
  {
    const std::vector<std::uint8_t> png = seg::encodeScribble(LabelMap(10, 10));
    std::ofstream(dir / "small.png", std::ios::binary).write(reinterpret_cast<const char*>(png.data()), png.size());
    expectCode([&] { d.importScribbleFile(Part::Body, dir / "small.png"); }, ExitCode::DataErr);
  }
  // Saving into a folder that does not exist.
  expectCode([&] { d.saveProjectFile(dir / "no" / "such" / "dir" / "x.fishproj"); }, ExitCode::CantCreate);
  EXPECT_TRUE(d.filePath().empty());
}

TEST(Document, ExportThenImportScribbleRoundTrips) {
  const fs::path dir = tempDir("scribble");
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  d.addStroke(Part::Anal, line(StrokeKind::Foreground, {300, 200}, {340, 210}, 3.0f));
  d.addStroke(Part::Anal, line(StrokeKind::Background, {300, 240}, {340, 240}, 3.0f));
  const LabelMap labels = d.project().labels(Part::Anal);
  d.exportScribbleFile(Part::Anal, dir / "anal.png");
  d.importScribbleFile(Part::Pelvic, dir / "anal.png");
  EXPECT_EQ(d.project().labels(Part::Pelvic), labels);
  EXPECT_TRUE(d.project().part(Part::Pelvic).strokes.empty());
  d.undo();
  EXPECT_FALSE(d.project().part(Part::Pelvic).hasMarks());
}

// The editor opens photos and imports scribbles through the same decoder as the command line, so a rotated JPEG
// is shown as displayed and takes scribbles in that frame (issue 8): checked here on the Document itself.
TEST(Document, RotatedJpegOpensAsDisplayedAndTakesDisplayedScribbles) {
  const fs::path dir = tempDir("exif");
  const Image stored = test::asymmetricPicture(30, 20);
  const std::string plain = test::encodeJpeg(stored);
  test::writeBytes(dir / "plain.jpg", plain);
  test::writeBytes(dir / "rotated.jpg", test::withExifOrientation(plain, 6));
  Document d;
  d.openPhotoFile(dir / "plain.jpg");
  const Image storedDecoded = d.project().photo;
  d.openPhotoFile(dir / "rotated.jpg");
  EXPECT_EQ(d.project().photo, test::displayedImage(storedDecoded, 6));
  LabelMap shown(20, 30);
  shown.set(3, 25, Label::Foreground);
  auto writeScribble = [](const fs::path& path, const LabelMap& l) {
    const std::vector<std::uint8_t> png = seg::encodeScribble(l);
    test::writeBytes(path, std::string(png.begin(), png.end()));
  };
  writeScribble(dir / "shown.png", shown);
  d.importScribbleFile(Part::Body, dir / "shown.png");
  EXPECT_EQ(d.project().labels(Part::Body), shown);
  LabelMap sensor(30, 20);
  writeScribble(dir / "sensor.png", sensor);
  test::expectError([&] { d.importScribbleFile(Part::Dorsal, dir / "sensor.png"); }, ExitCode::DataErr,
                    "scribble is 30x20 but the photo is 20x30 as displayed");
  EXPECT_FALSE(d.project().part(Part::Dorsal).hasMarks());
}

// --- the GrabCut job runner (real GrabCut on the bundled sample; no UI)

TEST(SegmentationJob, SegmentsOffThreadAndAppliesAsOneUndoStep) {
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  d.importScribbleFile(Part::Body, kSample / "scribble_body.png");
  SegmentationJob job;
  ASSERT_TRUE(startSegmentation(job, d, {Part::Body}, "Segment body"));
  EXPECT_TRUE(job.busy());
  EXPECT_FALSE(startSegmentation(job, d, {Part::Body}, "again"));  // one job at a time
  std::optional<JobOutcome> out = job.wait();
  ASSERT_TRUE(out.has_value());
  EXPECT_FALSE(job.busy());
  ASSERT_TRUE(out->ok) << out->message;
  const std::size_t undo = d.undoCount();
  const ApplyReport r = applyOutcome(d, std::move(*out));
  EXPECT_TRUE(r.applied) << r.message;
  EXPECT_FALSE(r.error);
  EXPECT_EQ(d.undoCount(), undo + 1);
  const PartState& body = d.project().part(Part::Body);
  EXPECT_GT(body.mask.area(), 10000u);
  EXPECT_FALSE(body.contour.empty());
  EXPECT_EQ(body.texture.channels, 4);
  d.undo();
  EXPECT_FALSE(d.project().part(Part::Body).segmented());
}

TEST(SegmentationJob, SegmentAllKeepsPartsDisjoint) {
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  for (const char* name : {"body", "caudal", "anal", "pelvic"})
    d.importScribbleFile(*parsePart(name), kSample / (std::string("scribble_") + name + ".png"));
  const std::vector<Part> parts = partsWithMarks(d.project());
  ASSERT_EQ(parts, (std::vector<Part>{Part::Body, Part::Caudal, Part::Anal, Part::Pelvic}));
  SegmentationJob job;
  ASSERT_TRUE(startSegmentation(job, d, parts, "Segment all"));
  const ApplyReport r = applyOutcome(d, *job.wait());
  ASSERT_TRUE(r.applied) << r.message;
  const Project& p = d.project();
  for (Part a : parts) {
    EXPECT_GT(p.part(a).mask.area(), 0u) << partName(a);
    for (Part b : parts) {
      if (partIndex(b) <= partIndex(a)) continue;
      for (std::size_t i = 0; i < p.part(a).mask.data.size(); ++i)
        ASSERT_FALSE(p.part(a).mask.data[i] && p.part(b).mask.data[i]) << partName(a) << " & " << partName(b);
    }
  }
  d.undo();  // the whole "Segment all" is one step
  for (Part a : parts) EXPECT_FALSE(d.project().part(a).segmented());
}

TEST(SegmentationJob, ErrorsAndCancelLeaveDocumentUnchanged) {
  Document d;
  d.openPhotoFile(kSample / "photo.png");
  d.addStroke(Part::Dorsal, line(StrokeKind::Background, {5, 5}, {50, 5}));  // background only: no foreground
  const Project before = d.project();
  SegmentationJob job;
  ASSERT_TRUE(startSegmentation(job, d, {Part::Dorsal}, "Segment dorsal"));
  ApplyReport r = applyOutcome(d, *job.wait());
  EXPECT_FALSE(r.applied);
  EXPECT_TRUE(r.error);
  EXPECT_FALSE(r.message.empty());
  EXPECT_EQ(d.project(), before);

  d.importScribbleFile(Part::Body, kSample / "scribble_body.png");
  const Project before2 = d.project();
  ASSERT_TRUE(startSegmentation(job, d, {Part::Body}, "Segment body"));
  job.cancel();  // polled between GrabCut iterations and after each part
  std::optional<JobOutcome> out = job.wait();
  EXPECT_FALSE(out->ok);
  EXPECT_EQ(out->code, ExitCode::Cancelled);
  r = applyOutcome(d, std::move(*out));
  EXPECT_FALSE(r.applied);
  EXPECT_FALSE(r.error);  // cancelling is not an error
  EXPECT_EQ(d.project(), before2);

  // A result computed from marks that changed meanwhile is dropped.
  ASSERT_TRUE(startSegmentation(job, d, {Part::Body}, "Segment body"));
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {200, 120}, {210, 120}));
  const Project before3 = d.project();
  r = applyOutcome(d, *job.wait());
  EXPECT_FALSE(r.applied);
  EXPECT_TRUE(r.error);
  EXPECT_EQ(d.project(), before3);
}

// --- model stage

// A segmented synthetic fish: an elliptical body (200x120 photo, centre (100, 66), radii 70 x 24) with a dorsal fin
// (a trapezoid standing on the body's back), masks, contours and RGBA textures as GrabCut would leave them.
Project segmentedFishProject() {
  constexpr int w = 200, h = 120;
  Project p;
  p.photoPath = "synthetic_fish.png";
  p.photo = Image(w, h, 3, 30);
  auto setPart = [&](Part part, auto inside) {
    PartState& s = p.part(part);
    s.mask = Mask(w, h);
    s.texture = Image(w, h, 4, 0);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (inside(x, y)) {
          s.mask.set(x, y, true);
          std::uint8_t* t = s.texture.at(x, y);
          t[0] = static_cast<std::uint8_t>(x);
          t[1] = static_cast<std::uint8_t>(y * 2);
          t[2] = part == Part::Body ? 200 : 60;
          t[3] = 255;
        }
    s.contour = traceOuterContour(s.mask);
  };
  setPart(Part::Body, [](int x, int y) {
    const double u = (x - 100) / 70.0, v = (y - 66) / 24.0;
    return u * u + v * v <= 1.0;
  });
  setPart(Part::Dorsal, [](int x, int y) {
    if (y < 22 || y > 45) return false;
    const double half = 8.0 + (y - 22) * 0.9;
    return std::abs(x - 95.0) <= half;
  });
  return p;
}

void newFishDocument(Document& d) { newDocument(d, segmentedFishProject()); }

TEST(ModelCommands, BuildModelIsOneUndoStep) {
  Document d;
  newFishDocument(d);
  const std::uint64_t rev0 = d.modelRevision();
  EXPECT_FALSE(d.hasModel());
  d.buildModel();
  ASSERT_TRUE(d.hasModel());
  EXPECT_EQ(d.undoLabel(), "Build 3D model");
  EXPECT_GT(d.modelRevision(), rev0);
  const FishModel built = *d.model();
  EXPECT_EQ(built.sections.size(), static_cast<std::size_t>(d.modelParams().sections));
  ASSERT_EQ(built.fins.size(), 1u);
  EXPECT_EQ(built.fins[0].kind, Part::Dorsal);
  EXPECT_EQ(built, buildModel(d.project(), ModelParams{}));  // the same as the library entry point
  EXPECT_GT(built.fitMeanError, 0.0);
  EXPECT_LT(built.fitMaxError, 2.0);
  ASSERT_TRUE(d.undo());
  EXPECT_FALSE(d.hasModel());
  ASSERT_TRUE(d.redo());
  ASSERT_TRUE(d.hasModel());
  EXPECT_EQ(*d.model(), built);
}

TEST(ModelCommands, ParamsRebuildWhileDepthScaleKeepsSectionEdits) {
  Document d;
  newFishDocument(d);
  d.buildModel();
  ModelParams p = d.modelParams();
  p.sections = 24;
  ASSERT_TRUE(d.setModelParams(p, "Sections"));
  EXPECT_EQ(d.model()->sections.size(), 24u);
  EXPECT_EQ(d.model()->params, p);
  EXPECT_EQ(d.modelParams(), p);
  EXPECT_EQ(d.undoLabel(), "Sections");
  EXPECT_FALSE(d.setModelParams(p));  // unchanged: no command
  // A section edit survives a depth-scale change (applied when lofting) ...
  const BodySection before = d.model()->sections[12];
  ASSERT_TRUE(d.moveSectionPoint(12, 2, before.shape.control[2] + glm::dvec2(0.0, 5.0), true, 0));
  const BodySection edited = d.model()->sections[12];
  EXPECT_NE(edited, before);
  p.depthScale = 1.5;
  ASSERT_TRUE(d.setModelParams(p, "Depth scale"));
  EXPECT_EQ(d.model()->sections[12], edited);
  EXPECT_EQ(d.model()->params.depthScale, 1.5);
  // ... and is discarded by a rebuild of the sections (M), which undo brings back.
  p.sectionPoints = 10;
  ASSERT_TRUE(d.setModelParams(p, "Section points"));
  EXPECT_EQ(d.model()->sections[12].shape.size(), 10);
  ASSERT_TRUE(d.undo());
  EXPECT_EQ(d.model()->sections[12], edited);
  // Spline point counts refit the outlines from the project's contours and keep the fin settings.
  FinSettings fs;
  fs.along = 4.0;
  ASSERT_TRUE(d.setFinSettings(0, fs));
  p = d.modelParams();
  p.bodySplinePoints = 20;
  ASSERT_TRUE(d.setModelParams(p, "Body spline points"));
  EXPECT_EQ(d.model()->bodyOutline.size(), 20);
  EXPECT_EQ(d.model()->fins[0].settings, fs);
}

TEST(ModelCommands, SectionEditStoresOnlyTheChangedSections) {
  Document d;
  newFishDocument(d);
  d.buildModel();
  const FishModel original = *d.model();
  // What the editor's drag does: many moves on a preview copy, then one commit.
  FishModel preview = original;
  const int k = 20;
  for (int i = 1; i <= 10; ++i)
    moveSectionControlPoint(preview, k, 2, original.sections[k].shape.control[2] + glm::dvec2(0.0, 1.5 * i), true,
                            2);
  const std::size_t undo0 = d.undoCount();
  ASSERT_TRUE(d.commitSectionEdit(preview));
  EXPECT_EQ(d.undoCount(), undo0 + 1);
  EXPECT_EQ(d.undoLabel(), "Drag section point");
  EXPECT_EQ(*d.model(), preview);
  EXPECT_NE(bodyMesh(*d.model()), bodyMesh(original));
  EXPECT_LT(d.historyBytes(), 64u * 1024 + approxBytes(original));  // the drag step is small, not a model copy
  EXPECT_FALSE(d.commitSectionEdit(preview));                        // nothing differs any more
  ASSERT_TRUE(d.undo());
  EXPECT_EQ(*d.model(), original);
  EXPECT_EQ(bodyMesh(*d.model()), bodyMesh(original));
  ASSERT_TRUE(d.redo());
  EXPECT_EQ(*d.model(), preview);
  // A preview of another shape is refused without a change.
  FishModel other = original;
  other.sections.pop_back();
  EXPECT_THROW(d.commitSectionEdit(other), Error);
  EXPECT_EQ(*d.model(), preview);
}

TEST(ModelCommands, NUndosThenNRedosGiveTheSameModel) {
  Document d;
  newFishDocument(d);
  std::vector<std::optional<FishModel>> states{d.model()};
  std::vector<ModelParams> params{d.modelParams()};
  auto snap = [&] {
    states.push_back(d.model());
    params.push_back(d.modelParams());
  };
  d.buildModel();
  snap();
  ModelParams p = d.modelParams();
  p.sections = 30;
  d.setModelParams(p, "Sections");
  snap();
  d.moveSectionPoint(15, 1, d.model()->sections[15].shape.control[1] + glm::dvec2(2.0, 3.0), true, 3);
  snap();
  d.moveSectionPoint(3, 4, d.model()->sections[3].shape.control[4] + glm::dvec2(-1.0, 0.0), false, 0);
  snap();
  FinSettings fs{3.0, -2.0, 20.0, 5.0};
  d.setFinSettings(0, fs);
  snap();
  p.depthScale = 0.7;
  p.tiltDegrees = 2.0;
  d.setModelParams(p, "Tilt");
  snap();
  p.headRight = false;
  d.setModelParams(p, "Head direction");
  snap();

  const std::size_t n = states.size() - 1;
  ASSERT_EQ(d.undoCount(), n + 1);  // + "New"
  for (std::size_t i = n; i-- > 0;) {
    ASSERT_TRUE(d.undo());
    ASSERT_EQ(d.model(), states[i]) << "after undo to state " << i;
    ASSERT_EQ(d.modelParams(), params[i]);
  }
  for (std::size_t i = 1; i <= n; ++i) {
    ASSERT_TRUE(d.redo());
    ASSERT_EQ(d.model(), states[i]) << "after redo to state " << i;
    ASSERT_EQ(d.modelParams(), params[i]);
  }
}

TEST(ModelCommands, BadInputLeavesDocumentUnchanged) {
  Document d;
  newDocument(d);  // a photo, nothing segmented
  EXPECT_THROW(d.buildModel(), Error);
  EXPECT_FALSE(d.hasModel());
  EXPECT_THROW(d.saveModelFile(tempDir("bad_model") / "x.glb"), Error);
  EXPECT_FALSE(fs::exists(tempDir("bad_model") / "x.glb"));
  EXPECT_THROW(d.moveSectionPoint(0, 0, {1, 1}, true, 0), Error);

  newFishDocument(d);
  d.buildModel();
  const FishModel m = *d.model();
  const std::size_t undo = d.undoCount();
  ModelParams bad = d.modelParams();
  bad.sections = 0;
  EXPECT_THROW(d.setModelParams(bad), Error);
  bad = d.modelParams();
  bad.sectionPoints = 1000;
  EXPECT_THROW(d.setModelParams(bad), Error);
  EXPECT_THROW(d.moveSectionPoint(999, 0, {0, 0}, true, 0), Error);
  EXPECT_THROW(d.moveSectionPoint(0, 0, {NAN, 0}, true, 0), Error);
  EXPECT_THROW(d.setFinSettings(5, FinSettings{}), Error);
  EXPECT_THROW(d.setFinSettings(0, FinSettings{NAN, 0, 0, 0}), Error);
  const fs::path dir = tempDir("bad_model_open");
  EXPECT_THROW(d.openModelFile(dir / "missing.glb"), Error);
  {
    std::ofstream(dir / "junk.glb") << "not a glb";
  }
  EXPECT_THROW(d.openModelFile(dir / "junk.glb"), Error);
  EXPECT_EQ(d.undoCount(), undo);
  EXPECT_EQ(*d.model(), m);
}

// The look controls: fin thickness (checked range), the depth profile (re-derives the sections) and the eyes switch
// (keeps the eye, only hides it), each one undo step.
TEST(ModelCommands, ThicknessDepthProfileAndEyes) {
  Document d;
  newFishDocument(d);
  d.buildModel();
  FinSettings thick = d.model()->fins[0].settings;
  thick.thicknessPercent = 3.0;
  ASSERT_TRUE(d.setFinSettings(0, thick));
  EXPECT_EQ(d.model()->fins[0].settings.thicknessPercent, 3.0);
  FinSettings bad = thick;
  bad.thicknessPercent = 20.0;
  EXPECT_THROW(d.setFinSettings(0, bad), Error);
  bad.thicknessPercent = 0.0;
  EXPECT_THROW(d.setFinSettings(0, bad), Error);
  EXPECT_EQ(d.model()->fins[0].settings.thicknessPercent, 3.0);

  ModelParams natural = d.modelParams();
  natural.depthProfile = DepthProfile::Natural;
  const double bTail = d.model()->sections.front().b;
  ASSERT_TRUE(d.setModelParams(natural, "Depth profile"));
  EXPECT_LT(d.model()->sections.front().b, 0.6 * bTail);  // thinner at the tail
  EXPECT_EQ(d.model()->fins[0].settings.thicknessPercent, 3.0);

  FishModel withEye = *d.model();
  withEye.eye = EyeModel{{150, 62}, 4};
  d.setModel(withEye, "Eye");
  ModelParams off = d.modelParams();
  off.eyes = false;
  ASSERT_TRUE(d.setModelParams(off, "Hide eyes"));
  EXPECT_FALSE(d.model()->params.eyes);
  ASSERT_TRUE(d.model()->eye);
  EXPECT_EQ(*d.model()->eye, *withEye.eye);
  EXPECT_EQ(d.model()->sections, withEye.sections);  // nothing else changed
  ASSERT_TRUE(d.undo());
  EXPECT_TRUE(d.model()->params.eyes);
  ASSERT_TRUE(d.undo());
  EXPECT_FALSE(d.model()->eye);

  // The export length (viewer frame) is a scale of the file only: a cross-section dragged by hand stays as it is
  // (rebuilding the sections would lose it), and undo brings the old length back.
  d.moveSectionPoint(10, 2, d.model()->sections[10].shape.control[2] + glm::dvec2(0.0, 4.0), true, 1);
  const std::vector<BodySection> dragged = d.model()->sections;
  ModelParams longer = d.modelParams();
  longer.lengthMetres = 1.25;
  ASSERT_TRUE(d.setModelParams(longer, "Export length"));
  EXPECT_EQ(d.model()->params.lengthMetres, 1.25);
  EXPECT_EQ(d.model()->sections, dragged);
  ASSERT_TRUE(d.undo());
  EXPECT_EQ(d.model()->params.lengthMetres, kDefaultLengthMetres);
  EXPECT_EQ(d.model()->sections, dragged);
}

TEST(ModelCommands, SaveThenOpenModelIsEditable) {
  Document d;
  newFishDocument(d);
  d.buildModel();
  d.moveSectionPoint(10, 2, d.model()->sections[10].shape.control[2] + glm::dvec2(0.0, 4.0), true, 1);
  d.setFinSettings(0, FinSettings{1.0, 2.0, 10.0, -3.0});
  const FishModel saved = *d.model();
  const fs::path path = tempDir("model_roundtrip") / "fish.glb";
  d.saveModelFile(path);
  EXPECT_EQ(d.modelPath(), path);

  Document e;
  e.openFile(path);  // .glb: opened as a model
  ASSERT_TRUE(e.hasModel());
  EXPECT_EQ(*e.model(), saved);
  EXPECT_EQ(e.modelParams(), saved.params);
  EXPECT_EQ(e.modelPath(), path);
  EXPECT_FALSE(e.modified());
  // The canvas photo is the model's textures over grey, photo size.
  EXPECT_EQ(e.project().photo.width, saved.photoWidth);
  EXPECT_EQ(e.project().photo.height, saved.photoHeight);
  EXPECT_EQ(e.project().photo.at(100, 66)[2], 200);  // inside the body: the body texture
  EXPECT_EQ(e.project().photo.at(2, 2)[0], 96);      // outside: grey
  // Editable: a move is one step and undo restores the loaded model.
  ASSERT_TRUE(e.moveSectionPoint(5, 2, e.model()->sections[5].shape.control[2] + glm::dvec2(0.0, 3.0), true, 0));
  ASSERT_TRUE(e.undo());
  EXPECT_EQ(*e.model(), saved);
  // Without the project behind it, a spline refit cannot happen: an error, nothing changed.
  ModelParams p = e.modelParams();
  p.bodySplinePoints += 4;
  EXPECT_THROW(e.setModelParams(p), Error);
  EXPECT_EQ(*e.model(), saved);
  // Undo of "Open model" returns to the empty document.
  ASSERT_TRUE(e.undo());
  EXPECT_FALSE(e.hasModel());
  EXPECT_FALSE(e.hasPhoto());
}

}  // namespace
}  // namespace fish::editor

namespace fish::editor {
namespace {

// The saved files, byte for byte: the project as Save writes it (io::serializeProject) and the model as Save model
// writes it (io::saveModel), or "" without a model.
std::pair<std::string, std::string> savedBytes(const Document& d, const fs::path& dir) {
  std::string model;
  if (d.hasModel()) {
    const fs::path glb = dir / "state.glb";
    io::saveModel(*d.model(), glb);
    model = fish::test::slurp(glb);
  }
  return {io::serializeProject(d.project()), model};
}

// Every kind of edit (strokes, imported marks, iterations, a segmentation, the model build, parameters, section
// drags, fin placement, a replaced model), then all undone and all redone: each step's saved files are byte-identical
// to what they were when that step was first reached, and so is the final document's.
TEST(Document, UndoAllRedoAllGivesByteIdenticalSavedFiles) {
  const fs::path dir = tempDir("undo_bytes");
  Document d;
  newFishDocument(d);
  const std::size_t base = d.undoCount();
  std::vector<std::pair<std::string, std::string>> saved{savedBytes(d, dir)};
  auto snap = [&] { saved.push_back(savedBytes(d, dir)); };
  d.addStroke(Part::Body, line(StrokeKind::Foreground, {100, 120}, {300, 130}, 4.0f));
  snap();
  d.addStroke(Part::Dorsal, line(StrokeKind::Background, {5, 5}, {560, 5}, 3.0f));
  snap();
  d.setIterations(9);
  snap();
  d.buildModel();
  snap();
  ModelParams p = d.modelParams();
  p.sections = 24;
  d.setModelParams(p, "Sections");
  snap();
  d.moveSectionPoint(12, 2, d.model()->sections[12].shape.control[2] + glm::dvec2(1.5, -2.0), true, 2);
  snap();
  d.setFinSettings(0, FinSettings{2.0, 1.0, 15.0, -4.0});
  snap();
  FishModel other = *d.model();
  other.params.depthScale = 0.8;
  d.setModel(other, "Apply blend");
  snap();
  d.clearMarks(Part::Dorsal);
  snap();

  const std::size_t n = saved.size() - 1;
  for (std::size_t i = n; i-- > 0;) {
    ASSERT_TRUE(d.undo());
    ASSERT_EQ(savedBytes(d, dir), saved[i]) << "after undo to state " << i;
  }
  EXPECT_EQ(d.undoCount(), base);
  for (std::size_t i = 1; i <= n; ++i) {
    ASSERT_TRUE(d.redo());
    ASSERT_EQ(savedBytes(d, dir), saved[i]) << "after redo to state " << i;
  }
  EXPECT_FALSE(d.canRedo());
  // And through the real Save: the file equals the bytes recorded at the last step.
  d.saveProjectFile(dir / "final.fishproj");
  EXPECT_EQ(fish::test::slurp(dir / "final.fishproj"), saved.back().first);
}

}  // namespace
}  // namespace fish::editor

namespace fish::editor {
namespace {

// A .fishproj does not hold the model: saving only the project leaves a built or edited model unsaved (the title's
// "*", the quit question and the autosave keep it); Save model clears it; a later model edit sets it again.
TEST(ModelCommands, SavingOnlyTheProjectLeavesTheModelUnsaved) {
  const fs::path dir = tempDir("model_unsaved");
  Document d;
  newFishDocument(d);
  d.saveProjectFile(dir / "fish.fishproj");
  EXPECT_FALSE(d.modified());
  d.buildModel();
  d.saveProjectFile(dir / "fish.fishproj");
  EXPECT_TRUE(d.modelUnsaved());
  EXPECT_TRUE(d.modified());
  d.saveModelFile(dir / "fish.glb");
  EXPECT_FALSE(d.modelUnsaved());
  EXPECT_FALSE(d.modified());
  d.setFinSettings(0, FinSettings{1.0, 0.0, 10.0, 0.0});
  EXPECT_TRUE(d.modelUnsaved());
  d.saveProjectFile(dir / "fish.fishproj");
  EXPECT_TRUE(d.modified()) << "the fin edit is only in memory";
  d.saveModelFile(dir / "fish.glb");
  EXPECT_FALSE(d.modified());
  // Opened from a .glb: nothing unsaved.
  Document e;
  e.openModelFile(dir / "fish.glb");
  EXPECT_FALSE(e.modified());
}

}  // namespace
}  // namespace fish::editor
