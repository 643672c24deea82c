#pragma once
// Blendshapes of the paper (Tamiya & Dobashi): database models -> one canonical layout -> weighted average ->
// a FishModel again (meshed by fish::bodyMesh / fish::finMeshes, written by io::saveModel like any other model).
// Plus the cheap body-only path of the weight fitting: a side-view silhouette outline of the blended body.
//
// Canonical frame (2D, "body lengths"): x along the body axis from the tail end (x = 0) to the snout (x = 1),
// y along the axis normal pointing up in the photo, both divided by the body length L = |snout - tail| (photo px).
// A fish facing left is mirrored into this frame (x always runs tail -> snout), so left and right facing fish
// blend. Section depth v (world z before depthScale, see fish_model.h) is also divided by L.
#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <glm/mat2x2.hpp>
#include <glm/vec2.hpp>

#include "fish_model.h"
#include "image.h"
#include "moments.h"
#include "part.h"

namespace fish {

// ---- Canonical layout -----------------------------------------------------------------------------------------
inline constexpr int kCanonSections = 40;        // K_c sections at x = (k + 0.5) / K_c
inline constexpr int kCanonSectionPoints = 8;    // M_c control points per section (orientation of BodySection)
inline constexpr int kCanonSectionSamples = 32;  // S of the loft (ModelParams::sectionSamples) fromCanonical uses
inline constexpr int kCanonOutlinePoints = 64;   // body outline: points ON the curve, by arc length
inline constexpr int kCanonFinRootPoints = 32;   // fin outline: points ON the root, by arc length
inline constexpr int kCanonFinEdgePoints = 64;   // fin outline: points ON the free edge, by arc length
inline constexpr int kCanonFinPoints = kCanonFinRootPoints + kCanonFinEdgePoints;  // see CanonicalFin::outline
inline constexpr int kCanonBodyTexW = 256, kCanonBodyTexH = 128;  // body texture, see CanonicalModel::bodyTexture
inline constexpr int kCanonFinTex = 64;          // fin texture, kCanonFinTex x kCanonFinTex RGBA
// The fin kinds in their fixed slot order (CanonicalModel::fins[i] is kind kCanonFinKinds[i]).
inline constexpr std::array<Part, 6> kCanonFinKinds = {Part::Dorsal, Part::Adipose, Part::Caudal,
                                                        Part::Anal,   Part::Pelvic,  Part::Pectoral};

// Where the canonical model sits in a photo (what toCanonical takes away and fromCanonical puts back).
struct CanonicalFrame {
  int photoWidth = 0, photoHeight = 0;  // photo px, > 0
  glm::dvec2 tail{0.0};                 // photo px: axis point of x = 0
  double length = 0.0;                  // body length L, photo px, > 0
  bool headRight = true;                // BodyAxis::headRight
  double tiltDegrees = 0.0;             // BodyAxis::tiltDegrees (direction from headRight + tilt, see BodyAxis)
  bool operator==(const CanonicalFrame&) const = default;
};

struct CanonicalSection {
  double offset = 0.0;  // centre's offset along the axis normal (up), body lengths; centre = axis point + offset
  double a = 0.0, b = 0.0;  // the build ellipse's radii (BodySection::a, b), body lengths
  std::array<glm::dvec2, kCanonSectionPoints> shape{};  // section-local (u, v) control points, body lengths
  bool operator==(const CanonicalSection&) const = default;
};

struct CanonicalFin {
  bool present = false;  // false: the model has no fin of this kind; the fin is then CanonicalFin{}
  bool paired = false;   // pectoral and pelvic: mirrored twin (FinModel::paired)
  // Fin-local frame, body lengths: origin = base line midpoint, x = unit base direction, y = x turned a quarter
  // turn counter-clockwise in the canonical frame; the base ends are ordered so the fin's outline centroid lies on
  // the +y side (base start at (-baseHalf, 0), base end at (+baseHalf, 0)).
  // Outline, points on the curve: outline[0 .. kCanonFinRootPoints - 1] are the fin's root, from the base start to
  // the base end, equal arc length apart (both ends included); the remaining kCanonFinEdgePoints run round the free
  // edge from the base end back to the start, equal arc length apart (ends excluded). So blends pair root with
  // root and free edge with free edge. The root is, of the two outline arcs between the base ends, the one along
  // the body, as attachFins found it: for a flank fin (below) the one towards the head (larger mean x), else the one
  // nearer the body's side-view silhouette (mean distance). Counter-clockwise for a fin wholly on the +y side;
  // a fin may straddle its base line (a pelvic fin lying along the belly), then it may run either way.
  // blend() moves the points when it re-attaches a fin (see there): they are then no longer equally spaced.
  std::array<glm::dvec2, kCanonFinPoints> outline{};
  double baseHalf = 0.0;      // half the base line's length, body lengths
  glm::dvec2 attach{0.0};     // base midpoint in the canonical frame (x along the axis, y offset up)
  glm::dvec2 baseDir{1.0, 0.0};  // fin-local x in the canonical frame (unit; re-normalised after blending)
  double depth = 0.0;         // FinModel::depth / L
  // FinModel::settings with along/up in body lengths and tilt counter-clockwise in the canonical frame (the sign of
  // a left-facing fish's tilt is flipped with the mirror); opening unchanged.
  FinSettings settings;
  // RGBA kCanonFinTex^2 over the fin-local bounding box of `outline` (row 0 = max y, column 0 = min x), texel
  // centres sampled bilinearly from the fin texture.
  Image texture;
  // How the root (outline[0 .. kCanonFinRootPoints - 1]) sits on the body, in body coordinates: what blend()
  // re-attaches a fin by. They refer to the model's side-view body silhouette: the loft's z = 0 outline, i.e. the
  // tail tip, the lowest ring sample of sections 0..K_c-1 (at x = (k + 0.5) / K_c), the snout tip, the highest ring
  // samples back to section 0, joined by straight lines (lo(x) below and hi(x) above; they meet at the tips):
  //  - rootOutline[r]: where on that outline the root point's nearest outline point lies: tau = +x on the upper
  //    side (hi), -x on the lower one (lo), so a caudal root crossing the tail tip runs continuously through
  //    tau ~ 0; except that along the two end segments (tail tip to the first station, last station to the snout
  //    tip) x is replaced by the same x range spread evenly over the segment's length, so that a caudal root up a
  //    steep tail end keeps its spacing. Used for fins attached along the outline: median fins, and paired fins
  //    outside the body's outline (most pelvic fins).
  //  - rootBody[r]: (x, h) of the root point, h = (y - lo(xc)) / (hi(xc) - lo(xc)) its height fraction between the
  //    lower and upper silhouette at xc = x clamped to the section stations [0.5 / K_c, 1 - 0.5 / K_c]. Used for
  //    fins on the flank.
  //  - flank: the builder's test for a fin on the flank (attachFins): the outline's centroid lies inside the body
  //    outline (a pectoral fin, usually).
  // The small offsets between a built fin's root and its body (the builder's 3 px base band, segmentation gaps)
  // are not kept: a blend puts the root exactly on the blended body.
  std::array<double, kCanonFinRootPoints> rootOutline{};
  std::array<glm::dvec2, kCanonFinRootPoints> rootBody{};
  bool flank = false;
  bool operator==(const CanonicalFin&) const = default;
};

struct CanonicalModel {
  CanonicalFrame frame;
  double depthRatio = 0.5, depthScale = 1.0;  // ModelParams
  std::array<CanonicalSection, kCanonSections> sections{};
  // Body outline spline: kCanonOutlinePoints points on the curve, canonical frame, starting at the snout-most
  // point, counter-clockwise in the canonical frame (i.e. over the back first), equal arc length apart.
  std::array<glm::dvec2, kCanonOutlinePoints> outline{};
  double fitMeanError = 0.0, fitMaxError = 0.0;  // of the body outline fit, body lengths
  // RGBA kCanonBodyTexW x kCanonBodyTexH: texel (i, j) samples the body texture at x = (i + 0.5) / W and normalised
  // height h = 1 - (j + 0.5) / H between the body's lower (h = 0) and upper (h = 1) silhouette points at that x
  // (section extremes interpolated along x; towards the tips they shrink linearly to the tip points).
  Image bodyTexture;  // empty when the model has no body texture
  std::array<CanonicalFin, kCanonFinKinds.size()> fins{};
  bool operator==(const CanonicalModel&) const = default;
};

// Resamples a built model (fish::checkModel must pass: DataErr otherwise) into the canonical layout: sections
// interpolated linearly along x (centre offset, a, b, control points; a model built with K = K_c copies its sections
// exactly; beyond a model's first/last section the size shrinks as sqrt(distance) to zero at the outline's tip; a
// control point count other than M_c is refitted: sampled and least-squares fitted), the outline and fin outlines
// resampled by arc length (a fin's root and free edge each, see CanonicalFin::outline), fin roots in body
// coordinates over the model's own side-view silhouette (its loft apexes as tips), fins into their kind's slot (a
// second fin of one kind: DataErr), textures resampled bilinearly.
CanonicalModel toCanonical(const FishModel& model);

struct FromCanonicalOptions {
  // Placement; default (photoWidth == 0): the canonical model's own frame.
  CanonicalFrame frame{};
  int sectionSamples = kCanonSectionSamples;  // ModelParams::sectionSamples of the result
  // Stretch of the canonical y axis (heights: section offsets, u and a, outline and fin points), > 0: the aspect
  // term of a fitted placement (BodyPlacement::heightScale, placementOptions). Depth (v, b) and fin depths keep the
  // length scale.
  double heightScale = 1.0;
};
// A FishModel that fish::checkModel accepts: params.sections = K_c, sectionPoints = M_c, outline/fin splines that
// interpolate the canonical points (control points solved from the cyclic interpolation system), fin base lines and
// depths from the canonical fins (attachFins is NOT re-run: a blend's fins are already re-attached by blend()),
// photo-size textures painted from the canonical textures (alpha = inside the outline). Throws fish::Error(DataErr)
// for a frame with a non-positive size or length, or non-finite numbers.
FishModel fromCanonical(const CanonicalModel& model, const FromCanonicalOptions& options = {});

// Weighted average of every canonical quantity (textures per channel, rounded to nearest).
//  - weights: one per model, finite and >= 0, sum > 0, else fish::Error(DataErr); models empty or a size mismatch:
//    fish::Error(Usage).
//  - normalise: divide by the sum (an affine blend). Without it the raw weighted sum: the same shape (canonical
//    quantities are in body lengths, so they are always the affine blend), the whole fish scaled by the sum
//    (frame.length *= sum, growing from the tail point).
//  - Missing-fin rule: fin kind f is blended among the models that have it, their weights renormalised to sum 1
//    among themselves; it is present in the result only when those models' share of the total weight,
//    sum_{has f} w_i / sum_i w_i, is >= 1/2 (so a fin that half the blend has is kept).
//  - paired, flank: of the present models, the weighted majority (ties: paired; flank).
//  - Fins re-attached: when two or more models have a weight > 0, every present fin's root is rebuilt on the
//    blended body from the blended body coordinates (CanonicalFin::rootOutline / rootBody), so no fin floats off or
//    sinks into a body that is not its own:
//      median fins (dorsal, adipose, caudal, anal): the root samples go onto the blended side-view outline at their
//        blended tau;
//      paired fins along the outline: the same, then the fin's depth is the builder's (the body surface's depth at
//        the base midpoint, kPairedFinInset inside the outline) and the samples move up or down, at their x, onto
//        the outline of the body's slice at that depth (where the surface is that deep), so the root touches the
//        surface in 3D instead of standing off the belly;
//      flank fins: the samples go to their blended (x, h) on the blended body; the depth is the midrange of the
//        body surface's depth under them (kPairedFinInset-clamped), halving the planar fin's unavoidable mismatch
//        on a curved flank.
//    The root points (outline[0 .. kCanonFinRootPoints - 1]) are put there, evenly spaced along the rebuilt root
//    (blended samples bunch up where a built root curled away from its body); the new base line joins its ends
//    (attach, baseDir, baseHalf follow; the fin-local outline is carried over into the new frame); the free edge
//    moves with the root point at its place along the base (so the fin keeps its height above its root; what
//    overhangs the base's ends, a caudal fin's lobes, moves with that end and keeps its size). The texture of a
//    re-attached fin is sampled through mean value coordinates of its outline from each contributor's fin (the
//    outlines correspond point for point), so it follows the outline wherever the blend and re-attachment put it.
//  - frame: the frame of the model with the largest weight (the first such); depthRatio/depthScale blended
//    (always normalised).
// A weight of exactly 1 on one model and 0 on the others returns that model bit for bit (0 * x + 1 * y == y; its
// fins are its own, so they are not re-attached). Hence the first step away from a one-hot weight moves each fin's
// root by the offset the builder left (up to ~3 px), and a paired fin along the belly up onto the surface.
CanonicalModel blend(const std::vector<const CanonicalModel*>& models, const std::vector<double>& weights,
                     bool normalise = true);

// ---- Body-only fitting path -----------------------------------------------------------------------------------
// Side-view silhouette of the lofted body: for each section, the highest and lowest of its kCanonSectionSamples
// ring samples (offset + u, canonical frame) — the loft joins ring sample j to j of the next ring, so these polygon
// vertices are the silhouette of fromCanonical + bodyMesh — plus the tail and snout tip points (the loft's apexes).
struct BodyBlendBasis {
  int models = 0;
  // Per model `stride` doubles: [0, K_c*S) ring sample heights y = offset + u (section k, sample j at k*S + j),
  // then tail tip (x, y), snout tip (x, y). Ring samples are linear in the control points, so blending these equals
  // sampling the blended sections.
  static constexpr int kRingValues = kCanonSections * kCanonSectionSamples;
  static constexpr int stride = kRingValues + 4;
  std::vector<double> data;  // models * stride
};
BodyBlendBasis makeBodyBlendBasis(const std::vector<const CanonicalModel*>& models);

// Blended body outline in the canonical frame: tail tip, the lower points of sections 0..K_c-1 (x = (k + 0.5)/K_c),
// the snout tip, the upper points of sections K_c-1..0. Closed (last != first), 2 K_c + 2 points, counter-clockwise
// in the canonical frame (y up). out is resized (no allocation after the first call).
// w: one per model, any finite values (negative allowed: the paper's unconstrained descent), normalised here by their
// sum when `normalise` (a sum of 0 then gives an empty outline), else used as is (the outline scaled by sum w about
// the tail point, as blend(normalise = false) scales the fish). Size mismatch: fish::Error(Usage).
void blendBodyOutline(const BodyBlendBasis& basis, std::span<const double> w, bool normalise,
                      std::vector<glm::dvec2>& out);

// Triangles covering the outline polygon of blendBodyOutline (a strip of 2 (K_c - 1) quads between the lower and
// upper points + one triangle per tip; 2 K_c triangles), as a flat list of 3 * 2 K_c points, counter-clockwise where
// the outline is simple. Same frame as the input. For a GPU rasteriser; the union of the triangles is the polygon.
void outlineTriangles(const std::vector<glm::dvec2>& outline, std::vector<glm::dvec2>& out);

// Raster frame of masks: x right, y down, the W x H image covers [0, W] x [0, H], pixel (i, j) has its centre at
// (i + 0.5, j + 0.5). (Photo px + 0.5.) A pixel is inside a polygon when its centre is (even-odd rule; a centre
// exactly on a left edge is inside, on a right edge outside: the top-left rule of GPUs for vertical spans).
struct RasterBox {
  double x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // raster frame, x0 < x1, y0 < y1
  bool operator==(const RasterBox&) const = default;
};
// Bounding box of a mask's inside pixels (pixel squares): [minx, maxx + 1] x [miny, maxy + 1]. Empty mask: DataErr.
RasterBox maskBox(const Mask& mask);

// ---- Placement of the body silhouette (the fit's alignment) --------------------------------------------------
// Where a canonical model lands in a raster frame: a similarity (translation, rotation, one scale) of the canonical
// frame whose y axis is first stretched by heightScale (the aspect term), x mirrored when facing left:
//   raster = tail + length * (s (x cos t + hs y sin t), x sin t - hs y cos t),  s = +1 facing right, -1 left,
// t = tiltDegrees in the BodyAxis convention (positive puts the snout lower in the image, either facing), hs =
// heightScale. This is exactly where fromCanonical puts a model for the frame {tail - 0.5 (photo px), length,
// headRight, tilt} and that heightScale (placementOptions), so a model placed by placeBlend has the placed
// outline as its side-view silhouette. The paper does not specify any normalisation of the model against the
// target; the fit (geom/fit.h) initialises this placement from the target's moments and optimises it with the
// weights.
struct BodyPlacement {
  bool headRight = true;
  double tiltDegrees = 0.0;
  double length = 1.0;       // raster px per body length, > 0
  double heightScale = 1.0;  // > 0
  glm::dvec2 tail{0.0};      // raster position of canonical (0, 0)
  glm::dvec2 apply(glm::dvec2 canonical) const;
  void apply(const std::vector<glm::dvec2>& canonical, std::vector<glm::dvec2>& out) const;  // out resized
  // The linear part: raster = tail + linear() * canonical (columns: the images of canonical x and y).
  glm::dmat2 linear() const;
  bool valid() const;  // finite, length > 0, heightScale > 0
  bool operator==(const BodyPlacement&) const = default;
};

// fromCanonical's frame and height scale for a placement in a width x height photo (photo px = raster - 0.5).
// DataErr for an invalid placement or a size <= 0.
FromCanonicalOptions placementOptions(const BodyPlacement& placement, int width, int height);

// The placement that puts a canonical outline of moments `model` (canonical frame, heightScale 1) onto a target of
// moments `target` (raster frame): the placed outline's centroid on the target's centroid + shift, its area the
// target's times lengthFactor^2, canonical y stretched by heightScale, axis at tiltDegrees. Degenerate input (an
// area <= 0, non-finite numbers, heightScale or lengthFactor <= 0): an invalid placement (length 0).
BodyPlacement momentPlacement(const ShapeMoments& model, const ShapeMoments& target, bool headRight,
                              double tiltDegrees, double heightScale = 1.0, double lengthFactor = 1.0,
                              glm::dvec2 shift = glm::dvec2(0.0));

// The placement whose drawn canonical polygon has exactly the bounding box `box` (raster frame) at the given tilt
// and facing (hs and length solved for the box's aspect; |tilt| < 45); nullopt for a degenerate polygon or box or
// when no positive hs fits (a box flatter than tan |tilt|). For making test targets of a known placement.
std::optional<BodyPlacement> placementForBox(const std::vector<glm::dvec2>& canonical, const RasterBox& box,
                                             bool headRight, double tiltDegrees = 0.0);
// placementForBox(...)->apply(canonical); out empty when there is none.
void placeInBox(const std::vector<glm::dvec2>& canonical, const RasterBox& box, bool headRight,
                std::vector<glm::dvec2>& out);
void placeInBox(const std::vector<glm::dvec2>& canonical, const RasterBox& box, bool headRight, double tiltDegrees,
                std::vector<glm::dvec2>& out);

// A fitted blend as a model: the blend of `weights` (finite, >= 0, sum > 0, else DataErr; normalised by the sum)
// placed in a width x height photo by `placement` (raster frame of the photo): fromCanonical(blend(...),
// placementOptions(...)). Its body's side-view silhouette is blendBodyOutline of the same weights placed by
// `placement`. `fishmodel fit -o` and the editor's fit both save through it.
FishModel placeBlend(const std::vector<const CanonicalModel*>& models, std::span<const double> weights,
                     const BodyPlacement& placement, int width, int height);

// CPU rasteriser (the oracle the GPU count is compared with): pixel-centre sampling, even-odd rule (above).
Mask rasterizePolygon(const std::vector<glm::dvec2>& raster, int width, int height);
// Union of triangles (flat list, 3 points each, raster frame), each by the same pixel-centre rule: the oracle for a
// GPU rendering of outlineTriangles or of a projected mesh.
Mask rasterizeTriangles(const std::vector<glm::dvec2>& triangles, int width, int height);

// A target mask prepared for fast XOR counts: per-row prefix sums, so a polygon's XOR count costs
// O(rows * edges) without rasterising. Empty mask (no inside pixel), all foreground, or zero size:
// fish::Error(DataErr).
struct XorTarget {
  int width = 0, height = 0;
  std::uint64_t area = 0;
  RasterBox box;                       // maskBox of the target
  std::vector<std::uint32_t> prefix;   // (width + 1) per row: inside pixels of the row left of column i
};
XorTarget makeXorTarget(const Mask& target);
// Pixels where the polygon's rasterisation (rasterizePolygon) and the target differ: sum (R - I)^2 for binary
// images. Equal to xorCount(rasterizePolygon(raster, w, h), target).
std::uint64_t cpuSilhouetteXor(const std::vector<glm::dvec2>& raster, const XorTarget& target);
// Pixels where two same-size masks differ (size mismatch: Usage).
std::uint64_t xorCount(const Mask& a, const Mask& b);

}  // namespace fish
