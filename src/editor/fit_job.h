#pragma once
// "Fit to photo" off the UI thread: fish::fitBlendToMask (the one fit use case, geom/fit.h) of database models
// against the document's body mask with the GPU objective (gl::GpuSilhouetteObjective), run on a worker thread with
// its OWN headless GL context (gl::createHeadlessContext: the editor's context is current on the
// UI thread and a GL context is current on one thread at a time). Modelled on SegmentationJob: the worker gets
// copies of everything it needs (the canonical models, the target), so the UI may change the database or the
// document meanwhile; the UI polls takeFinished() once per frame.
//
// Progress: the optimiser's IterationCallback publishes (iteration, E) under a mutex after every iteration; the UI
// copies it for the error curve (the paper's Fig. 9) and the progress bar. Cancel is an atomic flag the callback
// reads: it returns false, fitBlendToMask stops after the current iteration and the outcome has cancelled = true with
// what was reached so far.
#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <glm/vec2.hpp>

#include "geom/blend.h"
#include "geom/error.h"
#include "geom/fish_model.h"
#include "geom/image.h"
#include "geom/fit.h"

namespace fish::editor {

struct FitRequest {
  std::vector<std::string> names;       // database names, one per model
  std::vector<CanonicalModel> models;   // copies (the worker owns them)
  Mask target;                          // at the fit resolution (fitTarget)
  glm::ivec2 photoSize{0};              // the body mask's (photo's) size: the placed model's frame
  // method, facing (the document's), chosen models (indices into `models`), eps, step, iterations; the callback is
  // set by the job and photoSize from `photoSize`
  BlendFitOptions options;
  std::uint64_t masksRevision = 0;      // Document::masksRevision() of the mask fitted (Apply refuses a stale fit)
};

struct FitProgress {
  int iteration = 0;                // iterations done
  int maxIterations = 0;            // the method's iteration budget (the fit may stop earlier)
  std::vector<float> errors;        // E per iteration, E(w0) first
  bool running = false;
};

struct FitOutcome {
  bool ok = false;                  // the fit ran (also when cancelled: then result.cancelled)
  ExitCode code = ExitCode::Ok;     // the fish::Error's code when !ok
  std::string message;              // error, or a one-line summary
  std::vector<std::string> names;
  std::uint64_t masksRevision = 0;  // the request's
  BlendFitResult result;
  std::optional<FishModel> model;   // the fitted blend placed on the photo (fish::placeBlend); nullopt when !ok
};

class FitJob {
 public:
  FitJob() = default;
  ~FitJob();  // cancels and joins a running fit
  FitJob(const FitJob&) = delete;
  FitJob& operator=(const FitJob&) = delete;

  // False (nothing started) while a fit runs.
  bool start(FitRequest request);
  bool busy() const { return m_thread.joinable(); }  // started and not yet taken
  bool finished() const { return m_done.load(std::memory_order_acquire); }
  void cancel() { m_cancel.store(true, std::memory_order_relaxed); }
  bool cancelRequested() const { return m_cancel.load(std::memory_order_relaxed); }
  FitProgress progress() const;  // a copy, taken under the mutex

  std::optional<FitOutcome> takeFinished();  // the outcome once finished (the job is idle again)
  std::optional<FitOutcome> wait();          // blocks until the running fit ends; nullopt when idle

 private:
  void run(FitRequest request);

  std::thread m_thread;
  std::atomic<bool> m_cancel{false};
  std::atomic<bool> m_done{false};
  mutable std::mutex m_mutex;  // guards m_progress
  FitProgress m_progress;
  FitOutcome m_outcome;  // written by the worker before m_done, read after joining
};

}  // namespace fish::editor
