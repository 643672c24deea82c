// The blend fit use case: facing, model pre-selection, moment-initialised placement, weights by either method and
// transform phases, the one-hot guard. See fit.h.
#include "fit.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>
#include <utility>

#include <glm/geometric.hpp>

#include "error.h"
#include "moments.h"

namespace fish {

// ---- CPU objective ----

CpuSilhouetteObjective::CpuSilhouetteObjective(const Mask& target) : m_target(target), m_xor(makeXorTarget(target)) {
  for (std::uint8_t& v : m_target.data) v = v != 0 ? 255 : 0;
}

void CpuSilhouetteObjective::errors(std::span<const std::vector<glm::dvec2>> outlines, std::span<double> out) {
  if (out.size() != outlines.size()) throw Error(ExitCode::Software, "silhouette objective: result size mismatch");
  for (std::size_t i = 0; i < outlines.size(); ++i)
    out[i] = outlines[i].size() < 6 ? static_cast<double>(m_xor.area)
                                     : static_cast<double>(cpuSilhouetteXor(outlines[i], m_xor));
}

Mask CpuSilhouetteObjective::render(const std::vector<glm::dvec2>& outline) {
  if (outline.size() < 6) return Mask(m_target.width, m_target.height);
  return rasterizePolygon(outline, m_target.width, m_target.height);
}

// ---- names ----

std::string_view fitMethodName(FitMethod m) { return m == FitMethod::Paper ? "paper" : "simplex"; }

std::optional<FitMethod> parseFitMethod(std::string_view name) {
  if (name == "paper") return FitMethod::Paper;
  if (name == "simplex") return FitMethod::Simplex;
  return std::nullopt;
}

std::string_view facingName(Facing f) {
  switch (f) {
    case Facing::Auto: return "auto";
    case Facing::Left: return "left";
    case Facing::Right: return "right";
  }
  return "?";
}

std::optional<Facing> parseFacing(std::string_view name) {
  if (name == "auto") return Facing::Auto;
  if (name == "left") return Facing::Left;
  if (name == "right") return Facing::Right;
  return std::nullopt;
}

std::optional<Facing> facingFromCaudal(const Mask& body, const Mask& caudal) {
  if (body.width != caudal.width || body.height != caudal.height) return std::nullopt;
  const ShapeMoments b = maskMoments(body), c = maskMoments(caudal);
  if (!(b.area > 0.0) || !(c.area > 0.0)) return std::nullopt;
  const double along = glm::dot(c.centroid - b.centroid, bodyAxisDirection(b));  // the builder's axis rule
  if (!(std::abs(along) > 1e-9)) return std::nullopt;
  return along < 0.0 ? Facing::Right : Facing::Left;
}

namespace {

constexpr int kTransformLevels = 6;
constexpr int kPollsPerLevel = 8;
constexpr int kCoarseLevels = 2;  // the single models' alignment for the pre-selection
constexpr std::int64_t kFineEvaluations = 600;  // budget of each fine weights phase between transform phases
// Initial steps of the pose q = (dx, dy [fit px], dtilt [degrees], log length factor, log hs factor).
constexpr std::array<double, 5> kPoseSteps = {2.0, 2.0, 1.0, 0.016, 0.032};
constexpr double kMaxLogScale = 0.7;  // |log length factor|, |log hs factor| <= this (a factor of 2)
constexpr double kMinElongation = 1.5;
constexpr double kMaxMomentAspect = 3.0;
// Beyond the topK best alone (moment placement), this many more are aligned before the topK are chosen.
constexpr std::size_t kExtraAligned = 4;
// The one-hot guard aligns this many of the best single models to the finest level and keeps the lowest E.
constexpr std::size_t kGuardSingles = 3;

using Pose = std::array<double, 5>;

int simplexIterations(const BlendFitOptions& o) {
  return o.iterations >= 0 ? o.iterations : SimplexDescentOptions{}.iterations;
}
int paperIterations(const BlendFitOptions& o) { return o.iterations >= 0 ? o.iterations : kPaperIterations; }

// Shared by both facings.
struct Problem {
  const BlendFitOptions& options;
  SilhouetteObjective& objective;
  std::vector<std::size_t> candidates;  // model indices (chosen)
  std::vector<const CanonicalModel*> candidateModels;
  BodyBlendBasis basis;                 // over the candidates
  ShapeMoments target;                  // photo raster frame
  glm::dvec2 scale{1.0};                // fit px per photo px
  double axisDegrees = 0.0;             // the target's principal axis (photo frame), 0 when not used
  double targetMajor = 0.0, targetMinor = 0.0;  // its variances along and across that axis
  std::vector<double> start;            // over the candidates; empty: uniform over the fitted
  std::int64_t evaluations = 0;
  int iteration = 0;                    // running count for the callback (all facings)
  bool cancelled = false;
};

struct FacingOutcome {
  bool headRight = true;
  std::vector<std::size_t> sub;  // indices into candidates, ascending
  std::vector<double> w;         // over sub
  Pose pose{};
  double error = 0.0;
  std::vector<double> errors;
  std::vector<std::int64_t> evaluationsAt;
  int iterations = 0;
  bool oneHotWon = false;
};

// One facing's fit.
class FacingFit {
 public:
  using Recorder = std::function<bool(double, std::span<const double>)>;

