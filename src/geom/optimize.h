#pragma once
// Blend-weight optimisers for silhouette fitting. GPU-agnostic: the objective E(w) is any function of the weights
// (the GPU XOR count, the CPU oracle, a synthetic test function); the optimisers never know that it renders.
//
// Both work on the probability simplex {w >= 0, sum w = 1}: a blend is an affine combination of the models (the
// canonical models are all one body length long, so a common scale of every weight is no shape at all), and a
// saved model blends with non-negative weights (fish::blend), so whatever the optimiser returns is what is saved.
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

namespace fish {

// E(w): w has one entry per model. Must be deterministic. The optimisers evaluate it on the simplex and, for the
// paper's central differences, up to eps / n outside it (still sum w = 1, see paperGradientDescent).
using Objective = std::function<double(std::span<const double> w)>;
// E of several weight vectors at once (out[i] = E(points[i])): lets an objective draw a whole set of probes in one
// go (the GPU evaluator packs up to 32 silhouettes into one draw and one read-back).
using BatchObjective = std::function<void(std::span<const std::vector<double>> points, std::span<double> out)>;
// A BatchObjective that calls `objective` once per point.
BatchObjective batched(Objective objective);

// Called after every iteration with the iteration number (1-based), its E and weights; return false to stop early
// (the result then has cancelled = true and what was reached so far).
using IterationCallback = std::function<bool(int iteration, double error, std::span<const double> w)>;

struct OptimizeResult {
  std::vector<double> weights;  // the result: the lowest-E point reached (on the simplex)
  double error = 0.0;           // E(weights)
  // errors[0] = E(w0); errors[i] = E of iterate i (the paper's method: the iterate itself, which may go up;
  // simplex descent: never up). Size iterations + 1.
  std::vector<double> errors;
  std::int64_t evaluations = 0;  // calls of the objective (points evaluated), all included
  int iterations = 0;            // iterations done
  int bestIteration = 0;         // the iterate `weights` is (0: the start)
  bool cancelled = false;
};

// (a) The paper's method (Tamiya & Dobashi): central differences of E with step eps, then w <- w - t grad E, for a
// fixed number of iterations (paper: eps = 0.001, t = 0.00002, 315 iterations). The paper's weight fitting, step by
// step (its equations (1)-(5) as this code reads them):
//   (1) the blend S(w) = sum_i w_i S_i of the database models;
//   (2) R(w), the rendered silhouette of S(w);
//   (3) E(w) = sum_p (R_p(w) - I_p)^2 against the target mask I (the XOR count for binary images);
//   (4) dE/dw_i = (E(w + eps e_i) - E(w - eps e_i)) / (2 eps);
//   (5) w' = w - t grad E.
// Taken literally, (1) with a sum of weights other than 1 scales the fish, which a placement normalised to the
// target takes away again: E would not change along w -> c w, nothing would hold the sum, and with the sum at 0
// there is no fish at all (the earlier implementation normalised by the sum, so its iterates drifted, went
// negative and could stop). Here the weights stay on the simplex, which changes (4) and (5) only:
//  - the differences are taken along the simplex: e_i is replaced by d_i = e_i - (1/n, ..., 1/n) (sum d_i = 0), so
//    every probe w +- eps d_i and every step keeps sum w = 1 exactly, E is the blend of the weights as given (no
//    division by a sum that could drift or reach 0), and grad E is the paper's gradient minus its mean (the
//    component along (1, ..., 1), a common scale of all weights, is no change of shape);
//  - after each step the iterate is projected onto w >= 0 (projectToSimplex; a no-op while every weight stays
//    non-negative), so the blend is always an interpolation, never an extrapolation, and the saved model (which
//    blends with the same weights) is exactly the fitted one.
// w0 is projected onto the simplex first. 2 n + 1 evaluations per iteration, in one batch: E(w) (recorded in
// errors) and the 2 n probes around it; the last iterate costs one more. The result is the iterate of lowest E (the
// last one unless E went up with the fixed step). Throws fish::Error(Usage) for eps <= 0, step <= 0 (or not
// finite), iterations < 0, empty w0, or a non-finite w0 entry.
OptimizeResult paperGradientDescent(const BatchObjective& objective, std::vector<double> w0, double eps, double step,
                                    int iterations, const IterationCallback& callback = {});
OptimizeResult paperGradientDescent(const Objective& objective, std::vector<double> w0, double eps, double step,
                                    int iterations, const IterationCallback& callback = {});

// (b) Simplex descent: the weights stay on the probability simplex (w >= 0, sum w = 1).
//  1. Start: w0 projected onto the simplex; optionally also every single model (N evaluations); the best start wins.
//  2. Each iteration, at the current w with probe size h: the directional differences towards every vertex,
//     D_i = (E(w + h (e_i - w)) - E(w)) / h (these points stay on the simplex; N evaluations, one batch), give the
//     tangent gradient g = D - mean(D) (exact for a linear E). A backtracking line search along -g, each trial
//     projected onto the simplex, starts at the last accepted step times 2 and halves up to `maxBacktracks` times
//     (all its trials in one batch; the longest step that lowers E wins, as in a sequential search).
//  3. No decrease: a pattern poll moves weight min(h, w_j) from model j to model i for the ordered pairs i != j, most
//     promising first (g_i - g_j ascending), N (N - 1) evaluations at most (in batches of up to 2 N); the first
//     improving move is repeated with doubling size while it improves. A staircase-shaped E can hide a descent
//     direction from the differences.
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
OptimizeResult simplexDescent(const BatchObjective& objective, std::vector<double> w0,
                              const SimplexDescentOptions& opt = {}, const IterationCallback& callback = {});
OptimizeResult simplexDescent(const Objective& objective, std::vector<double> w0, const SimplexDescentOptions& opt = {},
                              const IterationCallback& callback = {});

// Euclidean projection onto the simplex {w >= 0, sum w = 1} (sort-based, O(N log N)).
std::vector<double> projectToSimplex(std::span<const double> v);

}  // namespace fish
