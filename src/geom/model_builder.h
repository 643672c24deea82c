#pragma once
// photo contours -> least-squares splines -> body axis -> elliptical cross-sections -> lofted body + flat fins.
// Entry points shared by the editor and the CLI. Everything here is plain math on fish types (no GL, no OpenCV).
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "contour.h"
#include "fish_model.h"
#include "mesh.h"
#include "project.h"

namespace fish {

// Builds the model from a segmented project (the body must be segmented; fins are optional). Uses each part's
// contour and texture; the photo frame is the body mask's size (the photo's, when the project has one, must match).
// Throws fish::Error(DataErr) for a contour with fewer than 16 points, a self-intersecting fitted outline, a part
// mask touching the photo border, fins without a body, a body not segmented; fish::Error(Usage) for params out of
// range. Fin settings start at zero (thickness: the default). The body and fin textures get their colours filled
// under the transparent texels (fillTransparentColors, texture_fill.h). No eye (seg::detectEye finds one).
FishModel buildModel(const Project& project, const ModelParams& params);

// Re-derives axis, sections and fin attachment (attachFins) from model.bodyOutline, the fins' outlines and
// model.params (after a parameter change); keeps fin outlines, settings and textures. Discards section edits.
void rebuildSections(FishModel& model);

// Recomputes every fin's base line and depth from the current body outline and sections (call after editing
// sections or the outline; moveSectionControlPoint does it itself). Base line rule, per fin:
//  - a fin whose outline's area centroid lies outside the body outline (dorsal, caudal, anal, most pelvic fins):
//    the ends of the longest cyclic run of fin-outline samples (1 px apart) within 3 px (plus the smallest
//    fin-to-body distance) of the body outline;
//  - a fin lying on the flank (centroid inside the body outline, e.g. a pectoral fin): the longest run of samples
//    within 15 % of the fin's axial extent from its snout-most point (a pectoral fin's root points at the head).
// Depth: 0 for median fins; for paired fins the body surface's v (section units) at the base midpoint,
// interpolated linearly between the two nearest sections, with the midpoint kept 10 % of the section's half-height
// inside the outline (a pelvic fin's base is on the belly outline, where the depth is 0: the fin and its twin
// would share one plane).
void attachFins(FishModel& model);

// Only the depth part of attachFins (cheap; base lines unchanged), for the per-drag path.
void updateFinDepths(FishModel& model);

// Validates params (ranges in fish_model.h); throws fish::Error(Usage) naming the bad one.
void checkParams(const ModelParams& params);

// Validates a fin's settings: finite, thickness in kMin..kMaxFinThicknessPercent; throws fish::Error(Usage).
void checkFinSettings(const FinSettings& settings);

// "paper" / "natural", as on the command line and in model files.
std::string_view depthProfileName(DepthProfile p);
std::optional<DepthProfile> parseDepthProfile(std::string_view name);

// Validates a model from outside (a model file): photo size, params (ranges above), finite numbers everywhere,
// K sections of M control points each, a non-degenerate axis, fins of fin kinds with at least 3 outline points and
// valid settings (checkFinSettings), textures empty or photo-sized RGBA, an eye with a radius in (0, photo size]. Throws fish::Error(DataErr) naming the first bad field.
void checkModel(const FishModel& model);

// Contour (integer pixel centres, see contour.h) -> outline points for fitting: each point moved 0.5 px outward
// along the contour normal, so the polygon follows the mask's pixel edges rather than its boundary pixels' centres
// (without this a model's silhouette is half a pixel thinner than its mask all round).
std::vector<glm::dvec2> outlinePointsFromContour(const Contour& contour);

// Axis of a body outline (photo px): the principal axis of the outline's area (second moments), oriented by the
// head direction, tilted by params.tiltDegrees when given. An automatic tilt beyond 20 degrees, or one from a
// nearly round outline (principal moments within a factor 1.5), is taken as 0 (the paper assumes a horizontal
// fish; such a tilt is the fins' doing, not the body's). Head direction: params.headRight when given; else, with
// a caudal fin outline, the end away from it; else headRightFromOutline.
BodyAxis computeBodyAxis(const ClosedBSpline& outline, const ModelParams& params,
                         const std::optional<glm::dvec2>& caudalCentroid = std::nullopt);

// Head direction of an outline alone (no caudal fin known), for an outline lying roughly along the photo x axis:
// the thickness profile across the axis (height of the outline at 64 stations) decides.
//  1. A caudal peduncle: the most prominent interior valley of the profile (a station thinner than both the
//     thickest station between it and the nearer end and the thickest one on the other side, by at least 15 % of
//     the maximum) lying in an outer third marks the tail end. Masks that include the caudal fin show one.
//  2. Otherwise the thicker end is the head: mean height over the outer 20 % at each end.
bool headRightFromOutline(const ClosedBSpline& outline);

// Cross-section spline of an ellipse with semi-axes a (u) and b (v), M control points, in the orientation of
// BodySection::shape (starts at the top, turns towards +v).
ClosedBSpline ellipseSection(double a, double b, int controlPoints);

// Largest v of a section curve at section-local u (0 when u is outside the curve), from 128 samples of the curve.
// With `inset` > 0, u is first clamped into the curve's u range shrunk by that fraction of its half-extent at both
// ends. Units: those of the curve (photo px for a BodySection, body lengths for a canonical one).
double sectionDepthAt(const ClosedBSpline& shape, double u, double inset = 0.0);
// The inset attachFins uses for a paired fin's depth (see attachFins): 10 % of the section's half-height.
inline constexpr double kPairedFinInset = 0.1;

// Body surface depth v >= 0 (section units, before depthScale and the tail taper) at a photo point: linear
// interpolation between the
// two sections nearest along the axis, each giving the largest v of its curve at the point's u; 0 outside.
double surfaceDepth(const FishModel& model, glm::dvec2 photo);

// Body mesh: a closed, 2-manifold, outward-facing triangle mesh through the loft rings of body_surface.h (every
// section curve, plus kBodyCapRings rings at each end that close it the way the outline does; S =
// params.sectionSamples points each, at t = j / S), closed by one vertex at each end: the outline's extreme points
// along the axis (world z = 0). The rings near the tail narrow in depth towards the caudal fin's root (the tail
// taper, body_surface.h). Built through OpenMesh (TriMesh topology, face and vertex normals: vertex normal =
// normalised sum of the unit normals of its faces). UVs: photoToUV of each vertex's texture point (body_surface.h:
// its photo position on the flank, moved inward near the back and belly against the stretch there); both flanks
// map onto the photo's body texture, the far side mirrored, no seam.
// Vertex layout: 0 = tail apex, 1 + r * S + j = sample j of ring r (section k is ring kBodyCapRings + k),
// last = snout apex; (K + 2 kBodyCapRings) S + 2 vertices.
MeshData bodyMesh(const FishModel& model);

// bodyMesh's vertex of sample j of ring r (section k: r = kBodyCapRings + k).
inline std::size_t bodyRingVertex(int ring, int j, int S) { return 1 + static_cast<std::size_t>(ring) * S + j; }

// The same mesh, built incrementally for the per-drag path: keeps the OpenMesh topology between calls and only
// moves vertices and refreshes normals when K and S are unchanged. Not thread-safe; one per viewport/document.
class BodyLoft {
 public:
  BodyLoft();
  ~BodyLoft();
  BodyLoft(BodyLoft&&) noexcept;
  BodyLoft& operator=(BodyLoft&&) noexcept;
  BodyLoft(const BodyLoft&) = delete;
  BodyLoft& operator=(const BodyLoft&) = delete;

