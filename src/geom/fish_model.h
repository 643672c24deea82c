#pragma once
// The 3D fish model of the paper's shape modeling system, as editable parameters plus derived meshes.
//
// Frames and units:
//  - Photo frame: pixels, origin top-left, x right, y down (as everywhere in fish::). Continuous coordinates with
//    pixel (i, j)'s centre at (i, j), so contour points (integer pixel indices) are pixel centres and the photo
//    covers [-0.5, W - 0.5] x [-0.5, H - 0.5].
//  - World frame: x = photo x + 0.5, y = H - (photo y + 0.5) (up), z = depth towards the side-view camera, all in
//    photo pixels, so the photo covers exactly [0, W] x [0, H] of the z = 0 plane and pixel (i, j) covers the
//    world square [i, i+1] x [H-j-1, H-j] (its centre where a rasteriser samples it). The side view looks along -z
//    with an orthographic camera covering that rectangle, so a side-view render lands pixel for pixel on the photo.
//  - Texture coordinates: uv = (world x / W, 1 - world y / H) = ((photo + 0.5) / size), (0, 0) = top-left texel
//    corner of the photo-sized textures (glTF convention).
//  - Body axis: a line in the photo plane; s in [0, 1] runs from the tail end (s = 0) to the snout (s = 1).
//  - Section-local frame of a cross-section: u along axis.normalUp() in the photo plane (up in the photo), v along
//    world z, both in photo pixels, origin at the section's centre. World z of a section point = v * depthScale
//    (the sections keep b = depthRatio * a; the global depth scale is applied when lofting).
#include <array>
#include <optional>
#include <string>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

#include "image.h"
#include "mesh.h"
#include "part.h"
#include "spline.h"