  FacingFit(Problem& p, bool headRight, std::size_t modelsCount)
      : P(p), m_headRight(headRight), m_modelsCount(modelsCount) {
    m_baseTilt = headRight ? p.axisDegrees : -p.axisDegrees;  // BodyAxis convention: see BodyPlacement
    m_full.assign(p.candidates.size(), 0.0);
  }

  // The placement (photo frame) of a blended canonical outline with pose q: the moment placement (centroid, area,
  // the target's axis, the height scale that matches the target's ratio of minor to major variance), corrected by q.
  BodyPlacement placement(const std::vector<glm::dvec2>& canon, const Pose& q) const {
    const ShapeMoments mm = polygonMoments(canon);
    return momentPlacement(mm, P.target, m_headRight, m_baseTilt + q[2], momentAspect(mm) * std::exp(q[4]),
                           std::exp(q[3]), glm::dvec2(q[0] / P.scale.x, q[1] / P.scale.y));
  }
  double momentAspect(const ShapeMoments& mm) const {
    if (!(mm.xx > 0.0) || !(mm.yy > 0.0) || !(P.targetMinor > 0.0) || !(P.targetMajor > 0.0)) return 1.0;
    return std::clamp(std::sqrt((P.targetMinor / P.targetMajor) / (mm.yy / mm.xx)), 1.0 / kMaxMomentAspect,
                      kMaxMomentAspect);
  }

  // Placed outline in the fit frame of sub weights w (scattered over the candidates) and pose q.
  void placed(std::span<const double> w, const Pose& q, std::vector<glm::dvec2>& out) {
    std::fill(m_full.begin(), m_full.end(), 0.0);
    for (std::size_t k = 0; k < m_sub.size(); ++k) m_full[m_sub[k]] = w[k];
    blendBodyOutline(P.basis, m_full, /*normalise=*/true, m_canon);
    const BodyPlacement pl = placement(m_canon, q);
    out.clear();
    if (m_canon.empty() || !pl.valid()) return;
    pl.apply(m_canon, out);
    for (glm::dvec2& v : out) v *= P.scale;
  }

  // E of (*ws[k], qs[k]) for every k, in chunks (one objective batch each).
  void evaluate(const std::vector<const std::vector<double>*>& ws, const std::vector<Pose>& qs,
                std::span<double> out) {
    constexpr std::size_t kChunk = 64;
    if (m_outlines.size() < kChunk) m_outlines.resize(kChunk);
    for (std::size_t i0 = 0; i0 < ws.size(); i0 += kChunk) {
      const std::size_t c = std::min(kChunk, ws.size() - i0);
      for (std::size_t k = 0; k < c; ++k) placed(*ws[i0 + k], qs[i0 + k], m_outlines[k]);
      P.objective.errors(std::span<const std::vector<glm::dvec2>>(m_outlines.data(), c), out.subspan(i0, c));
      P.evaluations += static_cast<std::int64_t>(c);
    }
  }
  double evaluateOne(const std::vector<double>& w, const Pose& q) {
    double e = 0.0;
    evaluate({&w}, {q}, std::span<double>(&e, 1));
    return e;
  }