  // Rebuilds for `model`; the reference stays valid until the next call or destruction.
  const MeshData& build(const FishModel& model);
  const MeshData& mesh() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> m_impl;
};

// World-space polyline of section k's curve (`samples` points, closed, last != first), for drawing.
std::vector<glm::vec3> sectionCurveWorld(const FishModel& model, int k, int samples = 64);

// One cross-section of a fin's root, world: the root curve's point and the solid's front and back edges there.
struct FinRootSection {
  glm::vec3 centre{0.0f}, front{0.0f}, back{0.0f};
  // Where the fin's placement (its settings and depth) put this root point before it was moved onto the body
  // (step 4 below): how far a fin model's own root is from the body, which the mesh no longer shows.
  glm::vec3 placed{0.0f};
  bool operator==(const FinRootSection&) const = default;
};

struct FinMesh {
  Part kind = Part::Dorsal;
  bool twin = false;  // the mirrored far-side copy of a paired fin
  int fin = 0;        // index into FishModel::fins
  MeshData mesh;      // a closed, outward-facing thin solid, UVs into the fin's texture
  std::vector<FinRootSection> root;  // along the root, in outline order (at its two ends front = back = centre)
};
// Each fin is a thin closed solid (OpenMesh, like the body):
//   1. Its outline sampled at 4 N points, at most 128 (finPolygon; simple: checked when built), ear-clipped,
//      refined in its plane (long edges split, Delaunay flips, smoothing) so it has inner vertices; every triangle
//      gets one.
//   2. The root: the outline samples between the ones nearest to baseA and baseB, on the side nearer to the base
//      line; the rest of the outline is the rim.
//   3. Thickness T = settings.thicknessPercent of the axis length at the root (down to sqrt(0.05) T over the root's
//      outer thirds), 0 on the rim: t = T r(root position) sqrt(l) (0.35 + 0.65 l), l = dRim / (dRim + dRoot)
//      (distances in the photo plane), so it tapers towards the rim and ends in a rounded (sqrt-profile) edge.
//   4. The mid-surface placed by the settings: tilt (rotation in the photo plane about the base midpoint,
//      counter-clockwise in the side view), shift (along * axis.direction() + up * axis.normalUp(), photo px),
//      opening (rotation about the moved base line, the fin's side lifting towards +z), at world z =
//      depth * depthScale. Then the root is moved onto the body surface (BodySurface): a median fin's onto the
//      mesh's outline at z = 0 (the ridge), sunk along the outline's inward normal until the root's front and back
//      edges touch the surface too (at most a quarter of the root thickness), a paired fin's straight in depth onto
//      the flank where the body is at least the root thickness T deep, else onto the nearest point of the body mesh
//      (the least move onto the flank), the move fading out (quadratically) over 35 % of the fin's reach from the
//      root; a paired fin is then lifted wherever it would lie under the surface (plus half
//      its thickness away from the root), so it lies on the flank and never inside the body.
//   5. Front and back: the mid-surface offset by +-t / 2 along its normal (front = the side facing +z when flat);
//      one vertex where t = 0 (the rim), a strip of triangles closing the root.
// No two triangles coincide. Every vertex's UV = photoToUV of its untransformed outline point, so both sides show the
// photo's fin (the far side mirrored). A paired fin's twin is the mirror image through z = 0.
std::vector<FinMesh> finMeshes(const FishModel& model);

// The gap between the fins' roots and the body, world units (photo px); 0 without fins. A root section's gap is
// the distance to the body mesh of the nearest of its three points (FinRootSection), 0 when any of them lies
// inside the body (insideMesh: the fin reaches into it there); the result is the largest over every section of
// every fin.
double maxFinRootGap(const MeshData& body, const std::vector<FinMesh>& fins);

// The eyes: none unless params.eyes and model.eye; else the near and the far eye (mirror image through z = 0). Each
// is a closed lens: a disc of eye.radius on the body surface around eye.center (BodySurface), its front a spherical
// cap bulging 0.3 radius out along the surface normal at the centre, its back sunk as deep; UVs = photoToUV of each
// vertex's photo point (the eye is textured from the body texture).
std::vector<MeshData> eyeMeshes(const FishModel& model);

// Sample points of a fin outline used by finMeshes (4 N points at t = i / 4N).
// A fin's outline as a polygon: 4 N samples of its spline (N control points), at most kMaxFinPolygonSamples (a blend's
// fins interpolate 96 canonical points; 384 samples made their solids cost 200 ms a preview, for no visible detail).
inline constexpr std::size_t kMaxFinPolygonSamples = 128;
std::vector<glm::dvec2> finPolygon(const FinModel& fin);

}  // namespace fish
