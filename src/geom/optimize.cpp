// Blend-weight optimisers: the paper's fixed-step central-difference descent and a simplex-constrained descent with
// coarse-to-fine probes and a backtracking line search. See optimize.h.
#include "optimize.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "error.h"

namespace fish {

namespace {

[[noreturn]] void usage(const std::string& m) { throw Error(ExitCode::Usage, m); }

void checkStart(const std::vector<double>& w0) {
  if (w0.empty()) usage("optimiser: no weights (an empty database?)");
  for (const double x : w0)
    if (!std::isfinite(x)) usage("optimiser: a starting weight is not finite");
}

}  // namespace

std::vector<double> projectToSimplex(std::span<const double> v) {
  const std::size_t n = v.size();
  std::vector<double> out(n, 0.0);
  if (n == 0) return out;
  std::vector<double> u(v.begin(), v.end());
  for (double& x : u)
    if (!std::isfinite(x)) x = 0.0;
  std::vector<double> s(u);
  std::sort(s.begin(), s.end(), std::greater<>());
  double cum = 0.0, theta = 0.0;
  for (std::size_t j = 0; j < n; ++j) {
    cum += s[j];
    const double t = (cum - 1.0) / static_cast<double>(j + 1);
    if (s[j] - t > 0.0) theta = t;
  }
  double sum = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    out[i] = std::max(u[i] - theta, 0.0);
    sum += out[i];
  }
  if (sum > 0.0)
    for (double& x : out) x /= sum;  // exact sum 1 up to rounding
  else
    std::fill(out.begin(), out.end(), 1.0 / static_cast<double>(n));
  return out;
}

OptimizeResult paperGradientDescent(const Objective& objective, std::vector<double> w0, double eps, double step,
                                    int iterations, const IterationCallback& callback) {
  checkStart(w0);
  if (!(eps > 0.0) || !std::isfinite(eps)) usage("paper method: eps must be > 0");
  if (!(step > 0.0) || !std::isfinite(step)) usage("paper method: step must be > 0");
  if (iterations < 0) usage("paper method: iterations must be >= 0");
  OptimizeResult r;
  std::vector<double> w = std::move(w0), probe(w), grad(w.size());
  const std::size_t n = w.size();
  r.errors.push_back(objective(w));
  r.evaluations = 1;
  for (int it = 1; it <= iterations; ++it) {
    for (std::size_t i = 0; i < n; ++i) {
      probe = w;
      probe[i] = w[i] + eps;
      const double ep = objective(probe);
      probe[i] = w[i] - eps;
      const double em = objective(probe);
      grad[i] = (ep - em) / (2.0 * eps);
    }
    r.evaluations += 2 * static_cast<std::int64_t>(n);
    for (std::size_t i = 0; i < n; ++i) w[i] -= step * grad[i];
    const double e = objective(w);
    ++r.evaluations;
    r.errors.push_back(e);
    r.iterations = it;
    if (callback && !callback(it, e, w)) {
      r.cancelled = true;
      break;
    }
  }
  r.weights = std::move(w);
  return r;
}