  FacingOutcome run() {
    const BlendFitOptions& o = P.options;
    FacingOutcome r;
    r.headRight = m_headRight;
    const std::size_t n = P.candidates.size();
    const bool optimise = o.iterations != 0;

    // Every candidate alone with the moment placement. With more than topK of them, the best topK + kExtraAligned
    // are aligned by the coarse levels of their own transform phase, in lockstep (so the GPU draws them in
    // batches), and the topK of lowest aligned E are fitted. The best of them make the one-hot guard (aligned to the
    // finest level at the end).
    m_sub.resize(n);
    std::iota(m_sub.begin(), m_sub.end(), std::size_t{0});
    std::vector<State> alone(n);
    {
      std::vector<const std::vector<double>*> ws(n);
      std::vector<double> e(n);
      for (std::size_t i = 0; i < n; ++i) {
        alone[i].w.assign(n, 0.0);
        alone[i].w[i] = 1.0;
        ws[i] = &alone[i].w;
      }
      evaluate(ws, std::vector<Pose>(n, Pose{}), e);
      for (std::size_t i = 0; i < n; ++i) alone[i].e = e[i];
    }
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    auto byE = [&](std::size_t a, std::size_t b) { return alone[a].e < alone[b].e; };
    std::stable_sort(order.begin(), order.end(), byE);
    const bool preselect = optimise && n > static_cast<std::size_t>(o.topK);
    if (preselect) {
      const std::size_t m = std::min(n, static_cast<std::size_t>(o.topK) + kExtraAligned);
      std::vector<State> states(m);
      for (std::size_t k = 0; k < m; ++k) states[k] = alone[order[k]];
      transformPhases(states, nullptr, 0, kCoarseLevels);
      for (std::size_t k = 0; k < m; ++k) alone[order[k]] = states[k];
      std::stable_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(m), byE);
    }
    const std::size_t bestSingle = order.front();
    // The models fitted: every one with a start weight, then the best (aligned) up to topK.
    std::vector<char> take(n, 0);
    std::size_t taken = 0;
    if (!P.start.empty())
      for (std::size_t i = 0; i < n; ++i)
        if (P.start[i] > 0.0) take[i] = 1, ++taken;
    for (std::size_t k = 0; k < n && taken < static_cast<std::size_t>(o.topK); ++k)
      if (!take[order[k]]) take[order[k]] = 1, ++taken;
    take[bestSingle] = 1;
    m_sub.clear();
    for (std::size_t i = 0; i < n; ++i)
      if (take[i]) m_sub.push_back(i);
    r.sub = m_sub;
    const std::size_t m = m_sub.size();

    // The start: the given weights, else uniform over the fitted models; the moment placement.
    std::vector<double> w(m, 1.0 / static_cast<double>(m));
    if (!P.start.empty()) {
      double sum = 0.0;
      for (std::size_t k = 0; k < m; ++k) sum += w[k] = P.start[m_sub[k]];
      for (double& x : w) x /= sum;
    }
    Pose q{};
    double e = evaluateOne(w, q);
    r.errors.push_back(e);
    r.evaluationsAt.push_back(P.evaluations);

    const Recorder record = [&](double ei, std::span<const double> wi) {
      r.errors.push_back(ei);
      r.evaluationsAt.push_back(P.evaluations);
      ++r.iterations;
      ++P.iteration;
      if (o.callback && !P.cancelled && !o.callback(P.iteration, ei, scatter(wi))) P.cancelled = true;
      return !P.cancelled;
    };
    const IterationCallback phaseCallback = [&](int, double ei, std::span<const double> wi) {
      return record(ei, wi);
    };
    const BatchObjective weightsObjective = [&](std::span<const std::vector<double>> pts, std::span<double> out) {
      std::vector<const std::vector<double>*> ws(pts.size());
      for (std::size_t k = 0; k < pts.size(); ++k) ws[k] = &pts[k];
      evaluate(ws, std::vector<Pose>(pts.size(), q), out);
    };
    auto transform = [&]() {
      std::vector<State> one = {State{w, q, e}};
      transformPhases(one, &record);
      q = one[0].q;
      e = one[0].e;
    };
    auto weightsPhase = [&](const SimplexDescentOptions& opt) {
      const OptimizeResult b = simplexDescent(weightsObjective, w, opt, phaseCallback);
      if (b.error < e) {
        w = b.weights;
        e = b.error;
      }
    };

