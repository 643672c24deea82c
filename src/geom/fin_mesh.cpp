// Fins: fitted outline -> a refined triangulation of the polygon (OpenMesh) -> the mid-surface placed by the
// settings, its root snapped onto the body surface -> a thin closed solid (thickness tapering from the root to 0 at
// the free rim) -> + the mirrored twin of a paired fin. See finMeshes in model_builder.h.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

#include "body_surface.h"
#include "model_builder.h"
#include "om_mesh.h"


namespace fish {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRootFalloff = 0.35;      // the root snap fades out over this fraction of the fin's reach
constexpr int kRefineRounds = 4;

using FinOMesh = OmMesh;

inline double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }
inline glm::dvec2 xy(const FinOMesh::Point& p) { return {p[0], p[1]}; }

// Rigid placement of one fin's mid-surface (tilt, shift, opening; see finMeshes in model_builder.h).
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

double segmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b, double* tOut = nullptr) {
  const glm::dvec2 ab = b - a;
  const double l2 = glm::dot(ab, ab);
  const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  if (tOut) *tOut = t;
  return glm::length(p - (a + t * ab));
}

// Closest point of an open polyline: distance, segment index and parameter on it.
struct PolylineHit {
  double distance = std::numeric_limits<double>::infinity();
  std::size_t segment = 0;
  double t = 0.0;
};
PolylineHit closestOnPolyline(const std::vector<glm::dvec2>& line, glm::dvec2 p) {
  PolylineHit h;
  if (line.size() == 1) {
    h.distance = glm::length(p - line[0]);
    return h;
  }
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    double t = 0.0;
    const double d = segmentDistance(p, line[i], line[i + 1], &t);
    if (d < h.distance) {
      h = {d, i, t};
    }
  }
  return h;
}

// The boundary samples of the root: the arc between the samples nearest to the base line's ends whose samples lie
// closer (on average) to the base line segment. Returns the arc's indices in boundary order.
std::vector<std::size_t> rootArc(const std::vector<glm::dvec2>& poly, glm::dvec2 a, glm::dvec2 b) {
  const std::size_t n = poly.size();
  auto nearest = [&](glm::dvec2 q) {
    std::size_t best = 0;
    for (std::size_t i = 1; i < n; ++i)
      if (glm::length(poly[i] - q) < glm::length(poly[best] - q)) best = i;
    return best;
  };
  const std::size_t ia = nearest(a), ib = nearest(b);
  if (ia == ib) return {(ia + n - 1) % n, ia, (ia + 1) % n};
  auto arc = [&](std::size_t from, std::size_t to) {
    std::vector<std::size_t> r;
    for (std::size_t i = from;; i = (i + 1) % n) {
      r.push_back(i);
      if (i == to) break;
    }
    return r;
  };
  const std::vector<std::size_t> f = arc(ia, ib), g = arc(ib, ia);
  auto mean = [&](const std::vector<std::size_t>& r) {
    double s = 0.0;
    for (std::size_t i : r) s += segmentDistance(poly[i], a, b);
    return s / static_cast<double>(r.size());
  };
  return mean(f) <= mean(g) ? f : g;
}

double signedArea2(const FinOMesh& m, FinOMesh::FaceHandle f) {
  auto it = m.cfv_iter(f);
  const glm::dvec2 a = xy(m.point(*it)), b = xy(m.point(*++it)), c = xy(m.point(*++it));
  return cross2(b - a, c - a);
}

