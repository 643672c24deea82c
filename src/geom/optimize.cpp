// Blend-weight optimisers: the paper's fixed-step central-difference descent along the simplex and a
// simplex-constrained descent with coarse-to-fine probes and a backtracking line search. See optimize.h.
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

// One point through a batch objective.
double evalOne(const BatchObjective& f, const std::vector<double>& w) {
  double e = 0.0;
  f(std::span<const std::vector<double>>(&w, 1), std::span<double>(&e, 1));
  return e;
}

}  // namespace

BatchObjective batched(Objective objective) {
  return [f = std::move(objective)](std::span<const std::vector<double>> points, std::span<double> out) {
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = f(points[i]);
  };
}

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
  return paperGradientDescent(batched(objective), std::move(w0), eps, step, iterations, callback);
}

OptimizeResult paperGradientDescent(const BatchObjective& objective, std::vector<double> w0, double eps, double step,
                                    int iterations, const IterationCallback& callback) {
  checkStart(w0);
  if (!(eps > 0.0) || !std::isfinite(eps)) usage("paper method: eps must be > 0");
  if (!(step > 0.0) || !std::isfinite(step)) usage("paper method: step must be > 0");
  if (iterations < 0) usage("paper method: iterations must be >= 0");
  OptimizeResult r;
  const std::size_t n = w0.size();
  const double mean = 1.0 / static_cast<double>(n);
  std::vector<double> w = projectToSimplex(w0), grad(n);
  // Batch: [0] = w, [1 + 2 i] = w + eps d_i, [2 + 2 i] = w - eps d_i, d_i = e_i - mean.
  std::vector<std::vector<double>> batch(2 * n + 1, w);
  std::vector<double> e(2 * n + 1);
  double bestE = 0.0;
  auto consider = [&](double ew, int iteration) {
    r.errors.push_back(ew);
    if (iteration == 0 || ew < bestE) {
      bestE = ew;
      r.weights = w;
      r.bestIteration = iteration;
    }
  };
  for (int it = 0;; ++it) {
    if (it == iterations) {  // the last iterate: E alone
      consider(evalOne(objective, w), it);
      ++r.evaluations;
      break;
    }
    for (std::size_t k = 0; k < batch.size(); ++k) batch[k] = w;
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j) {
        const double d = (i == j ? 1.0 : 0.0) - mean;
        batch[1 + 2 * i][j] = w[j] + eps * d;
        batch[2 + 2 * i][j] = w[j] - eps * d;
      }
    objective(batch, e);
    r.evaluations += static_cast<std::int64_t>(batch.size());
    consider(e[0], it);
    if (it > 0) {  // iteration `it` ended with this iterate's E
      r.iterations = it;
      if (callback && !callback(it, e[0], w)) {
        r.cancelled = true;
        break;
      }
    }
    for (std::size_t i = 0; i < n; ++i) grad[i] = (e[1 + 2 * i] - e[2 + 2 * i]) / (2.0 * eps);
    for (std::size_t i = 0; i < n; ++i) w[i] -= step * grad[i];
    // sum grad_i = 0 up to rounding (sum d_i = 0), so only negative weights move the iterate here.
    w = projectToSimplex(w);
  }
  if (!r.cancelled && iterations > 0) {
    r.iterations = iterations;
    if (callback && !callback(iterations, r.errors.back(), w)) r.cancelled = true;
  }
  r.error = bestE;
  return r;
}

OptimizeResult simplexDescent(const Objective& objective, std::vector<double> w0, const SimplexDescentOptions& opt,
                              const IterationCallback& callback) {
  return simplexDescent(batched(objective), std::move(w0), opt, callback);
}

