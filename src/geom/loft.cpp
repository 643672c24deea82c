// Body loft: section curves -> closed triangle mesh, through OpenMesh (topology and normals).
//
// The rings come from loftRings (body_surface.h): the sections plus kBodyCapRings cap rings at each end.
// Per-drag cost: the topology only depends on K and S (and on the winding, which follows the axis' handedness),
// so BodyLoft keeps the OpenMesh TriMesh between calls and, on a drag, only moves the vertices, refreshes face
// and vertex normals and copies them out. bodyMesh() builds a fresh BodyLoft (full topology) each call.
#include <cmath>

#include <glm/geometric.hpp>

#include "body_surface.h"
#include "model_builder.h"

#include "om_mesh.h"

namespace fish {

namespace {

using LoftMesh = OmMesh;

// Canonical triangle list for K rings of S vertices between two apexes (see bodyMesh in model_builder.h for the
// vertex layout). Consistently oriented; which way (in or out) depends on the frame's handedness.
void canonicalTriangles(int K, int S, std::vector<std::uint32_t>& out) {
  out.clear();
  out.reserve(static_cast<std::size_t>(6) * K * S);
  auto ring = [S](int k, int j) { return static_cast<std::uint32_t>(1 + k * S + (j % S)); };
  const std::uint32_t tail = 0, snout = static_cast<std::uint32_t>(1 + K * S);
  for (int j = 0; j < S; ++j) out.insert(out.end(), {tail, ring(0, j + 1), ring(0, j)});
  for (int k = 0; k + 1 < K; ++k)
    for (int j = 0; j < S; ++j) {
      const std::uint32_t a = ring(k, j), b = ring(k, j + 1), c = ring(k + 1, j + 1), d = ring(k + 1, j);
      out.insert(out.end(), {a, b, c, a, c, d});
    }
  for (int j = 0; j < S; ++j) out.insert(out.end(), {snout, ring(K - 1, j), ring(K - 1, j + 1)});
}

}  // namespace

struct BodyLoft::Impl {
  LoftMesh mesh;
  int K = 0, S = 0;
  bool flipped = false;
  bool built = false;
  MeshData data;
  std::vector<glm::dvec3> world;  // vertex positions, layout as in the mesh
  std::vector<glm::dvec2> photo;  // the photo points their UVs sample (loftRings' texPhoto)
  std::vector<std::uint32_t> tris;

  void positions(const FishModel& m) {
    const BodyRings br = loftRings(m);
    const int s = m.params.sectionSamples;
    world.resize(br.rings.size() * static_cast<std::size_t>(s) + 2);
    photo.resize(world.size());
    for (std::size_t r = 0; r < br.rings.size(); ++r)
      for (int j = 0; j < s; ++j) {
        const std::size_t v = 1 + r * static_cast<std::size_t>(s) + static_cast<std::size_t>(j);
        world[v] = br.rings[r].world[static_cast<std::size_t>(j)];
        photo[v] = br.rings[r].texPhoto[static_cast<std::size_t>(j)];
      }
    photo.front() = br.tail;
    photo.back() = br.snout;
    world.front() = photoToWorld(m, br.tail, 0.0);
    world.back() = photoToWorld(m, br.snout, 0.0);
  }

  double canonicalVolume() const {
    double v = 0.0;
    for (std::size_t t = 0; t < tris.size(); t += 3)
      v += glm::dot(world[tris[t]], glm::cross(world[tris[t + 1]], world[tris[t + 2]]));
    return v / 6.0;
  }

  void buildTopology(bool flip) {
    mesh.clear();
    mesh.reserve(world.size(), tris.size() / 2 + world.size(), tris.size() / 3);
    std::vector<LoftMesh::VertexHandle> vh(world.size());
    for (std::size_t i = 0; i < world.size(); ++i)
      vh[i] = mesh.add_vertex(LoftMesh::Point(world[i].x, world[i].y, world[i].z));
    data.indices.resize(tris.size());
    for (std::size_t t = 0; t < tris.size(); t += 3) {
      const std::uint32_t a = tris[t], b = flip ? tris[t + 2] : tris[t + 1], c = flip ? tris[t + 1] : tris[t + 2];
      mesh.add_face(vh[a], vh[b], vh[c]);
      data.indices[t] = a;
      data.indices[t + 1] = b;
      data.indices[t + 2] = c;
    }
  }
};

BodyLoft::BodyLoft() : m_impl(std::make_unique<Impl>()) {}
BodyLoft::~BodyLoft() = default;
BodyLoft::BodyLoft(BodyLoft&&) noexcept = default;
BodyLoft& BodyLoft::operator=(BodyLoft&&) noexcept = default;

const MeshData& BodyLoft::mesh() const { return m_impl->data; }

const MeshData& BodyLoft::build(const FishModel& model) {
  Impl& im = *m_impl;
  const int K = static_cast<int>(model.sections.size()) + 2 * kBodyCapRings;  // rings
  const int S = model.params.sectionSamples;
  if (K <= 2 * kBodyCapRings || S < 3) {
    im.data = MeshData{};
    im.built = false;
    return im.data;
  }
  im.positions(model);
  if (!im.built || im.K != K || im.S != S) canonicalTriangles(K, S, im.tris);
  // Outward = positive signed volume; the canonical winding is outward for one handedness of (axis, up, z) only.
  const bool flip = im.canonicalVolume() < 0.0;
  if (!im.built || im.K != K || im.S != S || im.flipped != flip) {
    im.buildTopology(flip);
    im.K = K;
    im.S = S;
    im.flipped = flip;
    im.built = true;
  } else {
    for (std::size_t i = 0; i < im.world.size(); ++i)
      im.mesh.set_point(LoftMesh::VertexHandle(static_cast<int>(i)),
                        LoftMesh::Point(im.world[i].x, im.world[i].y, im.world[i].z));
  }
  im.mesh.update_normals();

  MeshData& d = im.data;
  const std::size_t nv = im.world.size();
  d.positions.resize(nv);
  d.normals.resize(nv);
  d.uvs.resize(nv);
  for (std::size_t i = 0; i < nv; ++i) {
    d.positions[i] = glm::vec3(im.world[i]);
    const LoftMesh::Normal& n = im.mesh.normal(LoftMesh::VertexHandle(static_cast<int>(i)));
    glm::dvec3 nn(n[0], n[1], n[2]);
    const double len = glm::length(nn);
    // A vertex whose faces all collapsed (a zero-radius section) has no normal: use the axis direction's side.
    d.normals[i] = len > 0.0 && std::isfinite(len) ? glm::vec3(nn / len) : glm::vec3(0.0f, 0.0f, 1.0f);
    d.uvs[i] = glm::vec2(photoToUV(model, im.photo[i]));
  }
  return d;
}

MeshData bodyMesh(const FishModel& model) {
  BodyLoft loft;
  return loft.build(model);
}

}  // namespace fish
