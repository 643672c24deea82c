#pragma once
// How far a fin's root is from the body it should be attached to, measured on the meshes a viewer draws.
//
// Definition (world frame of fish_model.h, photo px):
//  - root points of a fin: where its placement (settings, depth) puts its root samples, before finMeshes moves the
//    root onto the body (FinRootSection::placed). The mesh's root is always on the body (finMeshes moves it there,
//    bending the fin near its root to follow); this measures how far the fin model itself is from the body it
//    belongs to, which is what blending moves and re-attachment corrects. The root runs along the body: on the back
//    or belly outline for median fins, across the flank for a pectoral fin, along the tail end for the caudal.
//  - gap of a root point: its Euclidean 3D distance to the body mesh's surface (geom's closestPointOnMesh).
//    Unsigned, so a root that sinks into the body counts like one that floats. For a median fin (z = 0)
//    this is the distance in the photo plane to the body's side-view silhouette; for a paired fin (z = depth) it
//    combines the photo-plane and the depth mismatch (FinGap reports both parts too).
//  - gap of a fin: the largest gap of its root points, divided by the body length L = axis length (photo px).
// A paired fin's twin is its mirror image through z = 0, as the body is, so its gap is the same and is not measured.
// Flank fins (a pectoral fin across the flank) get a second measure, in the photo plane and in depth (FinGap).
#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <glm/geometric.hpp>

#include "geom/fish_model.h"
#include "geom/mesh.h"
#include "geom/model_builder.h"

namespace fish::test {

// Largest z of the mesh's surface above the photo-plane point (world x, y), i.e. where a ray from the side-view
// camera first meets it; false when the side view of the mesh does not cover the point.
inline bool surfaceDepthAt(const MeshData& mesh, glm::dvec2 xy, double& z) {
  bool hit = false;
  for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
    const glm::dvec3 a(mesh.positions[mesh.indices[t]]), b(mesh.positions[mesh.indices[t + 1]]),
        c(mesh.positions[mesh.indices[t + 2]]);
    const double det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
    if (std::abs(det) < 1e-12) continue;
    const double u = ((xy.x - a.x) * (c.y - a.y) - (c.x - a.x) * (xy.y - a.y)) / det;
    const double v = ((b.x - a.x) * (xy.y - a.y) - (xy.x - a.x) * (b.y - a.y)) / det;
    if (u < 0.0 || v < 0.0 || u + v > 1.0) continue;
    const double zz = a.z + u * (b.z - a.z) + v * (c.z - a.z);
    if (!hit || zz > z) z = zz;
    hit = true;
  }
  return hit;
}

struct FinGap {
  Part kind = Part::Dorsal;
  double gap = 0.0;       // largest 3D root-point distance to the body mesh / L
  double planeGap = 0.0;  // its photo-plane part (x, y of the root point minus those of its nearest surface point) / L
  double depthGap = 0.0;  // its depth part (|z difference|) / L
  int points = 0;         // root points measured
  // Flank fins (the outline's centroid inside the body's side-view outline, attachFins' test): a flat fin at one
  // depth cannot follow a curved flank, so they are also measured in the photo plane and in depth on their own.
  bool flank = false;
  bool onFlank = true;      // every root point lies within the body's side view (the mesh covers it)
  double depthMiss = 0.0;   // largest |root z - the body surface's z at the root point's (x, y)| / L
  double bestDepthMiss = 0.0;  // the least any one depth achieves: half the surface z range under the root / L
};

// The gap of every fin of `model` (one entry per FinModel, in order), against bodyMesh(model).
inline std::vector<FinGap> finRootGaps(const FishModel& model) {
  const MeshData body = bodyMesh(model);
  const double L = model.axis.length();
  std::vector<FinGap> out;
  for (const FinMesh& fm : finMeshes(model)) {
    if (fm.twin) continue;
    const FinModel& fin = model.fins[static_cast<std::size_t>(fm.fin)];
    FinGap g;
    g.kind = fin.kind;
    for (const FinRootSection& r : fm.root) {
      const glm::dvec3 p(r.placed);
      const glm::dvec3 q = closestPointOnMesh(body, p);
      const double d = glm::length(q - p) / L;
      ++g.points;
      if (d >= g.gap) {
        g.gap = d;
        g.planeGap = glm::length(glm::dvec2(q.x - p.x, q.y - p.y)) / L;
        g.depthGap = std::abs(q.z - p.z) / L;
      }
    }
    const std::vector<glm::dvec2> poly = finPolygon(fin);
    glm::dvec2 centroid(0.0);
    for (const glm::dvec2 q : poly) centroid += q;
    centroid /= static_cast<double>(poly.size());
    double z = 0.0;
    g.flank = surfaceDepthAt(body, glm::dvec2(photoToWorld(model, centroid)), z);
    if (g.flank) {
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      std::vector<std::pair<double, double>> rootZ;  // (root z, surface z)
      for (const FinRootSection& r : fm.root) {
        const glm::dvec3 p(r.placed);
        if (!surfaceDepthAt(body, glm::dvec2(p), z)) {
          g.onFlank = false;
          continue;
        }
        rootZ.push_back({p.z, z});
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
      for (const auto& [rz, sz] : rootZ) g.depthMiss = std::max(g.depthMiss, std::abs(rz - sz) / L);
      g.bestDepthMiss = rootZ.empty() ? 0.0 : 0.5 * (hi - lo) / L;
    }
    out.push_back(g);
  }
  return out;
}

}  // namespace fish::test
