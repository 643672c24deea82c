// AutosaveController: when it autosaves (injected clock), when it removes the autosave, recovery at start.
// No GL, no ImGui.
#include "editor/autosave_controller.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>

#include "editor/commands.h"
#include "editor/document.h"
#include "geom/error.h"
#include "io/io_test_model.h"
#include "io/io_test_project.h"
#include "support/test_support.h"

namespace fish::editor {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using Clock = AutosaveController::Clock;

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::path(FISH_BINARY_DIR) / ("test_tmp_" + std::to_string(::getpid())) / "autosave" / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::set<std::string> sessionFiles(const AutosaveController& c) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(c.session().folder())) names.insert(e.path().filename().string());
  return names;
}

void newDocument(Document& d, Project p = io::test::makeFishProject()) {
  d.execute(std::make_unique<ReplaceProjectCommand>(std::move(p), fs::path{}, "New"));
}

Stroke dab(float x) { return Stroke{StrokeKind::Foreground, 3.0f, {{x, 10.0f}, {x + 5, 12.0f}}}; }

const Clock::time_point t0 = Clock::time_point{} + 1000h;
constexpr auto kInline = AutosaveController::Writes::Inline;

TEST(AutosaveController, SavesOnlyWhenModifiedAndTheIntervalHasPassed) {
  io::AutosaveStore store(tempDir("interval"));
  AutosaveController c(store, 60s, t0, kInline);
  ASSERT_TRUE(c.active()) << c.lastError();
  EXPECT_TRUE(c.recoveryOffered().empty());
  Document doc;
  EXPECT_FALSE(c.tick(doc, t0 + 100s));  // no photo: nothing to save
  newDocument(doc);
  ASSERT_TRUE(doc.modified());
  // The interval counts from the last moment there was nothing to save (t0 + 100 s).
  EXPECT_FALSE(c.tick(doc, t0 + 130s));
  EXPECT_FALSE(c.tick(doc, t0 + 159s));
  EXPECT_EQ(c.saveCount(), 0u);
  EXPECT_FALSE(c.hasAutosave());
  EXPECT_TRUE(c.tick(doc, t0 + 160s));
  EXPECT_EQ(c.saveCount(), 1u);
  EXPECT_TRUE(c.hasAutosave());
  EXPECT_EQ(sessionFiles(c), (std::set<std::string>{"lock", "manifest.json", "project-1.fishproj"}));
  // Nothing changed since: no save, however long it waits.
  EXPECT_FALSE(c.tick(doc, t0 + 500s));
  EXPECT_FALSE(c.tick(doc, t0 + 5000s));
  EXPECT_EQ(c.saveCount(), 1u);
  // An edit: saved one interval later, not at once.
  ASSERT_TRUE(doc.addStroke(Part::Dorsal, dab(20)));
  EXPECT_FALSE(c.tick(doc, t0 + 5001s));
  EXPECT_FALSE(c.tick(doc, t0 + 5059s));
  EXPECT_TRUE(c.tick(doc, t0 + 5060s));
  EXPECT_EQ(sessionFiles(c), (std::set<std::string>{"lock", "manifest.json", "project-2.fishproj"}));
  // Edits every frame: one save per interval.
  int saves = 0;
  for (int s = 5061; s <= 5300; ++s) {
    ASSERT_TRUE(doc.addStroke(Part::Dorsal, dab(static_cast<float>(s % 50))));
    saves += c.tick(doc, t0 + std::chrono::seconds(s)) ? 1 : 0;
  }
  EXPECT_EQ(saves, 4);  // at 5120, 5180, 5240, 5300
  // A model is autosaved with the project.
  doc.buildModel();
  EXPECT_TRUE(c.tick(doc, t0 + 5400s));
  EXPECT_EQ(sessionFiles(c),
            (std::set<std::string>{"lock", "manifest.json", "project-7.fishproj", "model-7.glb"}));
  c.setInterval(10s);
  ASSERT_TRUE(doc.addStroke(Part::Body, dab(30)));
  EXPECT_FALSE(c.tick(doc, t0 + 5405s));
  EXPECT_TRUE(c.tick(doc, t0 + 5410s));
}

