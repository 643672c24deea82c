#pragma once
// The lofted body as rings of points, and queries on that surface. One description for the loft (bodyMesh), the fin
// roots (finMeshes puts them on this surface) and the eyes, so all three agree to the vertex.
//
// Rings, in order of s (tail to snout): kBodyCapRings cap rings between the tail apex and section 0, one ring per
// section, kBodyCapRings cap rings between the last section and the snout apex. A section ring is the section's
// curve sampled at S = params.sectionSamples points (t = j / S). A cap ring is the nearest end section's curve
// scaled to the body outline's slice at its s (centred on the slice), in depth by the same factor, so the ends close
// the way the outline does: a rounded snout closes round (no cone point). Cap rings sit at distances
// (s_end - s_apex) * ((n + 1 - i) / (n + 1))^2, i = 1..n, from the apex (even steps in height for a round end).
//
// Depth (world z) of a ring point = v * depthScale * tailTaper, where the tail taper narrows the rings within
// kTailTaperLength of the tail end towards the caudal fin's root half-thickness (the caudal peduncle meets the fin
// without a step): a ring of largest depth d gets d_T + (d - d_T) * smoothstep(0, kTailTaperLength, s - s_tail)
// (rings already thinner than d_T are kept), d_T = half the caudal fin's root thickness (FinSettings::
// thicknessPercent of the axis length). Without a caudal fin the body's tail end is the fish's: no taper.
//
// Texture points: a ring point at section angle theta from the top or bottom of its ring (cos theta = the point's
// relative u on its side of the ring's centre) samples the photo at the relative u
//   (1 - w) cos theta + w (1 - 2 theta / pi),   w = 1 - smoothstep(0, kRidgeTextureAngle, theta),
// i.e. the projection (cos theta) on the flank and an angle-proportional spacing near the back and belly, where the
// projection crowds a wide band of surface onto the outermost pixel or two of the photo (the stretch along the
// ridge). Within kRidgeTextureAngle of the ridge the texture moves inward by at most 0.11 of the half-height.
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "fish_model.h"

namespace fish {

inline constexpr int kBodyCapRings = 3;
inline constexpr double kTailTaperLength = 0.2;                       // of the axis length, from the tail end
inline constexpr double kRidgeTextureAngle = 50.0 * 3.14159265358979323846 / 180.0;  // radians

struct LoftRing {
  double s = 0.0;                    // axis position
  std::vector<glm::dvec3> world;     // S points, world frame
  std::vector<glm::dvec2> photo;     // the same points' photo positions
  std::vector<glm::dvec2> texPhoto;  // photo points their texture coordinates sample (see above)
};

struct BodyRings {
  std::vector<LoftRing> rings;             // params.sections + 2 kBodyCapRings, s increasing
  glm::dvec2 tail{0.0}, snout{0.0};        // apexes: the outline's extreme points along the axis (world z = 0)
  double tailS = 0.0, snoutS = 1.0;        // their axis positions
};

// Rings of `m` (needs at least one section and S >= 3; otherwise empty).
BodyRings loftRings(const FishModel& m);

// Axis position of the tail apex (BodyRings::tailS) without building the rings.
double tailApexParam(const FishModel& m);

// Tail-taper factor (see above) of a ring at axis position s whose largest depth is `depth` (world units).
double tailTaperFactor(const FishModel& m, double s, double tailS, double depth);

// Queries on the body surface of `m` as lofted (the rings above, linear between rings as the mesh is).
class BodySurface {
 public:
  explicit BodySurface(const FishModel& m);

  struct Depth {
    double z = 0.0;  // world z of the near-side surface (>= 0; 0 outside the body)
    double u = 0.0;  // the (clamped) signed distance from the axis line along axis.normalUp() it was taken at
  };
  // Largest world z of the surface over photo point p: linear interpolation between the two rings nearest along
  // the axis, each giving the largest z of its polygon at p's u (to 0 at the apexes). With inset > 0, u is first
  // clamped into each ring's u extent shrunk by inset times its half-extent at both ends. A non-finite point gets
  // z = 0.
  Depth depthAt(glm::dvec2 photo, double inset = 0.0) const;

  // The photo point with the same axis position as `photo` at signed distance u from the axis line.
  glm::dvec2 atU(glm::dvec2 photo, double u) const;

  // The body mesh's own section by the plane z = 0, a closed polyline in the photo frame: tail apex, ring tops
  // (j = 0), snout apex, ring bottoms (j = S / 2) back to the tail (exact for sections symmetric in v).
  const std::vector<glm::dvec2>& outline() const { return m_outline; }
  // Closest point of outline() to a photo point; `inward`, when given, gets the unit normal of that point's segment
  // pointing into the outline.
  glm::dvec2 closestOutlinePoint(glm::dvec2 photo, glm::dvec2* inward = nullptr) const;

  double axisLength() const { return m_length; }

 private:
  struct Ring {
    double s;
    std::vector<glm::dvec2> uz;  // (u, z) polygon, closed
    double uMin, uMax;
  };
  double ringDepth(const Ring& r, double u, double inset, double& uUsed) const;

  glm::dvec2 m_tail{0.0}, m_dir{1.0, 0.0}, m_up{0.0, -1.0};
  double m_length = 0.0, m_tailS = 0.0, m_snoutS = 1.0;
  std::vector<Ring> m_rings;
  std::vector<glm::dvec2> m_outline;
  double m_outlineSign = 1.0;  // +1 when outline() is counter-clockwise in polygonArea's sense
};

// Extent [lo, hi] across the axis of a polygon's crossings with the normal line at `along`, for a polygon given by
// its coordinates along (al) and across (ac) an axis frame. False when the line misses it. Half-open rule: a vertex
// on the line counts once.
bool sliceAcross(const std::vector<double>& al, const std::vector<double>& ac, double along, double& lo, double& hi);

}  // namespace fish
