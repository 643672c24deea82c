#pragma once
// Blend-weight optimisers for silhouette fitting. GPU-agnostic: the objective E(w) is any function of the weights
// (the GPU XOR count, the CPU oracle, a synthetic test function); the optimisers never know that it renders.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace fish {

// E(w): w has one entry per model. Must be deterministic; may be called with weights the method produces (the
// paper's method can produce negative weights, see paperGradientDescent).
using Objective = std::function<double(std::span<const double> w)>;

// Called after every iteration with the iteration number (1-based), its E and weights; return false to stop early
// (the result then has cancelled = true and what was reached so far).
using IterationCallback = std::function<bool(int iteration, double error, std::span<const double> w)>;

struct OptimizeResult {
  std::vector<double> weights;  // final weights (method (b): the best point seen, normalised to sum 1)
  // errors[0] = E(w0); errors[i] = E after iteration i. Size iterations + 1.
  std::vector<double> errors;
  std::int64_t evaluations = 0;  // calls of the objective, all included
  int iterations = 0;            // iterations done
  bool cancelled = false;
};

// (a) Exactly the paper's method: central differences dE/dw_i = (E(w + eps e_i) - E(w - eps e_i)) / (2 eps), then
// w <- w - step * grad, for a fixed number of iterations (paper: eps = 0.001, step = 0.00002, 315 iterations).
// No projection, no normalisation: the weights may leave [0, 1]. 2 N + 1 evaluations per iteration (the + 1 is E of
// the new iterate, recorded in errors). Throws fish::Error(Usage) for eps <= 0, step <= 0 (or not finite),
// iterations < 0, empty w0, or a non-finite w0 entry.
OptimizeResult paperGradientDescent(const Objective& objective, std::vector<double> w0, double eps, double step,
                                    int iterations, const IterationCallback& callback = {});

// (b) Simplex descent: the weights stay on the probability simplex (w >= 0, sum w = 1).
//  1. Start: w0 projected onto the simplex; optionally also every single model (N evaluations); the best start wins.
//  2. Each iteration, at the current w with probe size h: the directional differences towards every vertex,
//     D_i = (E(w + h (e_i - w)) - E(w)) / h (these points stay on the simplex; N evaluations), give the tangent
//     gradient g = D - mean(D) (exact for a linear E). A backtracking line search along -g, each trial projected
//     onto the simplex, starts at the last accepted step times 2 and halves up to `maxBacktracks` times.
//  3. No decrease: a pattern poll moves weight min(h, w_j) from model j to model i for the ordered pairs i != j, most
//     promising first (g_i - g_j ascending), N (N - 1) evaluations at most; the first improving move is repeated with
//     doubling size while it improves. A staircase-shaped E can hide a descent direction from the differences.
//  4. Still no decrease: the probe h is halved (coarse-to-fine: a large h sees past the pixel staircase of an XOR
//     count, a small one resolves the optimum); it stops when h < minProbe, after `iterations`, or after
//     maxEvaluations.
// E never increases between iterations (only improvements are accepted).
struct SimplexDescentOptions {
  int iterations = 60;             // at most this many iterations (>= 0)
  std::int64_t maxEvaluations = 1500;  // stop before exceeding this (> 0)
  double initialProbe = 0.05;      // h, in weight units (0, 1]
  double minProbe = 2e-4;          // (0, initialProbe]
  double initialStep = 0.2;        // first line-search step in weight units per unit of |g| / max|g| (> 0)
  int maxBacktracks = 4;           // >= 0
  bool tryVertices = true;         // step 1: also start from the best single model
  bool pairPoll = true;            // step 3
  int pollPairs = 0;               // step 3 tries only the most promising pollPairs pairs (0: all N (N - 1))
};
// Throws fish::Error(Usage) for empty w0, non-finite w0, or options out of range.
OptimizeResult simplexDescent(const Objective& objective, std::vector<double> w0, const SimplexDescentOptions& opt = {},
                              const IterationCallback& callback = {});

// Euclidean projection onto the simplex {w >= 0, sum w = 1} (sort-based, O(N log N)).
std::vector<double> projectToSimplex(std::span<const double> v);

}  // namespace fish
