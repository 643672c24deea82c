// Eyes: a lens-shaped solid on each flank at FishModel::eye, its front bulging out of the body surface, its back
// sunk into it, textured from the body texture at the eye's photo position. See eyeMeshes in model_builder.h.
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "body_surface.h"
#include "model_builder.h"
#include "om_mesh.h"

namespace fish {

std::vector<MeshData> eyeMeshes(const FishModel& model) {
  std::vector<MeshData> out;
  if (!model.params.eyes || !model.eye || !(model.eye->radius > 0.0)) return out;
  const EyeModel& eye = *model.eye;
  const BodySurface surface(model);
  const double R = eye.radius;
  auto surfaceAt = [&](glm::dvec2 p) { return photoToWorld(model, p, surface.depthAt(p).z); };
  // The surface normal at the centre, from the depth's slope (world: x = photo x, y = -photo y).
  const double h = std::max(0.25 * R, 0.5);
  const glm::dvec2 c = eye.center;
  const double zx = (surface.depthAt(c + glm::dvec2(h, 0)).z - surface.depthAt(c - glm::dvec2(h, 0)).z) / (2 * h);
  const double zy = -(surface.depthAt(c + glm::dvec2(0, h)).z - surface.depthAt(c - glm::dvec2(0, h)).z) / (2 * h);
  const glm::dvec3 n = glm::normalize(glm::dvec3(-zx, -zy, 1.0));

  OmMesh mesh;
  std::vector<glm::vec2> uvs;
  auto add = [&](glm::dvec3 p, glm::dvec2 photo) {
    uvs.push_back(glm::vec2(photoToUV(model, photo)));
    return mesh.add_vertex(OmMesh::Point(p.x, p.y, p.z));
  };
  // Polar grid: kRings rings of kAngles points; ring kRings is the rim on the surface (one vertex), rings 0..kRings-1
  // have a front vertex (bulging by kBulge R at the centre, a spherical-cap profile) and a back one (sunk as deep).
  constexpr int kRings = 5, kAngles = 24;
  constexpr double kBulge = 0.3, kSink = 0.3;
  std::vector<std::vector<OmMesh::VertexHandle>> front(kRings + 1), back(kRings + 1);
  for (int i = 0; i <= kRings; ++i) {
    const double r = R * i / kRings;
    const double profile = std::sqrt(std::max(0.0, 1.0 - (r / R) * (r / R)));
    const int count = i == 0 ? 1 : kAngles;
    for (int k = 0; k < count; ++k) {
      const double phi = 2.0 * std::numbers::pi * k / kAngles;
      const glm::dvec2 p = c + r * glm::dvec2(std::cos(phi), std::sin(phi));
      const glm::dvec3 s = surfaceAt(p);
      if (i == kRings) {
        const OmMesh::VertexHandle v = add(s, p);
        front[i].push_back(v);
        back[i].push_back(v);
      } else {
        front[i].push_back(add(s + kBulge * R * profile * n, p));
        back[i].push_back(add(s - kSink * R * profile * n, p));
      }
    }
  }
  std::vector<OmFace> faces;
  auto ringFaces = [&](const std::vector<std::vector<OmMesh::VertexHandle>>& v, bool reverse) {
    auto tri = [&](OmMesh::VertexHandle a, OmMesh::VertexHandle b, OmMesh::VertexHandle c2) {
      if (reverse)
        faces.push_back({a, c2, b});
      else
        faces.push_back({a, b, c2});
    };
    for (int k = 0; k < kAngles; ++k) tri(v[0][0], v[1][k], v[1][(k + 1) % kAngles]);
    for (int i = 1; i < kRings; ++i)
      for (int k = 0; k < kAngles; ++k) {
        const int k1 = (k + 1) % kAngles;
        tri(v[i][k], v[i + 1][k], v[i + 1][k1]);
        tri(v[i][k], v[i + 1][k1], v[i][k1]);
      }
  };
  ringFaces(front, false);
  ringFaces(back, true);
  addOutwardFaces(mesh, faces);
  MeshData m;
  copyOut(mesh, m, glm::vec3(n));
  m.uvs = std::move(uvs);
  out.push_back(m);
  out.push_back(mirroredThroughZ(m));
  return out;
}

}  // namespace fish