namespace fish {

// How the sections' depth (minor radius b) follows the body: the paper's constant b = depthRatio * a, or a natural
// profile that is thinner towards the tail as real fish are (b = depthRatio * naturalDepthFactor(s) * a).
enum class DepthProfile : std::uint8_t { Paper = 0, Natural };

// Factor of the natural depth profile at axis position s (0 = tail end, 1 = snout): 0.45 at the tail end rising
// smoothly to 1 over the front 40 % (the head and the thickest part of the body keep the paper's ratio).
double naturalDepthFactor(double s);

inline constexpr double kDefaultLengthMetres = 0.3;
inline constexpr double kMinLengthMetres = 0.001, kMaxLengthMetres = 100.0;

struct ModelParams {
  int sections = 40;        // K: cross-sections along the body axis, 2..400
  int sectionPoints = 8;    // M: control points per cross-section spline, 4..64 (within 0.5 % of the ellipse for
                            // M >= 5; M = 4 deviates by up to 1.1 % of the major radius)
  int sectionSamples = 32;  // S: samples per cross-section in the loft, 8..256
  int bodySplinePoints = 32;  // N for the body outline spline, 8..256
  int finSplinePoints = 16;   // N for fin outline splines, 6..128 (a small fin contour gets fewer: points / 3)
  // N per fin kind, indexed by partIndex (the body's slot is unused and must be 0): 6..128, or 0 for finSplinePoints.
  std::array<int, kPartCount> finKindSplinePoints{};
  double depthRatio = 0.5;    // b = depthRatio * a (paper: one half), 0.01..4
  double depthScale = 1.0;    // global body-width scale applied on top of the sections, 0.05..4
  std::optional<bool> headRight;      // user override of the detected head direction
  std::optional<double> tiltDegrees;  // user override of the detected axis tilt (degrees, see BodyAxis), -45..45
  DepthProfile depthProfile = DepthProfile::Paper;
  bool eyes = true;  // draw and export FishModel::eye (when one was found); false hides it without forgetting it
  // Length of the fish (tail to snout along the body axis) in a model file's viewer frame, metres, 0.001..100: the
  // file's root node scales the photo-pixel meshes to it (see io/model_file.h: +Y up, snout towards +Z).
  double lengthMetres = kDefaultLengthMetres;
  bool operator==(const ModelParams&) const = default;
  // The N asked for fins of `kind`: its own setting, else finSplinePoints.
  int finSplinePointsFor(Part kind) const {
    const int n = finKindSplinePoints[static_cast<std::size_t>(partIndex(kind))];
    return n > 0 ? n : finSplinePoints;
  }
};

struct BodyAxis {
  // The axis line passes through the centroid of the outline's area with the direction given by headRight and
  // tiltDegrees; tail and snout are the outline's extreme points along it, projected onto it.
  glm::dvec2 tail{0.0};   // photo px, s = 0
  glm::dvec2 snout{0.0};  // photo px, s = 1
  bool headRight = true;  // the snout has the larger photo x
  // Tilt of tail->snout: direction = (cos t, sin t) when facing right, (-cos t, sin t) when facing left (photo
  // frame, y down), so a positive tilt puts the snout lower in the photo than the tail, either way.
  double tiltDegrees = 0.0;
  bool operator==(const BodyAxis&) const = default;
  glm::dvec2 direction() const;  // unit tail -> snout
  glm::dvec2 normalUp() const;   // unit, perpendicular, pointing up in the photo (negative photo y component)
  glm::dvec2 at(double s) const { return tail + s * (snout - tail); }
  double length() const;         // |snout - tail|, photo px
  double param(glm::dvec2 photo) const;  // s of the projection of a photo point onto the axis (not clamped)
};

struct BodySection {
  double s = 0.0;                 // position along the axis, (0, 1); built at (k + 0.5) / K
  glm::dvec2 center{0.0};         // photo px: midpoint of the two outline intersections (on the axis normal)
  // The ellipse the section was built from; not updated by section edits (the shape is the truth).
  double a = 0.0;                 // major radius (photo px): half the distance between the intersections
  double b = 0.0;                 // minor radius (depth, section units), depthRatio * a when built
  // Section-local (u, v), M control points. Built: control point j at angle theta_j = 2 pi j / M, i.e.
  // c_M * (a cos theta_j, b sin theta_j) (c_M makes the curve hug the ellipse), so the curve starts at the top
  // (u > 0, v = 0) at t = 0 and turns towards +v (the near side) first; point j and (M - j) % M are mirror images
  // (v -> -v); points 0 and M / 2 (M even) lie on the u axis.
  ClosedBSpline shape;
  bool operator==(const BodySection&) const = default;
};

// Default fin thickness at the root, percent of the body axis length.
inline constexpr double kDefaultFinThicknessPercent = 1.5;
inline constexpr double kMinFinThicknessPercent = 0.1, kMaxFinThicknessPercent = 10.0;

// User placement of a fin (sliders); zero (and the default thickness) = as traced in the photo.
struct FinSettings {
  double along = 0.0;       // shift along the body axis, photo px (positive towards the snout)
  double up = 0.0;          // shift along the axis normal, photo px (positive up)
  double openingDegrees = 0.0;  // rotation about the fin's base line; 0 = flat in its plane, positive lifts the
                                // free edge towards +z (towards the camera) for the near-side fin
  double tiltDegrees = 0.0;     // rotation in its plane about the base line's midpoint, counter-clockwise as seen
                                // in the side view (world x right, y up)
  // Thickness of the fin solid at its root, percent of the body axis length (kMin..kMaxFinThicknessPercent); it
  // tapers to 0 at the free rim (see finMeshes).
  double thicknessPercent = kDefaultFinThicknessPercent;
  bool operator==(const FinSettings&) const = default;
};

struct FinModel {
  Part kind = Part::Dorsal;
  ClosedBSpline outline;         // photo px
  double fitMeanError = 0.0, fitMaxError = 0.0;
  // Attachment line (photo px): the ends of the longest run of fin-outline samples lying within 3 px (plus the
  // smallest fin-to-body distance, for a fin segmented with a gap) of the body outline. See attachFins.
  glm::dvec2 baseA{0.0}, baseB{0.0};
  // Depth of the fin plane in section units: 0 for median fins (dorsal, adipose, caudal, anal); for paired fins the
  // body surface's v at the base line's midpoint. World z = depth * params.depthScale.
  double depth = 0.0;
  bool paired = false;           // pectoral and pelvic: a mirrored twin at -depth
  FinSettings settings;
  Image texture;                 // RGBA cut-out, photo size
  bool operator==(const FinModel&) const = default;
};

// An eye found on the photo (a dark disc in the head region, seg::detectEye): both flanks get a slightly convex
// eye there, textured from the body texture (see eyeMeshes).
struct EyeModel {
  glm::dvec2 center{0.0};  // photo px
  double radius = 0.0;     // photo px, > 0
  bool operator==(const EyeModel&) const = default;
};

struct FishModel {
  int photoWidth = 0, photoHeight = 0;  // the photo frame the model was built in
  ModelParams params;
  ClosedBSpline bodyOutline;     // photo px
  double fitMeanError = 0.0, fitMaxError = 0.0;
  BodyAxis axis;
  std::vector<BodySection> sections;  // params.sections of them, s increasing
  std::vector<FinModel> fins;
  Image bodyTexture;             // RGBA cut-out, photo size
  std::optional<EyeModel> eye;   // none: no eye found (or none asked for); shown when params.eyes
  bool operator==(const FishModel&) const = default;
};

// Photo pixel -> world and back (see the frames above); z is world z.
glm::dvec3 photoToWorld(const FishModel& m, glm::dvec2 photo, double z = 0.0);
glm::dvec2 worldToPhoto(const FishModel& m, glm::dvec3 world);
// Texture coordinate of a photo point: (photo + 0.5) / (W, H).
glm::dvec2 photoToUV(const FishModel& m, glm::dvec2 photo);
// Photo point of a section-local point (u, v) of section k (v is not used: it is the depth).
glm::dvec2 sectionToPhoto(const FishModel& m, int k, glm::dvec2 uv);
// World point of a section-local point: photoToWorld(sectionToPhoto(...), v * depthScale).
glm::dvec3 sectionToWorld(const FishModel& m, int k, glm::dvec2 uv);

}  // namespace fish
