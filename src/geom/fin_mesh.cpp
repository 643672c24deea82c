// Fins: fitted outline -> ear-clipped flat polygon -> placed by its settings -> double-sided mesh (+ twin).
#include <cmath>
#include <numbers>

#include <glm/geometric.hpp>

#include "model_builder.h"

namespace fish {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// Rigid placement of one fin (see finMeshes in model_builder.h).
struct FinPlacement {
  glm::dvec2 mid;        // base midpoint (photo), tilt pivot
  double cosT, sinT;     // in-plane tilt, as a photo-frame rotation
  glm::dvec2 shift;      // photo px
  double z0;             // world z of the fin plane
  glm::dvec3 baseA;      // world, after tilt and shift
  glm::dvec3 axis;       // unit base direction (world)
  glm::dvec3 side;       // unit in-plane direction from the base line towards the fin
  double cosO, sinO;     // opening

  glm::dvec2 inPlane(glm::dvec2 p) const {
    // Counter-clockwise by t in the y-up world is clockwise in the y-down photo: (x, y) -> (x c + y s, -x s + y c).
    const glm::dvec2 r = p - mid;
    return mid + glm::dvec2(r.x * cosT + r.y * sinT, -r.x * sinT + r.y * cosT) + shift;
  }
  glm::dvec3 place(const FishModel& m, glm::dvec2 p) const {
    const glm::dvec3 w = photoToWorld(m, inPlane(p), z0);
    const glm::dvec3 r = w - baseA;
    const double along = glm::dot(r, axis), across = glm::dot(r, side);
    return baseA + along * axis + across * (cosO * side + sinO * glm::dvec3(0.0, 0.0, 1.0));
  }
  glm::dvec3 normal() const { return cosO * glm::dvec3(0.0, 0.0, 1.0) - sinO * side; }
};

FinPlacement placement(const FishModel& m, const FinModel& fin, const std::vector<glm::dvec2>& poly) {
  FinPlacement pl{};
  const FinSettings& st = fin.settings;
  pl.mid = 0.5 * (fin.baseA + fin.baseB);
  pl.cosT = std::cos(st.tiltDegrees * kDegToRad);
  pl.sinT = std::sin(st.tiltDegrees * kDegToRad);
  pl.shift = st.along * m.axis.direction() + st.up * m.axis.normalUp();
  pl.z0 = fin.depth * m.params.depthScale;
  pl.cosO = std::cos(st.openingDegrees * kDegToRad);
  pl.sinO = std::sin(st.openingDegrees * kDegToRad);
  pl.baseA = photoToWorld(m, pl.inPlane(fin.baseA), pl.z0);
  const glm::dvec3 b = photoToWorld(m, pl.inPlane(fin.baseB), pl.z0);
  glm::dvec3 ax = b - pl.baseA;
  if (glm::length(ax) < 1e-9) ax = glm::dvec3(m.axis.direction().x, -m.axis.direction().y, 0.0);
  pl.axis = glm::normalize(ax);
  // The fin's side of its base line: towards the centroid of its outline samples.
  glm::dvec2 c(0.0);
  for (const glm::dvec2 p : poly) c += p;
  c /= static_cast<double>(poly.size());
  const glm::dvec3 r = photoToWorld(m, pl.inPlane(c), pl.z0) - pl.baseA;
  glm::dvec3 side = r - glm::dot(r, pl.axis) * pl.axis;
  side.z = 0.0;
  if (glm::length(side) < 1e-9) side = glm::cross(glm::dvec3(0.0, 0.0, 1.0), pl.axis);
  pl.side = glm::normalize(side);
  return pl;
}

// Appends one side: positions/normals/uvs for every polygon point and the triangles (reversed when `reverse`).
void appendSide(MeshData& out, const std::vector<glm::dvec3>& pos, const std::vector<glm::vec2>& uv, glm::dvec3 n,
                const std::vector<std::uint32_t>& tris, bool reverse) {
  const std::uint32_t base = static_cast<std::uint32_t>(out.positions.size());
  for (std::size_t i = 0; i < pos.size(); ++i) {
    out.positions.push_back(glm::vec3(pos[i]));
    out.normals.push_back(glm::vec3(n));
    out.uvs.push_back(uv[i]);
  }
  for (std::size_t t = 0; t + 2 < tris.size(); t += 3) {
    out.indices.push_back(base + tris[t]);
    out.indices.push_back(base + (reverse ? tris[t + 2] : tris[t + 1]));
    out.indices.push_back(base + (reverse ? tris[t + 1] : tris[t + 2]));
  }
}

}  // namespace

std::vector<FinMesh> finMeshes(const FishModel& model) {
  std::vector<FinMesh> out;
  for (std::size_t f = 0; f < model.fins.size(); ++f) {
    const FinModel& fin = model.fins[f];
    if (fin.outline.size() < 3) continue;
    const std::vector<glm::dvec2> poly = finPolygon(fin);
    const std::vector<std::uint32_t> tris = triangulateSimplePolygon(poly);  // counter-clockwise in photo coords
    const FinPlacement pl = placement(model, fin, poly);
    std::vector<glm::dvec3> pos(poly.size());
    std::vector<glm::vec2> uv(poly.size());
    for (std::size_t i = 0; i < poly.size(); ++i) {
      pos[i] = pl.place(model, poly[i]);
      uv[i] = glm::vec2(photoToUV(model, poly[i]));
    }
    const glm::dvec3 n = pl.normal();
    // Photo -> world flips y, so counter-clockwise in the photo is clockwise seen from +z; check on the geometry
    // rather than rely on it (the placement is rigid, so one well-shaped triangle decides for all).
    bool reverse = true;
    double best = 0.0;
    for (std::size_t t = 0; t + 2 < tris.size(); t += 3) {
      const glm::dvec3 g = glm::cross(pos[tris[t + 1]] - pos[tris[t]], pos[tris[t + 2]] - pos[tris[t]]);
      if (glm::length(g) > best) {
        best = glm::length(g);
        reverse = glm::dot(g, n) < 0.0;
      }
    }
    FinMesh near;
    near.kind = fin.kind;
    near.fin = static_cast<int>(f);
    appendSide(near.mesh, pos, uv, n, tris, reverse);
    appendSide(near.mesh, pos, uv, -n, tris, !reverse);
    if (fin.paired) {
      // The twin is the mirror image through z = 0: mirroring flips the winding, so each side swaps its order.
      FinMesh twin;
      twin.kind = fin.kind;
      twin.fin = static_cast<int>(f);
      twin.twin = true;
      std::vector<glm::dvec3> mpos(pos);
      for (glm::dvec3& p : mpos) p.z = -p.z;
      const glm::dvec3 mn(n.x, n.y, -n.z);
      appendSide(twin.mesh, mpos, uv, mn, tris, !reverse);
      appendSide(twin.mesh, mpos, uv, -mn, tris, reverse);
      out.push_back(std::move(near));
      out.push_back(std::move(twin));
    } else {
      out.push_back(std::move(near));
    }
  }
  return out;
}

}  // namespace fish
