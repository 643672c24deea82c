#pragma once
// The fit's objective on the GPU: E = number of pixels where a rendered binary silhouette and the target mask
// differ (XOR count). For binary images sum (R - I)^2 over the pixels is exactly this count, so the paper's eps and
// step keep their meaning.
//
// The silhouette is a 2D triangle soup (e.g. the blended body proxy of geom/blend.h) in any 2D model frame. It is
// drawn with an orthographic side view into an offscreen R8 framebuffer of the target's size, placed by an affine
// Placement (model frame -> target pixels); by default the model's bounding box is mapped onto the target mask's
// bounding box (the paper's normalisation: the fitted weights then describe shape, not position or size).
//
// Pixel frame (as fish::Mask): x right, y down, origin at the top-left corner; pixel (c, r) covers the square
// [c, c+1] x [r, r+1] and is inside the silhouette when its centre (c + 0.5, r + 0.5) is inside a triangle (GL's
// rasterization rule; ties on an edge are resolved by the driver's top-left rule). Triangles may overlap and use
// either winding: the silhouette is their union.
//
// Needs a current GL 4.5 context for its whole life (construct, evaluate and destroy with it current). Every
// piece of GL state an evaluation changes is restored afterwards.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>

#include "geom/blend.h"
#include "geom/image.h"
#include "geom/optimize.h"

namespace fish::gl {

// Pixel rectangle [x0, x1) x [y0, y1) in the pixel frame above.
struct PixelBox {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  bool empty() const { return x1 <= x0 || y1 <= y0; }
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  bool operator==(const PixelBox&) const = default;
};

// Smallest box holding every inside pixel of `mask`; empty (all zero) for an empty mask.
PixelBox maskBounds(const Mask& mask);

// Affine map from a 2D model frame to target pixels (pixel frame above): pixel = scale * p + offset per component.
// A negative scale.y maps a y-up model frame onto the y-down pixel frame.
struct Placement {
  glm::dvec2 scale{1.0};
  glm::dvec2 offset{0.0};
  glm::dvec2 apply(glm::dvec2 p) const { return scale * p + offset; }
  bool operator==(const Placement&) const = default;
};

// The placement that maps the model box [modelMin, modelMax] onto the pixel edges of `target` (each axis scaled
// on its own). modelYUp: the model's y axis points up (its modelMax.y lands on target.y0). mirrorX: modelMin.x
// lands on target.x1 (a canonical fish, x tail -> snout, placed facing left). A degenerate model extent (max ==
// min on an axis) maps to the box's centre line on that axis.
Placement fitToBox(glm::dvec2 modelMin, glm::dvec2 modelMax, const PixelBox& target, bool modelYUp,
                   bool mirrorX = false);

// How the XOR pixels are counted (all give the same number; tests/gl/fit_bench.cpp times them):
enum class CountPath {
  Readback,        // render R8, glReadPixels of the region, count on the CPU
  OcclusionQuery,  // render R8, then a full-region pass that discards where silhouette and target agree, counted
                   // by a GL_SAMPLES_PASSED query
  Compute,         // render R8, then a compute shader XORs and reduces (shared-memory sums + atomicAdd into an SSBO)
};
std::string_view countPathName(CountPath path);  // "readback", "occlusion", "compute"
// The fastest path measured on llvmpipe (Mesa 22.3, LLVM 15, 2 cores, rasterizing in the calling thread as the fit
// does, see gl::preferSingleThreadedRasterizer): one E of the paper's setting (341x213, 80 triangles) took 122 us by
// read-back, 243 us by occlusion query, 307 us by compute shader (fit_bench). The read-back
// is only the target's bounding box (~36 k bytes) and the CPU loop vectorises; the other two pay for a second pass
// whose texelFetch per pixel costs more on llvmpipe than the copy.
inline constexpr CountPath kDefaultCountPath = CountPath::Readback;

class SilhouetteEvaluator {
 public:
  // `target`: 8-bit mask (0 outside, non-zero inside) at the fit resolution. modelYUp: the y axis of the model
  // frames passed to error()/render() points up (as geom's world frame and the canonical body frame do).
  // Throws fish::Error(DataErr) for an empty or all-zero target, fish::Error(Software) when a shader fails.
  explicit SilhouetteEvaluator(const Mask& target, bool modelYUp = true, CountPath path = kDefaultCountPath);
  ~SilhouetteEvaluator();
  SilhouetteEvaluator(const SilhouetteEvaluator&) = delete;
  SilhouetteEvaluator& operator=(const SilhouetteEvaluator&) = delete;