// The polygon's ear-clipped triangulation refined in its plane: long interior edges split, Delaunay flips,
// Laplacian smoothing of the inner vertices (a move that would fold a triangle is skipped); last, every interior
// edge joining two boundary vertices is split, so each triangle has an inner vertex (a triangle with only outline
// corners would have no thickness: its front and back copies would coincide).
void refineInPlane(FinOMesh& mesh, double h) {
  auto splitLong = [&](double maxLen) {
    const std::size_t ne = mesh.n_edges();
    for (std::size_t i = 0; i < ne; ++i) {
      const FinOMesh::EdgeHandle e(static_cast<int>(i));
      if (mesh.is_boundary(e) || mesh.calc_edge_length(e) <= maxLen) continue;
      const FinOMesh::HalfedgeHandle he = mesh.halfedge_handle(e, 0);
      const FinOMesh::Point mid = 0.5 * (mesh.point(mesh.from_vertex_handle(he)) + mesh.point(mesh.to_vertex_handle(he)));
      mesh.split(e, mid);
    }
  };
  auto flipAll = [&] {
    for (int pass = 0; pass < 8; ++pass) {
      bool any = false;
      for (std::size_t i = 0; i < mesh.n_edges(); ++i) {
        const FinOMesh::EdgeHandle e(static_cast<int>(i));
        if (mesh.is_boundary(e)) continue;
        const FinOMesh::HalfedgeHandle h0 = mesh.halfedge_handle(e, 0), h1 = mesh.halfedge_handle(e, 1);
        const glm::dvec2 a = xy(mesh.point(mesh.from_vertex_handle(h0))), b = xy(mesh.point(mesh.to_vertex_handle(h0)));
        const glm::dvec2 c = xy(mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h0))));
        const glm::dvec2 d = xy(mesh.point(mesh.to_vertex_handle(mesh.next_halfedge_handle(h1))));
        // Delaunay: flip when d lies inside the circumcircle of the counter-clockwise face (a, b, c).
        const glm::dvec2 ad = a - d, bd = b - d, cd = c - d;
        const double incircle = glm::dot(ad, ad) * cross2(bd, cd) - glm::dot(bd, bd) * cross2(ad, cd) +
                                glm::dot(cd, cd) * cross2(ad, bd);
        if (incircle <= 1e-9 * glm::dot(ad, ad) * glm::dot(ad, ad)) continue;
        // The flipped pair must keep a positive area (a convex quad); Delaunay-violating edges have one, but check.
        // Faces (a, b, c) and (b, a, d) become (c, a, d) and (d, b, c).
        if (cross2(a - c, d - c) <= 0.0 || cross2(b - d, c - d) <= 0.0 || !mesh.is_flip_ok(e)) continue;
        mesh.flip(e);
        any = true;
      }
      if (!any) break;
    }
  };
  auto smooth = [&] {
    for (FinOMesh::VertexHandle v : mesh.vertices()) {
      if (mesh.is_boundary(v)) continue;
      FinOMesh::Point sum(0.0, 0.0, 0.0);
      int count = 0;
      for (FinOMesh::VertexHandle w : mesh.vv_range(v)) {
        sum += mesh.point(w);
        ++count;
      }
      if (count == 0) continue;
      const FinOMesh::Point old = mesh.point(v);
      mesh.set_point(v, sum / static_cast<double>(count));
      bool ok = true;
      for (FinOMesh::FaceHandle f : mesh.vf_range(v))
        if (signedArea2(mesh, f) <= 0.0) ok = false;
      if (!ok) mesh.set_point(v, old);
    }
  };
  for (int round = 0; round < kRefineRounds; ++round) {
    splitLong(4.0 / 3.0 * h);
    flipAll();
    smooth();
  }
  flipAll();
  for (int pass = 0; pass < 16; ++pass) {
    bool any = false;
    const std::size_t ne = mesh.n_edges();
    for (std::size_t i = 0; i < ne; ++i) {
      const FinOMesh::EdgeHandle e(static_cast<int>(i));
      if (mesh.is_boundary(e)) continue;
      const FinOMesh::HalfedgeHandle he = mesh.halfedge_handle(e, 0);
      const FinOMesh::VertexHandle a = mesh.from_vertex_handle(he), b = mesh.to_vertex_handle(he);
      if (!mesh.is_boundary(a) || !mesh.is_boundary(b)) continue;
      mesh.split(e, 0.5 * (mesh.point(a) + mesh.point(b)));
      any = true;
    }
    if (!any) break;
  }
}

struct FinSolid {
  MeshData mesh;
  std::vector<FinRootSection> root;
};