TEST(AutosaveController, UnmodifiedDocumentsAreNotSavedAndLoseTheirAutosave) {
  const fs::path dir = tempDir("unmodified");
  io::AutosaveStore store(dir / "state");
  AutosaveController c(store, 60s, t0, kInline);
  Document doc;
  newDocument(doc);
  doc.saveProjectFile(dir / "fish.fishproj");
  ASSERT_FALSE(doc.modified());
  EXPECT_FALSE(c.tick(doc, t0 + 1000s));
  EXPECT_FALSE(c.hasAutosave());

  // Modified, autosaved, then undone back to the file: the autosave goes.
  ASSERT_TRUE(doc.addStroke(Part::Body, dab(5)));
  EXPECT_TRUE(c.tick(doc, t0 + 1060s));
  ASSERT_TRUE(doc.undo());
  ASSERT_FALSE(doc.modified());
  EXPECT_FALSE(c.tick(doc, t0 + 1061s));
  EXPECT_FALSE(c.hasAutosave());
  EXPECT_EQ(sessionFiles(c), (std::set<std::string>{"lock"}));

  // Modified, autosaved, then saved by hand: onSaved removes it at once.
  ASSERT_TRUE(doc.redo());
  EXPECT_TRUE(c.tick(doc, t0 + 1200s));
  doc.saveProjectFile(dir / "fish.fishproj");
  c.onSaved(doc);
  EXPECT_FALSE(c.hasAutosave());
  EXPECT_EQ(sessionFiles(c), (std::set<std::string>{"lock"}));

  // Saving only the model leaves the project's edits unsaved: the autosave stays.
  doc.buildModel();
  ASSERT_TRUE(doc.modified());
  EXPECT_TRUE(c.tick(doc, t0 + 1300s));
  doc.saveModelFile(dir / "fish.glb");
  c.onSaved(doc);
  ASSERT_TRUE(doc.modified());
  EXPECT_TRUE(c.hasAutosave());

  // Interval 0: autosave off.
  AutosaveController off(store, 0s, t0, kInline);
  ASSERT_TRUE(doc.addStroke(Part::Body, dab(9)));
  EXPECT_FALSE(off.tick(doc, t0 + 100000s));
  EXPECT_FALSE(off.hasAutosave());
}

TEST(AutosaveController, RecoveryIsOfferedAfterAnExitWithoutCleanExitOnly) {
  const fs::path dir = tempDir("recovery");
  io::AutosaveStore store(dir);
  Document doc;
  newDocument(doc);
  ASSERT_TRUE(doc.addStroke(Part::Pelvic, dab(40)));
  doc.buildModel();
  {
    AutosaveController first(store, 30s, t0, kInline);
    ASSERT_TRUE(first.tick(doc, t0 + 30s));
    // A second instance running at the same time is not offered the first one's autosave.
    AutosaveController second(store, 30s, t0, kInline);
    EXPECT_TRUE(second.recoveryOffered().empty());
  }  // destroyed without onCleanExit: as after a crash

  AutosaveController next(store, 60s, t0, kInline);
  ASSERT_EQ(next.recoveryOffered().size(), 1u);
  const io::Recoverable r = next.recoveryOffered()[0];
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.meta.displayName, doc.displayName());
  EXPECT_TRUE(r.hasModel);
  EXPECT_TRUE(next.recoveryMessages().empty());

  Document recovered;
  recovered.execute(std::make_unique<ReplaceProjectCommand>(recoveredState(next.recover(r)), "Recover autosave"));
  EXPECT_TRUE(recovered.project() == doc.project());
  ASSERT_TRUE(recovered.hasModel());
  EXPECT_TRUE(*recovered.model() == *doc.model());
  EXPECT_EQ(recovered.modelParams(), doc.modelParams());
  EXPECT_TRUE(recovered.modified());
  EXPECT_TRUE(next.recoveryOffered().empty());
  // The recovered set is this process's session now: held, so nobody else offers it; our next autosave replaces
  // it and a clean exit removes it.
  EXPECT_EQ(next.session().id(), r.session);
  {
    AutosaveController other(store, 60s, t0, kInline);
    EXPECT_TRUE(other.recoveryOffered().empty());
  }
  ASSERT_TRUE(recovered.addStroke(Part::Body, dab(1)));
  EXPECT_TRUE(next.tick(recovered, t0 + 60s));
  EXPECT_EQ(sessionFiles(next), (std::set<std::string>{"lock", "manifest.json", "project-2.fishproj", "model-2.glb"}));
  EXPECT_EQ(fish::test::codeOf([&] { store.load(r); }), ExitCode::Unavailable);  // ours while we live
  next.onCleanExit();
  EXPECT_FALSE(next.active());
  EXPECT_FALSE(next.tick(recovered, t0 + 1000s));
  EXPECT_TRUE(store.recoverable().empty());
  EXPECT_TRUE(fs::is_empty(dir / "sessions"));
}