    transform();  // the start aligned
    if (optimise && o.method == FitMethod::Paper) {
      if (!P.cancelled) {
        const OptimizeResult a =
            paperGradientDescent(weightsObjective, w, o.eps, o.step, paperIterations(o), phaseCallback);
        if (a.error < e) {
          w = a.weights;
          e = a.error;
        }
      }
      if (!P.cancelled) transform();
    } else if (optimise) {
      SimplexDescentOptions so;
      so.iterations = simplexIterations(o);
      so.tryVertices = false;  // a single model is the guard's business; started from one, the descent stalls there
      if (!P.cancelled) weightsPhase(so);
      SimplexDescentOptions fine = so;
      fine.initialProbe = 0.02;
      fine.minProbe = std::min(fine.minProbe, fine.initialProbe);
      fine.maxEvaluations = kFineEvaluations;
      for (int round = 0; round < kMaxTransformRounds && !P.cancelled; ++round) {
        const double before = e;
        transform();
        if (!P.cancelled) weightsPhase(fine);
        if (!(e < before)) break;
      }
    }
    // The one-hot guard: the best single models, aligned to the finest level (from where the pre-selection left
    // them); the best of them replaces a worse result.
    std::size_t guard = bestSingle;
    if (optimise && !P.cancelled) {
      // The kGuardSingles best (by the pre-selection's E), in lockstep; the lowest E of them is the guard.
      const std::size_t g = std::min(n, kGuardSingles);
      std::vector<State> best(g);
      for (std::size_t k = 0; k < g; ++k) best[k] = alone[order[k]];
      std::vector<std::size_t> sub = m_sub;
      m_sub.resize(n);
      std::iota(m_sub.begin(), m_sub.end(), std::size_t{0});
      transformPhases(best, nullptr, preselect ? kCoarseLevels : 0, kTransformLevels);
      m_sub = std::move(sub);
      for (std::size_t k = 0; k < g; ++k) {
        alone[order[k]] = best[k];
        if (best[k].e < alone[guard].e) guard = order[k];
      }
    }
    if (optimise && !P.cancelled && alone[guard].e < e) {
      // The guard's model may not be among the fitted ones (it came third by the coarse E): then it joins them.
      if (std::find(m_sub.begin(), m_sub.end(), guard) == m_sub.end()) {
        m_sub.insert(std::upper_bound(m_sub.begin(), m_sub.end(), guard), guard);
        r.sub = m_sub;
      }
      const std::size_t k = static_cast<std::size_t>(std::find(m_sub.begin(), m_sub.end(), guard) - m_sub.begin());
      w.assign(m_sub.size(), 0.0);
      w[k] = 1.0;
      q = alone[guard].q;
      e = alone[guard].e;
      r.oneHotWon = true;
      r.errors.push_back(e);
      r.evaluationsAt.push_back(P.evaluations);
    }
    r.w = std::move(w);
    r.pose = q;
    r.error = e;
    return r;
  }

  std::vector<double> scatter(std::span<const double> w) const {
    std::vector<double> out(m_modelsCount, 0.0);
    for (std::size_t k = 0; k < m_sub.size() && k < w.size(); ++k) out[P.candidates[m_sub[k]]] = w[k];
    return out;
  }
  void setSub(std::vector<std::size_t> s) { m_sub = std::move(s); }

 private:
  struct State {
    std::vector<double> w;  // over m_sub
    Pose q{};
    double e = 0.0;
  };