FinSolid buildFinSolid(const FishModel& model, const BodySurface& surface, const MeshData& body, const FinModel& fin) {
  FinSolid out;
  const std::vector<glm::dvec2> poly = finPolygon(fin);
  const std::size_t P = poly.size();
  const std::vector<std::uint32_t> tris = triangulateSimplePolygon(poly);  // positive area in the photo frame
  if (P < 3 || tris.empty()) return out;

  // 1. The polygon, triangulated with inner vertices.
  FinOMesh flat;
  std::vector<FinOMesh::VertexHandle> vh(P);
  for (std::size_t i = 0; i < P; ++i) vh[i] = flat.add_vertex(FinOMesh::Point(poly[i].x, poly[i].y, 0.0));
  for (std::size_t t = 0; t + 2 < tris.size(); t += 3) flat.add_face(vh[tris[t]], vh[tris[t + 1]], vh[tris[t + 2]]);
  double perimeter = 0.0;
  for (std::size_t i = 0; i < P; ++i) perimeter += glm::length(poly[(i + 1) % P] - poly[i]);
  refineInPlane(flat, perimeter / static_cast<double>(P));
  const std::size_t V = flat.n_vertices();  // the outline samples keep indices 0..P-1
  std::vector<glm::dvec2> src(V);
  for (std::size_t i = 0; i < V; ++i) src[i] = xy(flat.point(FinOMesh::VertexHandle(static_cast<int>(i))));

  // 2. Root and rim: the root arc's ends belong to the rim (thickness 0 there, where the root strip closes).
  const std::vector<std::size_t> arc = rootArc(poly, fin.baseA, fin.baseB);
  std::vector<char> isRoot(V, 0);
  for (std::size_t k = 1; k + 1 < arc.size(); ++k) isRoot[arc[k]] = 1;
  std::vector<glm::dvec2> rootLine, rimLine;
  for (std::size_t i : arc) rootLine.push_back(poly[i]);
  for (std::size_t i = arc.back();; i = (i + 1) % P) {
    rimLine.push_back(poly[i]);
    if (i == arc.front()) break;
  }
  // Position along the root (0..1 by length), for the thickness' taper towards the root's ends.
  std::vector<double> rootPos(rootLine.size(), 0.0);
  for (std::size_t k = 1; k < rootLine.size(); ++k) rootPos[k] = rootPos[k - 1] + glm::length(rootLine[k] - rootLine[k - 1]);
  const double rootLen = rootPos.back();
  for (double& r : rootPos) r = rootLen > 0.0 ? r / rootLen : 0.5;

  // 3. Thickness: T at the root (tapering over its outer thirds), to 0 at the rim; sqrt-shaped near the rim so the
  // rim is rounded, not a wedge.
  const double T = fin.settings.thicknessPercent / 100.0 * model.axis.length();
  std::vector<double> thick(V, 0.0), dRoot(V, 0.0);
  std::vector<PolylineHit> rootHit(V);
  double reach = 0.0;
  for (std::size_t i = 0; i < V; ++i) {
    rootHit[i] = closestOnPolyline(rootLine, src[i]);
    dRoot[i] = rootHit[i].distance;
    reach = std::max(reach, dRoot[i]);
  }
  for (std::size_t i = 0; i < V; ++i) {
    const bool onBoundary = i < P;
    if (onBoundary && !isRoot[i]) continue;  // rim (and the root's two ends): 0
    const double dRim = closestOnPolyline(rimLine, src[i]).distance;
    const double lambda = isRoot[i] ? 1.0 : dRim / std::max(dRim + dRoot[i], 1e-12);
    const PolylineHit& rh = rootHit[i];
    const double sigma = rootLine.size() > 1
                             ? rootPos[rh.segment] + rh.t * (rootPos[rh.segment + 1] - rootPos[rh.segment])
                             : 0.5;
    const double alongRoot = std::sqrt(std::clamp(3.0 * std::min(sigma, 1.0 - sigma), 0.05, 1.0));
    thick[i] = T * alongRoot * std::sqrt(lambda) * (0.35 + 0.65 * lambda);
  }

  // 4. The mid-surface: placed, its root moved onto the body surface, the move fading out away from the root.
  const FinPlacement pl = placement(model, fin, poly);
  std::vector<glm::dvec3> mid(V);
  for (std::size_t i = 0; i < V; ++i) mid[i] = pl.place(model, src[i]);
  std::vector<glm::dvec3> rootMove(rootLine.size());
  for (std::size_t k = 0; k < rootLine.size(); ++k) {
    const glm::dvec3 w = pl.place(model, rootLine[k]);
    const glm::dvec2 q = worldToPhoto(model, w);
    glm::dvec3 target;
    if (fin.paired) {
      // Over the flank (the body at least the root thickness deep there): straight in depth onto the surface, so
      // the side view keeps the fin where the photo has it. Elsewhere (a pelvic root along the belly's outline) the
      // nearest point of the body, the least move that puts it on the flank.
      const double z = surface.depthAt(q).z;
      target = z >= T ? photoToWorld(model, q, z) : closestPointOnMesh(body, w);
    } else {
      // On the ridge, sunk along the outline's inward normal just so far that the root's front and back edges
      // (at +-half its thickness) touch the surface too (the ridge is curved, so at the outline itself they would
      // stand a little off it), by at most half of that half-thickness (where the body is about as thin as the fin,
      // as at the tapered tail, they cannot touch any deeper).
      glm::dvec2 inward(0.0);
      const glm::dvec2 onOutline = surface.closestOutlinePoint(q, &inward);
      const double half = 0.5 * thick[arc[k]];
      double lo = 0.0, hi = 0.5 * half;
      if (half > 0.0 && surface.depthAt(onOutline + hi * inward).z >= half) {
        for (int it = 0; it < 30; ++it) {
          const double m = 0.5 * (lo + hi);
          (surface.depthAt(onOutline + m * inward).z >= half ? hi : lo) = m;
        }
      } else {
        hi = 0.0;
      }
      target = photoToWorld(model, onOutline + hi * inward, 0.0);
    }
    rootMove[k] = target - w;
  }
  const double falloff = std::max(kRootFalloff * reach, 1e-9);
  std::vector<double> weight(V, 0.0);
  for (std::size_t i = 0; i < V; ++i) {
    const PolylineHit& rh = rootHit[i];
    const glm::dvec3 move = rootLine.size() > 1
                                ? (1.0 - rh.t) * rootMove[rh.segment] + rh.t * rootMove[rh.segment + 1]
                                : rootMove[0];
    const double f = std::max(0.0, 1.0 - dRoot[i] / falloff);
    weight[i] = f * f;
    mid[i] += weight[i] * move;
  }
  // A paired fin lies on the flank: nowhere below the surface (plus its half-thickness away from the root).
  if (fin.paired) {
    for (std::size_t i = 0; i < V; ++i) {
      const BodySurface::Depth d = surface.depthAt(worldToPhoto(model, mid[i]));
      if (d.z <= 0.0) continue;
      const double zMin = d.z + 0.5 * thick[i] * (1.0 - weight[i]);
      if (mid[i].z < zMin) mid[i].z = zMin;
    }
  }
  for (std::size_t k = 0; k < rootLine.size(); ++k) {
    const glm::dvec3 placed = pl.place(model, rootLine[k]);
    const glm::vec3 w(placed + rootMove[k]);
    out.root.push_back({w, w, w, glm::vec3(placed)});
  }

  // 5. Mid-surface normals (OpenMesh, from the placed triangles), oriented to the placement's front (+z when flat).
  for (std::size_t i = 0; i < V; ++i)
    flat.set_point(FinOMesh::VertexHandle(static_cast<int>(i)), FinOMesh::Point(mid[i].x, mid[i].y, mid[i].z));
  flat.update_normals();
  glm::dvec3 sum(0.0);
  for (std::size_t i = 0; i < V; ++i) {
    const FinOMesh::Normal& nn = flat.normal(FinOMesh::VertexHandle(static_cast<int>(i)));
    sum += glm::dvec3(nn[0], nn[1], nn[2]);
  }
  const double orient = glm::dot(sum, pl.normal()) < 0.0 ? -1.0 : 1.0;

  // 6. The solid: a front and a back copy of every vertex with thickness, one vertex on the rim; front triangles,
  // back triangles reversed, and a strip closing the root.
  FinOMesh solid;
  std::vector<FinOMesh::VertexHandle> front(V), back(V);
  std::vector<glm::vec2> uvOf;
  for (std::size_t i = 0; i < V; ++i) {
    const FinOMesh::Normal& nn = flat.normal(FinOMesh::VertexHandle(static_cast<int>(i)));
    glm::dvec3 n = orient * glm::dvec3(nn[0], nn[1], nn[2]);
    n = glm::length(n) > 1e-12 ? glm::normalize(n) : pl.normal();
    const glm::dvec2 uv = photoToUV(model, src[i]);
    if (thick[i] > 0.0) {
      const glm::dvec3 a = mid[i] + 0.5 * thick[i] * n, b = mid[i] - 0.5 * thick[i] * n;
      front[i] = solid.add_vertex(FinOMesh::Point(a.x, a.y, a.z));
      back[i] = solid.add_vertex(FinOMesh::Point(b.x, b.y, b.z));
      uvOf.push_back(glm::vec2(uv));
      uvOf.push_back(glm::vec2(uv));
    } else {
      front[i] = back[i] = solid.add_vertex(FinOMesh::Point(mid[i].x, mid[i].y, mid[i].z));
      uvOf.push_back(glm::vec2(uv));
    }
  }
  std::vector<OmFace> faces;
  for (FinOMesh::FaceHandle f : flat.faces()) {
    auto it = flat.cfv_iter(f);
    const std::size_t a = static_cast<std::size_t>((*it).idx()), b = static_cast<std::size_t>((*++it).idx()),
                      c = static_cast<std::size_t>((*++it).idx());
    faces.push_back({front[a], front[b], front[c]});
    faces.push_back({back[a], back[c], back[b]});
  }
  for (FinOMesh::HalfedgeHandle he : flat.halfedges()) {
    if (!flat.is_boundary(flat.edge_handle(he)) || flat.is_boundary(he)) continue;
    // The front triangle holds a -> b; the strip holds b -> a on the front and a -> b on the back.
    const std::size_t a = static_cast<std::size_t>(flat.from_vertex_handle(he).idx());
    const std::size_t b = static_cast<std::size_t>(flat.to_vertex_handle(he).idx());
    const bool da = front[a] != back[a], db = front[b] != back[b];
    if (da && db) {
      faces.push_back({front[b], front[a], back[a]});
      faces.push_back({front[b], back[a], back[b]});
    } else if (da) {
      faces.push_back({front[b], front[a], back[a]});
    } else if (db) {
      faces.push_back({front[b], front[a], back[b]});
    }
  }
  // Outward: positive enclosed volume; the photo -> world flip and the placement decide, so check on the geometry.
  addOutwardFaces(solid, faces);
  copyOut(solid, out.mesh, glm::vec3(pl.normal()));
  out.mesh.uvs = std::move(uvOf);
  // The root's front and back edges (the root strip's vertices).
  for (std::size_t k = 1; k + 1 < arc.size(); ++k) {
    out.root[k].front = out.mesh.positions[static_cast<std::size_t>(front[arc[k]].idx())];
    out.root[k].back = out.mesh.positions[static_cast<std::size_t>(back[arc[k]].idx())];
  }
  return out;
}

}  // namespace