TEST(AutosaveController, BrokenSetsCanBeDiscardedAndFailuresNeverThrow) {
  const fs::path dir = tempDir("failures");
  io::AutosaveStore store(dir);
  fs::create_directories(dir / "sessions" / "1-broken");
  {
    std::ofstream(dir / "sessions" / "1-broken" / "manifest.json") << "garbage";
  }
  AutosaveController c(store, 10s, t0, kInline);
  ASSERT_EQ(c.recoveryOffered().size(), 1u);
  const io::Recoverable broken = c.recoveryOffered()[0];
  EXPECT_NE(broken.error, "");
  EXPECT_EQ(fish::test::codeOf([&] { c.recover(broken); }), ExitCode::DataErr);
  EXPECT_EQ(c.recoveryOffered().size(), 1u);  // still there until the user discards it
  EXPECT_TRUE(fs::exists(dir / "sessions" / "1-broken" / "manifest.json"));
  c.discardOffered(broken);
  EXPECT_TRUE(c.recoveryOffered().empty());
  EXPECT_FALSE(fs::exists(dir / "sessions" / "1-broken"));

  // An autosave that cannot be written: an error to show, no exception, a retry one interval later.
  Document doc;
  newDocument(doc);
  fs::remove_all(c.session().folder());
  EXPECT_FALSE(c.tick(doc, t0 + 10s));
  EXPECT_NE(c.lastError().find("autosave failed"), std::string::npos) << c.lastError();
  EXPECT_FALSE(c.hasAutosave());
  fs::create_directories(c.session().folder());
  EXPECT_FALSE(c.tick(doc, t0 + 15s));  // not every frame
  EXPECT_TRUE(c.tick(doc, t0 + 20s));
  EXPECT_EQ(c.lastError(), "");

  // A store that cannot be created: autosave off, said once, every call harmless.
  std::ofstream(dir / "file") << "x";
  io::AutosaveStore bad(dir / "file" / "state");
  AutosaveController none(bad, 10s, t0, kInline);
  EXPECT_FALSE(none.active());
  EXPECT_NE(none.lastError().find("autosave is off"), std::string::npos) << none.lastError();
  EXPECT_FALSE(none.tick(doc, t0 + 100s));
  none.onSaved(doc);
  none.onCleanExit();
}

TEST(AutosaveController, BackgroundWritesOneAtATime) {
  io::AutosaveStore store(tempDir("background"));
  Document doc;
  newDocument(doc);
  doc.buildModel();
  {
    AutosaveController c(store, 60s, t0);  // Writes::Background
    EXPECT_FALSE(c.tick(doc, t0 + 59s));
    ASSERT_TRUE(c.tick(doc, t0 + 60s));
    EXPECT_TRUE(c.writing());
    // The document goes on changing while the worker writes its copy.
    for (int i = 0; i < 20; ++i) ASSERT_TRUE(doc.addStroke(Part::Anal, dab(static_cast<float>(i))));
    // Past the interval again: a new write starts only once the previous one has been collected (one at a time).
    const bool started = c.tick(doc, t0 + 200s);
    EXPECT_EQ(started, c.saveCount() == 1u);
    c.waitIdle();
    EXPECT_FALSE(c.writing());
    EXPECT_EQ(c.lastError(), "");
    EXPECT_TRUE(c.hasAutosave());
    EXPECT_EQ(c.saveCount(), 1u);
    ASSERT_TRUE(c.tick(doc, t0 + 120s));  // the strokes made meanwhile are still pending
    c.waitIdle();
    EXPECT_EQ(c.saveCount(), 2u);
    EXPECT_FALSE(c.tick(doc, t0 + 500s));
  }  // destroyed without onCleanExit: offered next time
  const std::vector<io::Recoverable> offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  const io::RecoveredDocument back = store.load(offered[0]);
  EXPECT_TRUE(back.project == doc.project());
  ASSERT_TRUE(back.model);
  EXPECT_TRUE(*back.model == *doc.model());
}

TEST(AutosaveController, BackgroundWriteOfTheSnapshotIsConsistent) {
  io::AutosaveStore store(tempDir("snapshot"));
  Document doc;
  newDocument(doc);
  Project atTick;
  {
    AutosaveController c(store, 60s, t0);
    atTick = doc.project();
    ASSERT_TRUE(c.tick(doc, t0 + 60s));
    ASSERT_TRUE(doc.addStroke(Part::Anal, dab(3)));  // after the copy: not in this autosave
    c.waitIdle();
    EXPECT_EQ(c.saveCount(), 1u);
    EXPECT_TRUE(c.hasAutosave());
  }
  const std::vector<io::Recoverable> offered = store.recoverable();
  ASSERT_EQ(offered.size(), 1u);
  EXPECT_TRUE(store.load(offered[0]).project == atTick);
}

}  // namespace
}  // namespace fish::editor
