#pragma once
// The blend fit (Tamiya & Dobashi, section 5, body segment): the blend weights of database models AND the model's
// placement, fitted to a body mask. E = the number of pixels where the blended body's side-view silhouette and the
// mask differ (for binary images the paper's sum (R - I)^2). One use case, fitBlendToMask, called by `fishmodel fit`
// and by the editor's fit job; what draws and counts the silhouettes is an interface (SilhouetteObjective) with two
// implementations: the GPU evaluator (gl::GpuSilhouetteObjective) and the CPU rasteriser below (the test oracle).
//
// What a fit does, for each facing asked (Facing::Auto: both, each to the end, the lower final E wins):
//  1. Placement (BodyPlacement, in the photo's raster frame): a similarity of the canonical model (translation,
//     rotation, one scale) plus an aspect term (the canonical height stretched by hs), derived for every blend
//     evaluated from its outline's moments and the target's: the placed outline's centroid on the target's, its
//     area the target's, its axis along the target's principal axis (0 when the target is not elongated,
//     elongation < 1.5, or the tilt is not fitted), hs such that its minor/major variance ratio is the target's.
//     So the weights describe shape, not position, size or aspect (the paper specifies no normalisation; this is
//     ours), and a tail stub left in the mask moves the centroid by its share of the area where a bounding-box map
//     would stretch the whole fish by its length. A pose q = (dx, dy, dtilt, log length factor, log hs factor)
//     corrects the moment placement; transform phases fit it by a compass search with the weights held (all 2 x 5
//     neighbours in one batch, the best strict improvement taken, 6 levels of steps halving from 2 px, 1 degree,
//     0.016, 0.032).
//  2. Models: the chosen ones (options.chosen, all when empty). Each alone with the moment placement; the best
//     topK + 4 of them (when there are more than topK) aligned by two levels of a transform phase (in lockstep); the
//     topK of lowest aligned E are fitted (plus every model with a positive start weight). The 3 best of them are
//     aligned to the finest level at the end; the lowest E of those is the one-hot guard (4).
//  3. Weights, from the start weights (default uniform over the fitted models) after a transform phase:
//     - Simplex: simplexDescent (SimplexDescentOptions, no single-model start: from a vertex the descent stalls),
//       then rounds of transform phase + a fine weights phase (probe 0.02, at most 600 evaluations) while a round
//       gains (at most kMaxTransformRounds).
//     - Paper: paperGradientDescent (the paper's central differences with eps and step t, N iterations, along the
//       simplex and projected, see optimize.h), then a transform phase.
//     iterations 0: the weights stay at the start; only the placement is fitted (the aligned baseline).
//  4. Never worse than the best single model: the guard replaces a result of higher E (not with iterations 0).
// The fitted blend is saved with placeBlend(models, result.weights, result.placement, photo size): its side-view
// body silhouette is the fitted outline at any size (the placement lives in the photo frame; a target resampled to
// another size is drawn through the per-axis scale fit px / photo px, which is also how `fishmodel render --size`
// stretches the photo frame, so nothing is lost mapping back).
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>

#include "blend.h"
#include "image.h"
#include "optimize.h"

namespace fish {

// ---- The objective ----------------------------------------------------------------------------------------------
class SilhouetteObjective {
 public:
  virtual ~SilhouetteObjective() = default;
  // The target at the fit resolution, 0 outside and 255 inside, neither empty nor all inside.
  virtual const Mask& target() const = 0;
  // E of each outline (out.size() == outlines.size()): pixels where the outline's silhouette and the target
  // differ. An outline is a placed blendBodyOutline (2 K_c + 2 points, raster frame of the target; its silhouette
  // is the union of outlineTriangles, which for a simple outline is the polygon). Fewer than 6 points: no
  // silhouette (E = target area).
  virtual void errors(std::span<const std::vector<glm::dvec2>> outlines, std::span<double> out) = 0;
  // The silhouette of one outline at the target's size (255 inside).
  virtual Mask render(const std::vector<glm::dvec2>& outline) = 0;
};

// The CPU rasteriser (pixel-centre sampling, fish::cpuSilhouetteXor, per-row prefix sums of the target): the oracle
// of the GPU evaluator, and a complete objective without a GL context. DataErr for an empty or all-inside target.
class CpuSilhouetteObjective final : public SilhouetteObjective {
 public:
  explicit CpuSilhouetteObjective(const Mask& target);
  const Mask& target() const override { return m_target; }
  void errors(std::span<const std::vector<glm::dvec2>> outlines, std::span<double> out) override;
  Mask render(const std::vector<glm::dvec2>& outline) override;

