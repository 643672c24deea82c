#include "om_mesh.h"

#include <cmath>

#include <glm/geometric.hpp>

namespace fish {

void addOutwardFaces(OmMesh& mesh, const std::vector<OmFace>& faces) {
  auto p = [&](OmMesh::VertexHandle v) {
    const OmMesh::Point& q = mesh.point(v);
    return glm::dvec3(q[0], q[1], q[2]);
  };
  double volume = 0.0;
  for (const OmFace& f : faces) volume += glm::dot(p(f[0]), glm::cross(p(f[1]), p(f[2])));
  for (const OmFace& f : faces) {
    if (volume < 0.0)
      mesh.add_face(f[0], f[2], f[1]);
    else
      mesh.add_face(f[0], f[1], f[2]);
  }
}

void copyOut(OmMesh& mesh, MeshData& out, const glm::vec3& fallback) {
  mesh.update_normals();
  const std::size_t n = mesh.n_vertices();
  out.positions.resize(n);
  out.normals.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const OmMesh::VertexHandle v(static_cast<int>(i));
    const OmMesh::Point& q = mesh.point(v);
    out.positions[i] = glm::vec3(static_cast<float>(q[0]), static_cast<float>(q[1]), static_cast<float>(q[2]));
    const OmMesh::Normal& nn = mesh.normal(v);
    const glm::dvec3 nd(nn[0], nn[1], nn[2]);
    const double len = glm::length(nd);
    out.normals[i] = len > 1e-12 && std::isfinite(len) ? glm::vec3(nd / len) : fallback;
  }
  out.indices.clear();
  out.indices.reserve(mesh.n_faces() * 3);
  for (OmMesh::FaceHandle f : mesh.faces())
    for (OmMesh::VertexHandle v : mesh.fv_range(f)) out.indices.push_back(static_cast<std::uint32_t>(v.idx()));
}

}  // namespace fish