OptimizeResult simplexDescent(const Objective& objective, std::vector<double> w0, const SimplexDescentOptions& opt,
                              const IterationCallback& callback) {
  checkStart(w0);
  if (opt.iterations < 0) usage("simplex descent: iterations must be >= 0");
  if (opt.maxEvaluations <= 0) usage("simplex descent: the evaluation budget must be > 0");
  if (!(opt.initialProbe > 0.0 && opt.initialProbe <= 1.0)) usage("simplex descent: initial probe must be in (0, 1]");
  if (!(opt.minProbe > 0.0 && opt.minProbe <= opt.initialProbe))
    usage("simplex descent: min probe must be in (0, initial probe]");
  if (!(opt.initialStep > 0.0) || !std::isfinite(opt.initialStep)) usage("simplex descent: step must be > 0");
  if (opt.maxBacktracks < 0) usage("simplex descent: backtracks must be >= 0");
  if (opt.pollPairs < 0) usage("simplex descent: poll pairs must be >= 0");

  const std::size_t n = w0.size();
  OptimizeResult r;
  std::vector<double> w = projectToSimplex(w0);
  double e = objective(w);
  r.evaluations = 1;
  r.errors.push_back(e);
  if (opt.iterations == 0) {
    r.weights = std::move(w);
    return r;
  }
  std::vector<double> cand(n), bestProbe(n), D(n);
  // Start: the best single model when it beats w0 (a cheap global look before the local descent).
  if (opt.tryVertices && n > 1 && r.evaluations + static_cast<std::int64_t>(n) <= opt.maxEvaluations) {
    for (std::size_t i = 0; i < n; ++i) {
      std::fill(cand.begin(), cand.end(), 0.0);
      cand[i] = 1.0;
      const double ei = objective(cand);
      ++r.evaluations;
      if (ei < e) {
        e = ei;
        w = cand;
      }
    }
  }

  double h = opt.initialProbe, stepLen = opt.initialStep;
  for (int it = 1; it <= opt.iterations; ++it) {
    if (r.evaluations + static_cast<std::int64_t>(n) + 1 > opt.maxEvaluations) break;
    // Directional differences towards every vertex (points on the simplex).
    double bestProbeE = e;
    bool probeWins = false;
    for (std::size_t i = 0; i < n; ++i) {
      if (w[i] >= 1.0 - 1e-15) {
        D[i] = 0.0;
        continue;
      }
      for (std::size_t j = 0; j < n; ++j) cand[j] = w[j] + h * ((j == i ? 1.0 : 0.0) - w[j]);
      const double ei = objective(cand);
      ++r.evaluations;
      D[i] = (ei - e) / h;
      if (ei < bestProbeE) {
        bestProbeE = ei;
        bestProbe = cand;
        probeWins = true;
      }
    }
    double mean = 0.0;
    for (const double d : D) mean += d;
    mean /= static_cast<double>(n);
    double gmax = 0.0;
    for (double& d : D) {
      d -= mean;
      gmax = std::max(gmax, std::abs(d));
    }
    bool improved = false;
    if (gmax > 0.0) {
      double t = std::min(2.0 * stepLen, 1.0);
      for (int b = 0; b <= opt.maxBacktracks && r.evaluations < opt.maxEvaluations; ++b, t *= 0.5) {
        for (std::size_t j = 0; j < n; ++j) cand[j] = w[j] - t * D[j] / gmax;
        cand = projectToSimplex(cand);
        const double ec = objective(cand);
        ++r.evaluations;
        if (ec < e) {
          stepLen = t;
          improved = true;
          if (ec <= bestProbeE) {
            e = ec;
            w = cand;
            probeWins = false;
          }
          break;
        }
      }
    }
    if (probeWins && bestProbeE < e) {  // a probe point beat the line search: free information, take it
      e = bestProbeE;
      w = bestProbe;
      improved = true;
    }
    if (!improved && opt.pairPoll) {
      // Pattern poll: move weight min(h, w_j) from model j to model i, for the ordered pairs i != j, most promising
      // by the tangent gradient first (D_i - D_j ascending). A staircase-shaped E can hide a descent direction from
      // the differences; a direct probe still finds it. The first win is taken and then repeated with doubling
      // steps while it keeps improving.
      std::vector<std::pair<double, std::pair<std::size_t, std::size_t>>> pairs;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          if (i != j && w[j] > 0.0) pairs.push_back({D[i] - D[j], {i, j}});
      std::stable_sort(pairs.begin(), pairs.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
      if (opt.pollPairs > 0 && pairs.size() > static_cast<std::size_t>(opt.pollPairs))
        pairs.resize(static_cast<std::size_t>(opt.pollPairs));
      for (const auto& [score, ij] : pairs) {
        (void)score;
        if (improved || r.evaluations >= opt.maxEvaluations) break;
        const auto [i, j] = ij;
        double d = std::min(h, w[j]);
        for (;;) {
          cand = w;
          cand[i] += d;
          cand[j] -= d;
          const double ec = objective(cand);
          ++r.evaluations;
          if (!(ec < e)) break;
          e = ec;
          w = cand;
          improved = true;
          d = std::min(2.0 * d, w[j]);
          if (d <= 0.0 || r.evaluations >= opt.maxEvaluations) break;
        }
      }
    }
    r.errors.push_back(e);
    r.iterations = it;
    if (callback && !callback(it, e, w)) {
      r.cancelled = true;
      break;
    }
    if (!improved) {
      h *= 0.5;  // coarse-to-fine: look closer
      stepLen = std::max(stepLen * 0.5, 1e-4);
      if (h < opt.minProbe) break;
    }
  }
  r.weights = std::move(w);
  return r;
}

}  // namespace fish