 private:
  Mask m_target;
  XorTarget m_xor;
};

// ---- The fit ----------------------------------------------------------------------------------------------------
enum class FitMethod { Simplex, Paper };
std::string_view fitMethodName(FitMethod method);              // "simplex", "paper"
std::optional<FitMethod> parseFitMethod(std::string_view name);  // nullopt for another name
enum class Facing { Auto, Left, Right };
std::string_view facingName(Facing facing);                    // "auto", "left", "right"
std::optional<Facing> parseFacing(std::string_view name);
// The facing a caudal fin shows, by the builder's rule (computeBodyAxis): the head is the end of the body's principal
// axis (horizontal when the body is nearly round or tilted beyond 20 degrees) away from the caudal fin's centroid.
// Both masks in one frame (a photo's segmentation). nullopt when the sizes differ, either mask is empty, or the
// caudal centroid lies on the body's centroid along the axis. This is what the fit is told when the user has
// segmented the caudal fin: a body silhouette alone does not show which end is the head (E of the two facings
// differs by little, and the wrong one is lower for some fish).
std::optional<Facing> facingFromCaudal(const Mask& body, const Mask& caudal);

inline constexpr int kDefaultTopK = 12;
inline constexpr int kMaxTopK = 1000;
inline constexpr int kPaperIterations = 315;  // the paper's run
inline constexpr double kPaperEps = 0.001, kPaperStep = 0.00002;
inline constexpr double kMaxFitTilt = 45.0;   // degrees, |tilt| of a fitted placement
inline constexpr int kMaxTransformRounds = 4;

struct BlendFitOptions {
  FitMethod method = FitMethod::Simplex;
  Facing facing = Facing::Auto;
  double eps = kPaperEps;    // paper: central-difference step (> 0)
  double step = kPaperStep;  // paper: gradient step t (> 0)
  int iterations = -1;       // -1: the method's default (paper kPaperIterations, simplex SimplexDescentOptions);
                             // 0: the weights stay at the start, only the placement is fitted
  bool fitTilt = true;       // false: the axis stays horizontal (tilt 0; the rest of the placement is fitted)
  int topK = kDefaultTopK;   // 2..kMaxTopK
  std::vector<std::size_t> chosen;  // indices of the models to fit among (distinct, < models.size()); empty: all
  std::vector<double> start;  // one per model (finite, >= 0, some chosen one > 0); empty: uniform over the fitted
  glm::ivec2 photoSize{0};    // the frame of the placement (the photo the target mask came from); 0: the target's
  IterationCallback callback;  // after every iteration of every phase (one running count over phases and facings;
                               // w: one weight per model); false cancels
};

// The iteration budget of `options` (for a progress bar; a fit may stop earlier): per facing, paper N + 1
// transform phase, simplex its iterations + rounds; twice that for Facing::Auto.
int fitIterationBudget(const BlendFitOptions& options);

struct BlendFitResult {
  FitMethod method = FitMethod::Simplex;
  std::vector<double> weights;      // one per model (0 for those not fitted), on the simplex
  std::vector<std::size_t> fitted;  // indices of the models fitted (ascending), for the chosen facing
  BodyPlacement placement;          // in the photo's raster frame (photoSize)
  bool headRight = true;            // the chosen facing
  // Final E of each facing fitted (nullopt for a facing not fitted).
  std::optional<double> errorLeft, errorRight;
  std::vector<double> errors;               // the chosen facing's E: the start, then after each iteration
  std::vector<std::int64_t> evaluationsAt;  // evaluations done (all facings so far) when errors[i] was reached
  std::int64_t evaluations = 0;             // outlines evaluated, all facings and phases
  int iterations = 0;                       // of the chosen facing
  bool cancelled = false;
  bool oneHotWon = false;                   // step 4 replaced the optimised blend
  Mask silhouette;                          // the fitted outline drawn by the objective (target size)
  double iou = 0.0;                         // of `silhouette` against the target
  double seconds = 0.0;
};

// Throws fish::Error(Usage) for fewer than 2 models to fit (chosen), a bad chosen index, bad eps/step/iterations/
// topK, start weights of the wrong size; fish::Error(DataErr) for start weights negative, non-finite or 0 on every
// chosen model, and for a photo size < 1.
BlendFitResult fitBlendToMask(const std::vector<const CanonicalModel*>& models, SilhouetteObjective& objective,
                              const BlendFitOptions& options = {});

}  // namespace fish