  // Compass search over the pose with the weights held, for several states in lockstep (one batch per poll): at
  // each step size level in [firstLevel, endLevel) (kPoseSteps halved per level), every state polls its 2 x 5
  // neighbours and moves to the best one that lowers its E, up to kPollsPerLevel times. `record` (when given) is
  // called once per level with the first state's E.
  void transformPhases(std::vector<State>& states, const Recorder* record, int firstLevel = 0,
                       int endLevel = kTransformLevels) {
    const int dims = P.options.fitTilt ? 5 : 4;  // without the tilt: dx, dy, log length, log hs
    const int dimIndex[5] = {0, 1, 3, 4, 2};
    double scale = std::ldexp(1.0, -firstLevel);
    std::vector<Pose> cands;
    std::vector<const std::vector<double>*> candW;
    std::vector<std::size_t> owner;
    std::vector<double> ec;
    for (int level = firstLevel; level < endLevel && !P.cancelled; ++level, scale *= 0.5) {
      std::vector<char> active(states.size(), 1);
      for (int poll = 0; poll < kPollsPerLevel; ++poll) {
        cands.clear();
        candW.clear();
        owner.clear();
        for (std::size_t s = 0; s < states.size(); ++s) {
          if (!active[s]) continue;
          for (int k = 0; k < dims; ++k) {
            const int d = dimIndex[k];
            for (const double dir : {1.0, -1.0}) {
              Pose c = states[s].q;
              c[d] += dir * scale * kPoseSteps[d];
              if (std::abs(m_baseTilt + c[2]) > kMaxFitTilt || std::abs(c[3]) > kMaxLogScale ||
                  std::abs(c[4]) > kMaxLogScale)
                continue;
              cands.push_back(c);
              candW.push_back(&states[s].w);
              owner.push_back(s);
            }
          }
        }
        if (cands.empty()) break;
        ec.resize(cands.size());
        evaluate(candW, cands, ec);
        std::vector<std::size_t> best(states.size(), cands.size());
        for (std::size_t k = 0; k < cands.size(); ++k) {
          const std::size_t s = owner[k];
          if (ec[k] < states[s].e && (best[s] == cands.size() || ec[k] < ec[best[s]])) best[s] = k;
        }
        bool any = false;
        for (std::size_t s = 0; s < states.size(); ++s) {
          if (!active[s]) continue;
          if (best[s] == cands.size()) {
            active[s] = 0;
            continue;
          }
          states[s].q = cands[best[s]];
          states[s].e = ec[best[s]];
          any = true;
        }
        if (!any) break;
      }
      if (record && !(*record)(states.front().e, std::span<const double>(states.front().w))) break;
    }
  }

  Problem& P;
  bool m_headRight;
  std::size_t m_modelsCount = 0;
  double m_baseTilt = 0.0;
  std::vector<std::size_t> m_sub;
  std::vector<double> m_full;
  std::vector<glm::dvec2> m_canon;
  std::vector<std::vector<glm::dvec2>> m_outlines;
};

[[noreturn]] void usage(const std::string& m) { throw Error(ExitCode::Usage, m); }
[[noreturn]] void dataError(const std::string& m) { throw Error(ExitCode::DataErr, m); }

}  // namespace

int fitIterationBudget(const BlendFitOptions& o) {
  const int phase = kTransformLevels;
  const int perFacing =
      o.iterations == 0 ? phase
      : o.method == FitMethod::Paper ? paperIterations(o) + phase
                                     : simplexIterations(o) + kMaxTransformRounds * phase;
  return o.facing == Facing::Auto ? 2 * perFacing : perFacing;
}