OptimizeResult simplexDescent(const BatchObjective& objective, std::vector<double> w0, const SimplexDescentOptions& opt,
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
  double e = evalOne(objective, w);
  r.evaluations = 1;
  r.errors.push_back(e);
  auto finish = [&]() {
    r.weights = std::move(w);
    r.error = e;
    r.bestIteration = r.iterations;
    return r;
  };
  if (opt.iterations == 0) return finish();
  std::vector<std::vector<double>> batch;
  std::vector<double> be, cand(n), bestProbe(n), D(n);
  // Start: the best single model when it beats w0 (a cheap global look before the local descent).
  if (opt.tryVertices && n > 1 && r.evaluations + static_cast<std::int64_t>(n) <= opt.maxEvaluations) {
    batch.assign(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; ++i) batch[i][i] = 1.0;
    be.resize(n);
    objective(batch, be);
    r.evaluations += static_cast<std::int64_t>(n);
    for (std::size_t i = 0; i < n; ++i)
      if (be[i] < e) {
        e = be[i];
        w = batch[i];
      }
  }

  double h = opt.initialProbe, stepLen = opt.initialStep;
  for (int it = 1; it <= opt.iterations; ++it) {
    if (r.evaluations + static_cast<std::int64_t>(n) + 1 > opt.maxEvaluations) break;
    // Directional differences towards every vertex (points on the simplex), one batch.
    batch.clear();
    std::vector<std::size_t> probed;
    for (std::size_t i = 0; i < n; ++i) {
      D[i] = 0.0;
      if (w[i] >= 1.0 - 1e-15) continue;
      for (std::size_t j = 0; j < n; ++j) cand[j] = w[j] + h * ((j == i ? 1.0 : 0.0) - w[j]);
      batch.push_back(cand);
      probed.push_back(i);
    }
    be.resize(batch.size());
    if (!batch.empty()) objective(batch, be);
    r.evaluations += static_cast<std::int64_t>(batch.size());
    double bestProbeE = e;
    bool probeWins = false;
    for (std::size_t k = 0; k < probed.size(); ++k) {
      D[probed[k]] = (be[k] - e) / h;
      if (be[k] < bestProbeE) {
        bestProbeE = be[k];
        bestProbe = batch[k];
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
    if (gmax > 0.0 && r.evaluations < opt.maxEvaluations) {
      // Backtracking line search: every step of it in one batch (t, t/2, ... maxBacktracks times), the longest that
      // lowers E taken, as a sequential search would.
      const int steps = static_cast<int>(
          std::min<std::int64_t>(opt.maxBacktracks + 1, opt.maxEvaluations - r.evaluations));
      batch.assign(static_cast<std::size_t>(steps), std::vector<double>(n));
      std::vector<double> ts(static_cast<std::size_t>(steps));
      double t = std::min(2.0 * stepLen, 1.0);
      for (int b = 0; b < steps; ++b, t *= 0.5) {
        ts[b] = t;
        for (std::size_t j = 0; j < n; ++j) cand[j] = w[j] - t * D[j] / gmax;
        batch[b] = projectToSimplex(cand);
      }
      be.resize(batch.size());
      objective(batch, be);
      r.evaluations += steps;
      for (int b = 0; b < steps; ++b) {
        if (!(be[b] < e)) continue;
        stepLen = ts[b];
        improved = true;
        if (be[b] <= bestProbeE) {
          e = be[b];
          w = batch[b];
          probeWins = false;
        }
        break;
      }
    }
    if (probeWins && bestProbeE < e) {  // a probe point beat the line search: free information, take it
      e = bestProbeE;
      w = bestProbe;
      improved = true;
    }
    if (!improved && opt.pairPoll) {
      // Pattern poll: move weight min(h, w_j) from model j to model i, for the ordered pairs i != j, most
      // promising by the tangent gradient first (D_i - D_j ascending). A staircase-shaped E can hide a descent
      // direction from the differences; a direct probe still finds it. The pairs go in batches of up to 2 N; the
      // first win in that order is taken and then repeated with doubling steps while it keeps improving.
      std::vector<std::pair<double, std::pair<std::size_t, std::size_t>>> pairs;
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t j = 0; j < n; ++j)
          if (i != j && w[j] > 0.0) pairs.push_back({D[i] - D[j], {i, j}});
      std::stable_sort(pairs.begin(), pairs.end(),
                       [](const auto& x, const auto& y) { return x.first < y.first; });
      if (opt.pollPairs > 0 && pairs.size() > static_cast<std::size_t>(opt.pollPairs))
        pairs.resize(static_cast<std::size_t>(opt.pollPairs));
      const std::size_t chunk = std::max<std::size_t>(2 * n, 1);
      for (std::size_t p0 = 0; p0 < pairs.size() && !improved && r.evaluations < opt.maxEvaluations; p0 += chunk) {
        const std::size_t count = std::min<std::size_t>(
            {chunk, pairs.size() - p0, static_cast<std::size_t>(opt.maxEvaluations - r.evaluations)});
        batch.assign(count, w);
        for (std::size_t k = 0; k < count; ++k) {
          const auto [i, j] = pairs[p0 + k].second;
          const double d = std::min(h, w[j]);
          batch[k][i] += d;
          batch[k][j] -= d;
        }
        be.resize(count);
        objective(batch, be);
        r.evaluations += static_cast<std::int64_t>(count);
        for (std::size_t k = 0; k < count && !improved; ++k) {
          if (!(be[k] < e)) continue;
          const auto [i, j] = pairs[p0 + k].second;
          double d = std::min(h, w[j]);
          e = be[k];
          w = batch[k];
          improved = true;
          for (;;) {  // repeat the winning move with doubling size while it improves
            d = std::min(2.0 * d, w[j]);
            if (d <= 0.0 || r.evaluations >= opt.maxEvaluations) break;
            cand = w;
            cand[i] += d;
            cand[j] -= d;
            const double ec = evalOne(objective, cand);
            ++r.evaluations;
            if (!(ec < e)) break;
            e = ec;
            w = cand;
          }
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
  return finish();
}

}  // namespace fish
