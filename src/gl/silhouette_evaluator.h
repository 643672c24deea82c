#pragma once
// The fit's objective on the GPU: E = number of pixels where a rendered binary silhouette and the target mask
// differ (XOR count). For binary images sum (R - I)^2 over the pixels is exactly this count, so the paper's eps and
// step keep their meaning.
//
// A silhouette is a 2D triangle soup in target pixels, drawn into an offscreen framebuffer of the target's size.
// Where it sits (the model's placement) is decided by the caller: fish::fitBlendToMask places the blended body
// outline (geom/fit.h) and GpuSilhouetteObjective below draws it.
//
// Pixel frame (as fish::Mask, the raster frame of geom/blend.h): x right, y down, origin at the top-left corner;
// pixel (c, r) covers the square [c, c+1] x [r, r+1] and is inside the silhouette when its centre (c + 0.5, r + 0.5)
// is inside a triangle (GL's rasterization rule; ties on an edge are resolved by the driver's top-left rule).
// Triangles may overlap and use either winding: the silhouette is their union.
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

#include "geom/fit.h"
#include "geom/image.h"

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

// How the XOR pixels of one silhouette are counted (all give the same number; tests/gl/fit_bench.cpp times them):
enum class CountPath {
  Readback,        // render R8, glReadPixels of the region, count on the CPU
  OcclusionQuery,  // render R8, then a full-region pass that discards where silhouette and target agree, counted
                   // by a GL_SAMPLES_PASSED query
  Compute,         // render R8, then a compute shader XORs and reduces (shared-memory sums + atomicAdd into an SSBO)
};
std::string_view countPathName(CountPath path);  // "readback", "occlusion", "compute"
// The fastest single-silhouette path measured on llvmpipe (Mesa 22.3, LLVM 15, 2 cores, rasterizing in the calling
// thread as the fit does, see gl::preferSingleThreadedRasterizer): one E of the paper's setting (341x213, 80
// triangles) took 122 us by read-back, 243 us by occlusion query, 307 us by compute shader (fit_bench). The
// read-back is only the region that can differ and the CPU loop vectorises; the other two pay for a second pass
// whose texelFetch per pixel costs more on llvmpipe than the copy. A batch of nearby polygons (polygonErrors()) costs
// far less per E (fit_bench, 23 probes of one paper iteration: 5 to 6 times less than one E per draw): llvmpipe's
// time goes into the pixels drawn and the triangles set up, and the batch draws one silhouette plus the thin quads
// that cover a pixel centre. On llvmpipe the CPU's scanline count (fish::CpuSilhouetteObjective) is faster still.
inline constexpr CountPath kDefaultCountPath = CountPath::Readback;

class SilhouetteEvaluator {
 public:
  // At most this many polygons share one draw in polygonErrors(): one bit each of an R32UI framebuffer.
  static constexpr std::size_t kBatchBits = 32;

  // `target`: 8-bit mask (0 outside, non-zero inside) at the fit resolution. Throws fish::Error(DataErr) for an
  // empty or all-zero target, fish::Error(Software) when a shader fails.
  explicit SilhouetteEvaluator(const Mask& target, CountPath path = kDefaultCountPath);
  ~SilhouetteEvaluator();
  SilhouetteEvaluator(const SilhouetteEvaluator&) = delete;
  SilhouetteEvaluator& operator=(const SilhouetteEvaluator&) = delete;

  // E for the triangles `indices` (3 per triangle, into `positions`, target pixels) by countPath(). Throws
  // fish::Error(DataErr) for an index out of range, a count not a multiple of 3 or a non-finite position. No
  // triangles: E = target area.
  std::uint64_t error(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices);
  // E of several polygons at once (their even-odd interiors, target pixels), all with the same number of vertices
  // n >= 3, vertex i of each corresponding to vertex i of the others. In groups of kBatchBits: polygon 0 of a group
  // is drawn as a triangle fan and every other polygon k as the quads (p_i, p_i+1, q_i+1, q_i) between its edges and
  // polygon 0's, each triangle toggling bit 31 (the fan) or bit k (the quads) of an R32UI framebuffer by a logical
  // XOR: the parity of the fan is polygon 0's interior, the parity of the quads the XOR of the two interiors (their
  // boundaries add up to both polygons' boundaries). One draw and one read-back per group; out[k] = pixels where
  // polygon k's interior and the target differ. For nearby polygons (the probes of an iteration) the quads are thin,
  // so a group costs little more than one silhouette. Equal to error() of a triangulation of a simple polygon (up to
  // the driver's tie-breaking for centres on an edge). DataErr for polygons of different sizes, fewer than 3
  // vertices or a non-finite vertex; Usage for `out` of another size.
  void polygonErrors(std::span<const std::span<const glm::vec2>> polygons, std::span<std::uint64_t> out);

  // The rendered silhouette as a mask of the target's size (255 inside), top row first.
  Mask render(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices);

  const Mask& target() const { return m_target; }
  const PixelBox& targetBox() const { return m_targetBox; }
  std::uint64_t targetArea() const { return m_targetArea; }
  CountPath countPath() const { return m_path; }
  void setCountPath(CountPath path) { m_path = path; }
  std::uint64_t evaluations() const { return m_evaluations; }  // silhouettes counted since construction

 private:
  // Clears `region` (target pixels) of frame `frame`'s silhouette framebuffer (0: whole target, 1: its bounding
  // box) and draws the triangles into it (state saved by the caller).
  void drawSilhouette(std::span<const glm::vec2> positions, std::span<const std::uint32_t> indices,
                      const PixelBox& region, int frame);
  void polygonErrorsGroup(std::span<const std::span<const glm::vec2>> polygons, std::span<std::uint64_t> out);

  struct Impl;
  std::unique_ptr<Impl> m_impl;
  Mask m_target;  // 0 or 255
  PixelBox m_targetBox;
  std::uint64_t m_targetArea = 0;
  CountPath m_path = kDefaultCountPath;
  std::uint64_t m_evaluations = 0;
};

// fish::SilhouetteObjective on the GPU: a batch of placed body outlines goes through
// SilhouetteEvaluator::polygonErrors (32 per draw); one outline alone, and render(), draw it as fish::outlineTriangles
// (2 K_c = 80 triangles). Needs a current GL context for its whole life.
class GpuSilhouetteObjective final : public SilhouetteObjective {
 public:
  explicit GpuSilhouetteObjective(const Mask& target, CountPath path = kDefaultCountPath);
  const Mask& target() const override { return m_evaluator.target(); }
  void errors(std::span<const std::vector<glm::dvec2>> outlines, std::span<double> out) override;
  Mask render(const std::vector<glm::dvec2>& outline) override;
  SilhouetteEvaluator& evaluator() { return m_evaluator; }
  // errors() one outline at a time through SilhouetteEvaluator::error (countPath(), outlineTriangles) instead of
  // the batch.
  void setBatched(bool batched) { m_batched = batched; }

 private:
  void triangles(const std::vector<glm::dvec2>& outline, std::vector<glm::vec2>& out);

  SilhouetteEvaluator m_evaluator;
  bool m_batched = true;
  std::vector<glm::dvec2> m_tris;
  std::vector<std::vector<glm::vec2>> m_soups;  // float copies (triangles, or the polygons for the batch)
  std::vector<std::span<const glm::vec2>> m_spans;
  std::vector<std::size_t> m_batchIndex;
  std::vector<std::uint32_t> m_indices;
  std::vector<std::uint64_t> m_counts;
};

}  // namespace fish::gl
