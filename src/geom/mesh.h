#pragma once
// Triangle meshes as plain arrays, the form the renderer and the glTF writer take. World frame (see fish_model.h).
#include <cstdint>
#include <vector>

#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace fish {

struct MeshData {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;    // unit, one per position
  std::vector<glm::vec2> uvs;        // texture coordinates, one per position; (0,0) = top-left of the texture
  std::vector<std::uint32_t> indices;  // triangles, counter-clockwise seen from outside (front faces)
  bool operator==(const MeshData&) const = default;
  std::size_t triangleCount() const { return indices.size() / 3; }
};

// Signed volume enclosed by the triangles (divergence theorem: sum of det(a, b, c) / 6); positive for a closed mesh
// whose triangles are counter-clockwise seen from outside. World units cubed (photo px^3).
double meshVolume(const MeshData& mesh);

// Total triangle area (world units squared).
double meshArea(const MeshData& mesh);

// Undirected edges used by exactly one triangle (0 for a closed mesh).
std::size_t boundaryEdgeCount(const MeshData& mesh);

// V - E + F, with V = the vertices referenced by triangles and E = distinct undirected edges (2 for a closed
// genus-0 surface).
long long eulerCharacteristic(const MeshData& mesh);

// Closed 2-manifold: every undirected edge in exactly two triangles, once in each direction (consistent
// orientation), and the triangles around every vertex form one fan (no pinched vertices).
bool isClosedTwoManifold(const MeshData& mesh);

// Consistently oriented closed mesh with positive volume (normals of the winding point outward).
bool isOutwardOriented(const MeshData& mesh);

// The mirror image through the plane z = 0 (a paired fin's or an eye's far-side twin): positions and normals
// mirrored, every triangle's winding reversed so it still faces outward; UVs kept.
MeshData mirroredThroughZ(const MeshData& mesh);

// Distance from a point to the nearest triangle of the mesh (brute force over all triangles; +infinity for a mesh
// without triangles). World units.
double distanceToMesh(const MeshData& mesh, const glm::dvec3& p);
// The nearest point of the mesh's triangles to p (p itself for a mesh without triangles).
glm::dvec3 closestPointOnMesh(const MeshData& mesh, const glm::dvec3& p);

// Whether a point lies inside a closed mesh: the parity of a ray's crossings with the triangles (the ray slightly
// off the axes, so it misses edges and vertices of axis-aligned meshes). Meaningless for an open mesh.
bool insideMesh(const MeshData& mesh, const glm::dvec3& p);

// Pairs of triangles with the same three corner positions in any order, each coordinate rounded to a grid of
// 2 * tolerance world units: the coincident faces (a front and a back copy at one place) that render black in
// path tracers. Sorts the triangles' keys, O(T log T).
std::size_t coincidentFaceCount(const MeshData& mesh, double tolerance = 1e-6);

// Constrained triangulation of a simple polygon (closed, last != first, no self-intersections) by ear clipping:
// n - 2 triangles that tile the polygon exactly (no overlaps), as indices into `polygon`, each counter-clockwise
// in the polygon's frame (positive signed area as computed by polygonArea in spline.h), whatever the polygon's
// orientation. Collinear and duplicate points are tolerated. Empty for fewer than 3 points.
std::vector<std::uint32_t> triangulateSimplePolygon(const std::vector<glm::dvec2>& polygon);

}  // namespace fish