std::vector<FinMesh> finMeshes(const FishModel& model) {
  std::vector<FinMesh> out;
  if (model.fins.empty()) return out;
  const BodySurface surface(model);
  bool paired = false;
  for (const FinModel& fin : model.fins) paired = paired || fin.paired;
  const MeshData body = paired ? bodyMesh(model) : MeshData{};  // paired roots go onto its nearest point
  for (std::size_t f = 0; f < model.fins.size(); ++f) {
    const FinModel& fin = model.fins[f];
    if (fin.outline.size() < 3) continue;
    FinSolid solid = buildFinSolid(model, surface, body, fin);
    FinMesh near;
    near.kind = fin.kind;
    near.fin = static_cast<int>(f);
    near.mesh = std::move(solid.mesh);
    near.root = solid.root;
    if (fin.paired) {
      FinMesh twin;
      twin.kind = fin.kind;
      twin.fin = static_cast<int>(f);
      twin.twin = true;
      twin.mesh = mirroredThroughZ(near.mesh);
      twin.root = solid.root;
      for (FinRootSection& r : twin.root) {
        r.centre.z = -r.centre.z;
        r.front.z = -r.front.z;
        r.back.z = -r.back.z;
        r.placed.z = -r.placed.z;
      }
      out.push_back(std::move(near));
      out.push_back(std::move(twin));
    } else {
      out.push_back(std::move(near));
    }
  }
  return out;
}

double maxFinRootGap(const MeshData& body, const std::vector<FinMesh>& fins) {
  double worst = 0.0;
  for (const FinMesh& f : fins)
    for (const FinRootSection& r : f.root) {
      double gap = std::numeric_limits<double>::infinity();
      for (const glm::vec3& p : {r.centre, r.front, r.back})
        gap = std::min(gap, insideMesh(body, glm::dvec3(p)) ? 0.0 : distanceToMesh(body, glm::dvec3(p)));
      worst = std::max(worst, gap);
    }
  return worst;
}

}  // namespace fish