BlendFitResult fitBlendToMask(const std::vector<const CanonicalModel*>& models, SilhouetteObjective& objective,
                              const BlendFitOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!(o.eps > 0.0) || !std::isfinite(o.eps)) usage("fit: eps must be a positive number");
  if (!(o.step > 0.0) || !std::isfinite(o.step)) usage("fit: step must be a positive number");
  if (o.iterations < -1) usage("fit: iterations must be >= 0");
  if (o.topK < 2 || o.topK > kMaxTopK) usage("fit: top-K must be 2.." + std::to_string(kMaxTopK));
  for (const CanonicalModel* m : models)
    if (!m) usage("fit: a null model");
  Problem P{o, objective, {}, {}, {}, {}, {}, 0.0, 0.0, 0.0, {}, 0, 0, false};
  if (o.chosen.empty()) {
    P.candidates.resize(models.size());
    std::iota(P.candidates.begin(), P.candidates.end(), std::size_t{0});
  } else {
    std::vector<char> seen(models.size(), 0);
    for (const std::size_t i : o.chosen) {
      if (i >= models.size()) usage("fit: chosen model " + std::to_string(i) + " is not in the database");
      if (seen[i]) usage("fit: model " + std::to_string(i) + " chosen twice");
      seen[i] = 1;
    }
    for (std::size_t i = 0; i < models.size(); ++i)
      if (seen[i]) P.candidates.push_back(i);
  }
  if (P.candidates.size() < 2) usage("fit: fitting blend weights needs at least 2 models");
  if (!o.start.empty()) {
    if (o.start.size() != models.size())
      usage("fit: " + std::to_string(o.start.size()) + " start weights for " + std::to_string(models.size()) +
            " models");
    double sum = 0.0;
    for (const std::size_t i : P.candidates) {
      const double v = o.start[i];
      if (!std::isfinite(v) || v < 0.0) dataError("fit: start weights must be finite and >= 0");
      P.start.push_back(v);
      sum += v;
    }
    for (const double v : o.start)
      if (!std::isfinite(v) || v < 0.0) dataError("fit: start weights must be finite and >= 0");
    if (!(sum > 0.0)) dataError("fit: the start weights are 0 on every model fitted");
  }
  const Mask& target = objective.target();
  const glm::ivec2 photo = o.photoSize.x == 0 && o.photoSize.y == 0 ? glm::ivec2(target.width, target.height)
                                                                      : o.photoSize;
  if (photo.x < 1 || photo.y < 1) dataError("fit: the photo size must be >= 1 x 1");
  for (const std::size_t i : P.candidates) P.candidateModels.push_back(models[i]);
  P.basis = makeBodyBlendBasis(P.candidateModels);
  P.scale = glm::dvec2(target.width, target.height) / glm::dvec2(photo);
  const ShapeMoments fitMoments = maskMoments(target);
  if (!(fitMoments.area > 0.0)) dataError("fit: the target mask is empty");
  P.target = fitMoments.scaled(1.0 / P.scale);
  if (o.fitTilt && P.target.elongation() >= kMinElongation)
    P.axisDegrees = std::clamp(P.target.axisDegrees(), -kMaxFitTilt, kMaxFitTilt);
  {
    // Variances along and across the axis the placement uses.
    const double t = P.axisDegrees * std::numbers::pi / 180.0, c = std::cos(t), sn = std::sin(t);
    P.targetMajor = c * c * P.target.xx + 2 * c * sn * P.target.xy + sn * sn * P.target.yy;
    P.targetMinor = sn * sn * P.target.xx - 2 * c * sn * P.target.xy + c * c * P.target.yy;
  }

  std::vector<bool> facings;
  if (o.facing != Facing::Left) facings.push_back(true);
  if (o.facing != Facing::Right) facings.push_back(false);
  BlendFitResult r;
  r.method = o.method;
  std::optional<FacingOutcome> best;
  std::optional<FacingFit> bestFit;
  for (const bool right : facings) {
    if (P.cancelled) break;
    FacingFit fit(P, right, models.size());
    FacingOutcome out = fit.run();
    (right ? r.errorRight : r.errorLeft) = out.error;
    if (!best || out.error < best->error) {
      best = std::move(out);
      bestFit.emplace(P, right, models.size());
      bestFit->setSub(best->sub);
    }
  }
  FacingOutcome& b = *best;
  FacingFit& f = *bestFit;
  r.headRight = b.headRight;
  r.weights = f.scatter(b.w);
  for (const std::size_t k : b.sub) r.fitted.push_back(P.candidates[k]);
  {
    std::vector<double> full(P.candidates.size(), 0.0);
    for (std::size_t k = 0; k < b.sub.size(); ++k) full[b.sub[k]] = b.w[k];
    std::vector<glm::dvec2> canon, placed;
    blendBodyOutline(P.basis, full, /*normalise=*/true, canon);
    r.placement = f.placement(canon, b.pose);
    f.placed(b.w, b.pose, placed);
    r.silhouette = objective.render(placed);
  }
  r.errors = std::move(b.errors);
  r.evaluationsAt = std::move(b.evaluationsAt);
  r.evaluations = P.evaluations;
  r.iterations = b.iterations;
  r.cancelled = P.cancelled;
  r.oneHotWon = b.oneHotWon;
  r.iou = iou(r.silhouette, target);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace fish
