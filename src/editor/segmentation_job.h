#pragma once
// Runs GrabCut (seg::segmentProjectPart) off the UI thread. The job works on its own copy of the Project, so the
// UI keeps drawing the document while it runs; the UI polls takeFinished() once per frame and applies the result
// on the UI thread as one undoable command (Document::setSegmentation). Cancel is an atomic flag polled by GrabCut
// between iterations.
#include <atomic>
#include <cstdint>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "editor/commands.h"
#include "editor/document.h"
#include "geom/error.h"
#include "geom/project.h"

namespace fish::editor {

struct JobOutcome {
  std::string label;                        // "Segment body", "Segment all"
  std::uint64_t startRevision = 0;          // Document::revision() the job started from
  std::vector<SegmentationResult> results;  // one per part, in the order segmented; empty unless ok
  bool ok = false;
  ExitCode code = ExitCode::Ok;             // Cancelled when cancelled, the fish::Error's code otherwise
  std::string message;                      // error message, or a summary when ok
  double seconds = 0.0;
};

class SegmentationJob {
 public:
  SegmentationJob() = default;
  ~SegmentationJob();  // cancels and joins a running job
  SegmentationJob(const SegmentationJob&) = delete;
  SegmentationJob& operator=(const SegmentationJob&) = delete;

  // Starts segmenting `parts` of a copy of `project`, in order; each part sees the masks of the ones before it
  // (so parts stay disjoint). Returns false (and starts nothing) when a job is already running or `parts` is
  // empty.
  bool start(const Project& project, std::vector<Part> parts, std::uint64_t documentRevision, std::string label);

  bool busy() const { return m_thread.joinable(); }  // started and not yet taken
  bool finished() const { return m_done.load(std::memory_order_acquire); }
  float progress() const { return m_progress.load(std::memory_order_relaxed); }  // 0..1 over all parts
  // Part being segmented now and its position (for "Segmenting dorsal (2/3)").
  Part currentPart() const { return static_cast<Part>(m_current.load(std::memory_order_relaxed)); }
  int currentIndex() const { return m_index.load(std::memory_order_relaxed); }
  int partCount() const { return m_count; }
  const std::string& label() const { return m_label; }
  void cancel() { m_cancel.store(true, std::memory_order_relaxed); }
  bool cancelRequested() const { return m_cancel.load(std::memory_order_relaxed); }

  // The outcome once the job has finished (then the job is idle again); nullopt while running or when idle.
  std::optional<JobOutcome> takeFinished();
  // Blocks until the running job finishes and returns its outcome; nullopt when idle.
  std::optional<JobOutcome> wait();

 private:
  void run(Project project, std::vector<Part> parts);

  std::thread m_thread;
  std::atomic<bool> m_cancel{false};
  std::atomic<bool> m_done{false};
  std::atomic<float> m_progress{0.0f};
  std::atomic<int> m_current{0};
  std::atomic<int> m_index{0};
  int m_count = 0;
  std::string m_label;
  JobOutcome m_outcome;  // written by the worker before m_done, read by the UI thread after joining
};

// What applying a finished job did, for the status bar.
struct ApplyReport {
  bool applied = false;  // the results are now in the document as one undo step
  bool error = false;    // the message is an error (the document is unchanged)
  std::string message;
};

// Applies a finished job on the UI thread: a successful outcome becomes one SetSegmentationCommand, unless the
// document changed since the job started (then the stale result is dropped). A failed or cancelled job leaves the
// document unchanged.
ApplyReport applyOutcome(Document& document, JobOutcome outcome);

// Starts segmenting `parts` of the document's project (GrabCut iterations from the project). "Segment all" passes
// every part with marks, in part order (see partsWithMarks).
bool startSegmentation(SegmentationJob& job, const Document& document, std::vector<Part> parts, std::string label);
// Parts with marks, in part order.
std::vector<Part> partsWithMarks(const Project& project);

}  // namespace fish::editor