  // E for the triangles `indices` (3 per triangle, into `positions`, model frame), placed by fitToBox of the
  // positions' bounding box (over the indexed vertices) onto the target's bounding box. Throws fish::Error(DataErr)
  // for an index out of range, a count not a multiple of 3 or a non-finite position. No triangles: E = target area.
  std::uint64_t error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices);
  // The same with an explicit placement (the silhouette may then reach outside the target's box).
  std::uint64_t error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                      const Placement& placement);

  // The rendered silhouette as a mask of the target's size (255 inside), top row first, same placement rules.
  Mask render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices);
  Mask render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
              const Placement& placement);

  // fitToBox(bounds of the indexed positions, targetBox(), modelYUp, mirrorX()).
  Placement placementFor(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices) const;

  const Mask& target() const { return m_target; }
  const PixelBox& targetBox() const { return m_targetBox; }
  std::uint64_t targetArea() const { return m_targetArea; }
  CountPath countPath() const { return m_path; }
  void setCountPath(CountPath path) { m_path = path; }
  // Mirror the default placement in x (see fitToBox); off by default.
  bool mirrorX() const { return m_mirrorX; }
  void setMirrorX(bool mirror) { m_mirrorX = mirror; }
  std::uint64_t evaluations() const { return m_evaluations; }  // error() calls since construction

 private:
  // Clears `region` (target pixels) of frame `frame`'s silhouette framebuffer (0: whole target, 1: its bounding
  // box) and draws the triangles into it (state saved by the caller).
  void drawSilhouette(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                      const Placement& placement, const PixelBox& region, int frame);

  struct Impl;
  std::unique_ptr<Impl> m_impl;
  Mask m_target;  // 0 or 255
  PixelBox m_targetBox;
  std::uint64_t m_targetArea = 0;
  bool m_modelYUp = true;
  bool m_mirrorX = false;
  CountPath m_path = kDefaultCountPath;
  std::uint64_t m_evaluations = 0;
};

// ---- Fitting blend weights to a body mask (the paper's weight optimisation, body segment only) -----------------

// E(w) of the blended body silhouette against a target: fish::blendBodyOutline of the models' BodyBlendBasis
// (canonical frame, normalised by the weight sum), fish::outlineTriangles (2 K_c = 80 triangles), drawn by a
// SilhouetteEvaluator with the outline's bounding box mapped onto the target's (x tail -> snout to the right when
// headRight, else mirrored). Needs a current GL context for its whole life.
//
// Measured and dropped (fit_bench on llvmpipe): drawing the outline as one full-box pass whose fragment shader
// interpolates the outline's K_c + 2 stations per pixel (no triangles) cost 685 us per E against 175 us for the
// triangles (dynamically indexed uniform arrays are slow in llvmpipe's JIT); batching 23 evaluations into bands of
// one tall framebuffer (one flush and read-back) saved only 15 % (149 vs 175 us per E): the per-pixel work of the
// box (~36 k pixels at 341x213), not the per-flush cost, dominates.
class BodyBlendObjective {
 public:
  // models: at least one (fish::Error(Usage) otherwise); target as for SilhouetteEvaluator.
  BodyBlendObjective(const std::vector<const CanonicalModel*>& models, const Mask& target,
                     CountPath path = kDefaultCountPath);

