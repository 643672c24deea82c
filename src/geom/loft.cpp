// Body loft: section curves -> closed triangle mesh, through OpenMesh (topology and normals).
//
// Per-drag cost: the topology only depends on K and S (and on the winding, which follows the axis' handedness),
// so BodyLoft keeps the OpenMesh TriMesh between calls and, on a drag, only moves the vertices, refreshes face
// and vertex normals and copies them out. bodyMesh() builds a fresh BodyLoft (full topology) each call.
#include <cmath>

#include <glm/geometric.hpp>

#include "model_builder.h"

// OpenMesh comes in as a system header (see src/geom/CMakeLists.txt); its -Wmaybe-uninitialized is third-party.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

namespace fish {

namespace {

struct LoftTraits : OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Normal);
  FaceAttributes(OpenMesh::Attributes::Normal);
  HalfedgeAttributes(OpenMesh::Attributes::None);
  EdgeAttributes(OpenMesh::Attributes::None);
};
using LoftMesh = OpenMesh::TriMesh_ArrayKernelT<LoftTraits>;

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
  std::vector<glm::dvec2> photo;  // their photo positions (for UVs)
  std::vector<glm::dvec2> ringUV;
  std::vector<std::uint32_t> tris;

  void positions(const FishModel& m) {
    const int k = static_cast<int>(m.sections.size());
    const int s = m.params.sectionSamples;
    world.resize(static_cast<std::size_t>(k) * s + 2);
    photo.resize(world.size());
    const glm::dvec2 n = m.axis.normalUp();
    const double depthScale = m.params.depthScale;
    for (int i = 0; i < k; ++i) {
      const BodySection& sec = m.sections[i];
      sec.shape.sampleInto(s, ringUV);
      for (int j = 0; j < s; ++j) {
        const std::size_t v = 1 + static_cast<std::size_t>(i) * s + j;
        photo[v] = sec.center + ringUV[j].x * n;
        world[v] = photoToWorld(m, photo[v], ringUV[j].y * depthScale);
      }
    }
    // Apexes: the outline's extreme points along the axis (on the outline, so the silhouette keeps its tips).
    const glm::dvec2 d = m.axis.direction();
    const std::vector<glm::dvec2> outline = m.bodyOutline.sample(16 * m.bodyOutline.size());
    glm::dvec2 lo = outline.front(), hi = outline.front();
    for (const glm::dvec2 p : outline) {
      if (glm::dot(p, d) < glm::dot(lo, d)) lo = p;
      if (glm::dot(p, d) > glm::dot(hi, d)) hi = p;
    }
    photo.front() = lo;
    photo.back() = hi;
    world.front() = photoToWorld(m, lo, 0.0);
    world.back() = photoToWorld(m, hi, 0.0);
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
  const int K = static_cast<int>(model.sections.size());
  const int S = model.params.sectionSamples;
  if (K < 1 || S < 3) {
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
