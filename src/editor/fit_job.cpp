#include "editor/fit_job.h"

#include <cstdio>
#include <exception>
#include <memory>
#include <utility>

#include "editor/blend_model.h"
#include "geom/optimize.h"
#include "gl/context.h"
#include "gl/silhouette_evaluator.h"

namespace fish::editor {

FitJob::~FitJob() {
  if (m_thread.joinable()) {
    cancel();
    m_thread.join();
  }
}

bool FitJob::start(FitRequest request) {
  if (m_thread.joinable()) return false;
  m_cancel.store(false);
  m_done.store(false);
  {
    std::lock_guard lock(m_mutex);
    m_progress = FitProgress{};
    m_progress.maxIterations = fitIterationBudget(request.options);
    m_progress.running = true;
  }
  m_outcome = FitOutcome{};
  m_thread = std::thread(&FitJob::run, this, std::move(request));
  return true;
}

FitProgress FitJob::progress() const {
  std::lock_guard lock(m_mutex);
  return m_progress;
}

void FitJob::run(FitRequest request) {
  FitOutcome out;
  out.names = request.names;
  out.masksRevision = request.masksRevision;
  try {
    std::unique_ptr<gl::Context> context;
    try {
      context = gl::createHeadlessContext();  // current on this thread until it is destroyed here
    } catch (const Error& e) {
      throw Error(ExitCode::Unavailable, std::string("fit: no headless OpenGL 4.5 context: ") + e.what());
    }
    std::vector<const CanonicalModel*> models;
    for (const CanonicalModel& m : request.models) models.push_back(&m);
    BlendFitOptions options = request.options;
    options.photoSize = request.photoSize;
    options.callback = [this](int iteration, double error, std::span<const double>) {
      {
        std::lock_guard lock(m_mutex);
        m_progress.iteration = iteration;
        m_progress.errors.push_back(static_cast<float>(error));
      }
      return !m_cancel.load(std::memory_order_relaxed);
    };
    gl::GpuSilhouetteObjective objective(request.target);
    out.result = fitBlendToMask(models, objective, options);
    out.model = placeBlend(models, out.result.weights, out.result.placement, request.photoSize.x, request.photoSize.y);
    out.ok = true;
    char buf[160];
    std::snprintf(buf, sizeof buf, "Fit (%s)%s: %d iterations, %lld evaluations, E %.0f -> %.0f, IoU %.4f (%.2f s)",
                  std::string(fitMethodName(out.result.method)).c_str(), out.result.cancelled ? " cancelled" : "",
                  out.result.iterations,
                  static_cast<long long>(out.result.evaluations),
                  out.result.errors.empty() ? 0.0 : out.result.errors.front(),
                  out.result.errors.empty() ? 0.0 : out.result.errors.back(), out.result.iou, out.result.seconds);
    out.message = buf;
  } catch (const Error& e) {
    out.ok = false;
    out.code = e.code();
    out.message = e.what();
  } catch (const std::exception& e) {
    out.ok = false;
    out.code = ExitCode::Software;
    out.message = std::string("fit failed: ") + e.what();
  }
  {
    std::lock_guard lock(m_mutex);
    m_progress.running = false;
    if (out.ok) {
      m_progress.iteration = out.result.iterations;
      m_progress.errors.assign(out.result.errors.begin(), out.result.errors.end());
    }
  }
  m_outcome = std::move(out);
  m_done.store(true, std::memory_order_release);
}

std::optional<FitOutcome> FitJob::takeFinished() {
  if (!m_thread.joinable() || !m_done.load(std::memory_order_acquire)) return std::nullopt;
  m_thread.join();
  return std::exchange(m_outcome, FitOutcome{});
}

std::optional<FitOutcome> FitJob::wait() {
  if (!m_thread.joinable()) return std::nullopt;
  m_thread.join();
  return std::exchange(m_outcome, FitOutcome{});
}

}  // namespace fish::editor
