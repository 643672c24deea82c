#include "editor/segmentation_job.h"

#include <chrono>
#include <cstdio>
#include <exception>
#include <utility>

#include "seg/grabcut.h"

namespace fish::editor {

SegmentationJob::~SegmentationJob() {
  if (m_thread.joinable()) {
    cancel();
    m_thread.join();
  }
}

bool SegmentationJob::start(const Project& project, std::vector<Part> parts, std::uint64_t documentRevision,
                            std::string label) {
  if (m_thread.joinable() || parts.empty()) return false;
  m_cancel.store(false);
  m_done.store(false);
  m_progress.store(0.0f);
  m_current.store(partIndex(parts.front()));
  m_index.store(0);
  m_count = static_cast<int>(parts.size());
  m_label = label;
  m_outcome = JobOutcome{};
  m_outcome.label = std::move(label);
  m_outcome.startRevision = documentRevision;
  // The copy is made here, on the UI thread, so the worker never touches the document.
  m_thread = std::thread(&SegmentationJob::run, this, project, std::move(parts));
  return true;
}

void SegmentationJob::run(Project project, std::vector<Part> parts) {
  const auto t0 = std::chrono::steady_clock::now();
  seg::GrabCutOptions options;
  options.iterations = project.segmentation.iterations;
  const float n = static_cast<float>(parts.size());
  try {
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const Part p = parts[i];
      m_current.store(partIndex(p));
      m_index.store(static_cast<int>(i));
      const auto progress = [this, i, n](float f) { m_progress.store((static_cast<float>(i) + f) / n); };
      try {
        seg::segmentProjectPart(project, p, options, &m_cancel, progress);
      } catch (const Error& e) {
        // Name the part when several are segmented, so "Segment all" says which one failed.
        if (parts.size() > 1 && e.code() != ExitCode::Cancelled)
          throw Error(e.code(), std::string(partName(p)) + ": " + e.what());
        throw;
      }
      PartState& s = project.part(p);
      m_outcome.results.push_back(SegmentationResult{p, std::move(s.mask), std::move(s.contour),
                                                     std::move(s.texture)});
      // Later parts must still see this one as occupied; the moved-from mask would hide it.
      s.mask = m_outcome.results.back().mask;
      if (m_cancel.load()) throw Error(ExitCode::Cancelled, "segmentation cancelled");
    }
    m_outcome.ok = true;
    m_outcome.code = ExitCode::Ok;
  } catch (const Error& e) {
    m_outcome.ok = false;
    m_outcome.code = e.code();
    m_outcome.message = e.code() == ExitCode::Cancelled ? "Segmentation cancelled" : e.what();
  } catch (const std::exception& e) {
    m_outcome.ok = false;
    m_outcome.code = ExitCode::Software;
    m_outcome.message = std::string("segmentation failed: ") + e.what();
  }
  if (!m_outcome.ok) m_outcome.results.clear();
  m_outcome.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  m_progress.store(1.0f);
  m_done.store(true, std::memory_order_release);
}

std::optional<JobOutcome> SegmentationJob::takeFinished() {
  if (!m_thread.joinable() || !m_done.load(std::memory_order_acquire)) return std::nullopt;
  m_thread.join();
  return std::exchange(m_outcome, JobOutcome{});
}

std::optional<JobOutcome> SegmentationJob::wait() {
  if (!m_thread.joinable()) return std::nullopt;
  m_thread.join();
  return std::exchange(m_outcome, JobOutcome{});
}

}  // namespace fish::editor

namespace fish::editor {

ApplyReport applyOutcome(Document& document, JobOutcome outcome) {
  ApplyReport r;
  if (!outcome.ok) {
    r.error = outcome.code != ExitCode::Cancelled;
    r.message = outcome.message;
    return r;
  }
  if (outcome.startRevision != document.revision()) {
    r.error = true;
    r.message = outcome.label + ": the document changed while segmenting; result discarded";
    return r;
  }
  std::string summary = outcome.label + ":";
  for (const SegmentationResult& s : outcome.results)
    summary += " " + std::string(partName(s.part)) + " " + std::to_string(s.mask.area()) + " px";
  char secs[32];
  std::snprintf(secs, sizeof secs, " (%.2f s)", outcome.seconds);
  summary += secs;
  try {
    document.setSegmentation(std::move(outcome.results), outcome.label);
  } catch (const Error& e) {
    r.error = true;
    r.message = e.what();
    return r;
  }
  r.applied = true;
  r.message = summary;
  return r;
}

bool startSegmentation(SegmentationJob& job, const Document& document, std::vector<Part> parts, std::string label) {
  if (!document.hasPhoto()) return false;
  return job.start(document.project(), std::move(parts), document.revision(), std::move(label));
}

std::vector<Part> partsWithMarks(const Project& project) {
  std::vector<Part> out;
  for (Part p : kAllParts)
    if (project.part(p).hasMarks()) out.push_back(p);
  return out;
}

}  // namespace fish::editor