  std::size_t models() const { return static_cast<std::size_t>(m_basis.models); }
  double operator()(std::span<const double> w);  // E(w); one weight per model (Usage otherwise)
  Mask render(std::span<const double> w);        // the silhouette of w at the target's size
  bool headRight() const { return !m_evaluator.mirrorX(); }
  void setHeadRight(bool right) { m_evaluator.setMirrorX(!right); }
  // Joint alignment: the outline drawn as a model with this frame tilt (fish::placeInBox with a tilt, placed on the
  // CPU, then drawn with an identity placement); 0 (the default): the evaluator's bounding-box placement.
  double tiltDegrees() const { return m_tilt; }
  void setTiltDegrees(double degrees) { m_tilt = degrees; }
  SilhouetteEvaluator& evaluator() { return m_evaluator; }

 private:
  void triangles(std::span<const double> w);

  BodyBlendBasis m_basis;
  SilhouetteEvaluator m_evaluator;
  RasterBox m_box;      // the target's bounding box (maskBox), for the tilted placement
  double m_tilt = 0.0;
  std::vector<glm::dvec2> m_outline, m_placed, m_triangles;
  std::vector<glm::vec2> m_positions;
  std::vector<std::uint32_t> m_indices;
};

inline constexpr std::string_view kPaperMethod = "paper";      // fish::paperGradientDescent
inline constexpr std::string_view kSimplexMethod = "simplex";  // fish::simplexDescent (the default)
inline constexpr double kMaxFitTilt = 20.0;  // degrees

struct BodyFitOptions {
  std::string method = std::string(kSimplexMethod);
  double eps = 0.001;      // paper: central-difference step
  double step = 0.00002;   // paper: gradient step t
  int iterations = -1;     // -1: the method's default (paper 315, simplex SimplexDescentOptions::iterations);
                           // 0: no optimisation, the uniform start is the result (the baseline)
  CountPath path = kDefaultCountPath;
  // Simplex only: also fit the frame tilt (joint 2D alignment; the paper keeps the axis horizontal). The weights are
  // fitted at tilt 0, then the tilt by a pattern search (steps 2, 1, ... 1/16 degree, |tilt| <= kMaxFitTilt) with the
  // weights held, then the weights again from there with a fine probe, then the tilt once more with fine steps. Each
  // phase only accepts strict decreases of E.
  bool jointTilt = true;
  std::vector<double> start;  // starting weights (finite, >= 0, sum > 0; else DataErr); empty: uniform 1/N
  IterationCallback callback;  // progress / cancel, as for the optimisers
};

struct BodyFitResult {
  std::string method;
  std::vector<double> weights;  // as the method returns them (paper: unconstrained; simplex: on the simplex)
  std::vector<double> errors;   // E(w0), then E after each iteration
  std::int64_t evaluations = 0;
  int iterations = 0;
  bool cancelled = false;
  bool headRight = true;        // facing chosen for the target (the lower E of both at the uniform start)
  double tiltDegrees = 0.0;     // the fitted frame tilt (0 unless jointTilt found a better one)
  // evaluationsAt[i]: objective evaluations done when errors[i] was reached (the facing test included), so E can be
  // plotted against cost.
  std::vector<std::int64_t> evaluationsAt;
  Mask silhouette;              // the fitted silhouette, target size
  double iou = 0.0;             // of `silhouette` against the target
  double seconds = 0.0;         // optimisation only (no context or model loading)
};

// Fits weights for `models` (>= 1) to `target` from options.start (default uniform). Throws fish::Error(Usage) for an
// unknown method or bad eps/step/iterations, fish::Error(DataErr) for a bad target (see SilhouetteEvaluator).
BodyFitResult fitBodyBlend(const std::vector<const CanonicalModel*>& models, const Mask& target,
                           const BodyFitOptions& options = {});

}  // namespace fish::gl
