#pragma once
// The OpenMesh triangle mesh geom builds its closed meshes with (body loft, fin solids, eyes), and the two steps
// they share. Private to geom's .cpp files: OpenMesh comes in as a system header (src/geom/CMakeLists.txt), no
// public header includes this.
#include <array>
#include <vector>

#include <glm/vec3.hpp>

#include "mesh.h"

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace fish {

struct OmTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Normal);
  FaceAttributes(OpenMesh::Attributes::Normal);
  HalfedgeAttributes(OpenMesh::Attributes::None);
  EdgeAttributes(OpenMesh::Attributes::None);
};
using OmMesh = OpenMesh::TriMesh_ArrayKernelT<OmTraits>;
using OmFace = std::array<OmMesh::VertexHandle, 3>;

// Adds the triangles of a closed surface to `mesh`, all reversed when their signed volume is negative, so the
// result faces outward whichever way the caller's frame turned them.
void addOutwardFaces(OmMesh& mesh, const std::vector<OmFace>& faces);

// Updates the normals, then copies positions, unit vertex normals (`fallback` where a vertex's faces all collapsed)
// and triangles into `out` (its uvs are the caller's).
void copyOut(OmMesh& mesh, MeshData& out, const glm::vec3& fallback);

}  // namespace fish
