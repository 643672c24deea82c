#include "mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "spline.h"

namespace fish {

namespace {

inline std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) { return (std::uint64_t(a) << 32) | b; }

std::vector<std::uint64_t> undirectedEdges(const MeshData& m) {
  std::vector<std::uint64_t> e;
  e.reserve(m.indices.size());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = m.indices[t + k], b = m.indices[t + (k + 1) % 3];
      e.push_back(edgeKey(std::min(a, b), std::max(a, b)));
    }
  std::sort(e.begin(), e.end());
  return e;
}

inline double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

}  // namespace

double meshVolume(const MeshData& m) {
  double v = 0.0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::dvec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]],
                     c = m.positions[m.indices[t + 2]];
    v += glm::dot(a, glm::cross(b, c));
  }
  return v / 6.0;
}

double meshArea(const MeshData& m) {
  double s = 0.0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::dvec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]],
                     c = m.positions[m.indices[t + 2]];
    s += 0.5 * glm::length(glm::cross(b - a, c - a));
  }
  return s;
}

std::size_t boundaryEdgeCount(const MeshData& m) {
  const std::vector<std::uint64_t> e = undirectedEdges(m);
  std::size_t count = 0;
  for (std::size_t i = 0; i < e.size();) {
    std::size_t j = i;
    while (j < e.size() && e[j] == e[i]) ++j;
    if (j - i == 1) ++count;
    i = j;
  }
  return count;
}

long long eulerCharacteristic(const MeshData& m) {
  std::vector<std::uint64_t> e = undirectedEdges(m);
  e.erase(std::unique(e.begin(), e.end()), e.end());
  std::vector<std::uint32_t> v(m.indices);
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return static_cast<long long>(v.size()) - static_cast<long long>(e.size()) +
         static_cast<long long>(m.triangleCount());
}

bool isClosedTwoManifold(const MeshData& m) {
  if (m.indices.empty() || m.indices.size() % 3) return false;
  std::vector<std::uint64_t> directed;
  directed.reserve(m.indices.size());
  for (std::size_t t = 0; t < m.indices.size(); t += 3)
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = m.indices[t + k], b = m.indices[t + (k + 1) % 3];
      if (a == b) return false;  // degenerate index triple
      directed.push_back(edgeKey(a, b));
    }
  std::sort(directed.begin(), directed.end());
  for (std::size_t i = 1; i < directed.size(); ++i)
    if (directed[i] == directed[i - 1]) return false;  // a directed edge twice: inconsistent or non-manifold
  for (const std::uint64_t e : directed) {
    const std::uint64_t rev = edgeKey(static_cast<std::uint32_t>(e & 0xffffffffu), static_cast<std::uint32_t>(e >> 32));
    if (!std::binary_search(directed.begin(), directed.end(), rev)) return false;  // boundary edge
  }
  // One fan per vertex: in each triangle (v, x, y) (counter-clockwise) link x -> y; the links around v must form
  // a single cycle through all of v's triangles.
  struct Corner {
    std::uint32_t v, x, y;
  };
  std::vector<Corner> corners;
  corners.reserve(m.indices.size());
  for (std::size_t t = 0; t < m.indices.size(); t += 3)
    for (int k = 0; k < 3; ++k)
      corners.push_back({m.indices[t + k], m.indices[t + (k + 1) % 3], m.indices[t + (k + 2) % 3]});
  std::sort(corners.begin(), corners.end(), [](const Corner& a, const Corner& b) {
    return a.v != b.v ? a.v < b.v : a.x < b.x;
  });
  for (std::size_t i = 0; i < corners.size();) {
    std::size_t j = i;
    while (j < corners.size() && corners[j].v == corners[i].v) ++j;
    const auto first = corners.begin() + static_cast<std::ptrdiff_t>(i);
    const auto last = corners.begin() + static_cast<std::ptrdiff_t>(j);
    std::uint32_t x = corners[i].x;
    std::size_t steps = 0;
    do {
      const auto it = std::lower_bound(first, last, x, [](const Corner& c, std::uint32_t key) { return c.x < key; });
      if (it == last || it->x != x) return false;
      x = it->y;
      ++steps;
    } while (x != corners[i].x && steps <= j - i);
    if (steps != j - i) return false;
    i = j;
  }
  return true;
}

namespace {

// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection, 5.1.5).
glm::dvec3 closestOnTriangle(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c) {
  const glm::dvec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  const glm::dvec3 bp = p - b;
  const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  const glm::dvec3 cp = p - c;
  const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

}  // namespace

MeshData mirroredThroughZ(const MeshData& in) {
  MeshData m = in;
  for (glm::vec3& p : m.positions) p.z = -p.z;
  for (glm::vec3& n : m.normals) n.z = -n.z;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) std::swap(m.indices[t + 1], m.indices[t + 2]);
  return m;
}

glm::dvec3 closestPointOnMesh(const MeshData& m, const glm::dvec3& p) {
  double best = std::numeric_limits<double>::infinity();
  glm::dvec3 out = p;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    const glm::dvec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]], c = m.positions[m.indices[t + 2]];
    // The triangle's bounding box farther than the best so far: skip the exact test.
    const glm::dvec3 lo = glm::min(a, glm::min(b, c)), hi = glm::max(a, glm::max(b, c));
    const glm::dvec3 gap = glm::max(glm::dvec3(0.0), glm::max(lo - p, p - hi));
    if (glm::dot(gap, gap) >= best) continue;
    const glm::dvec3 q = closestOnTriangle(p, a, b, c);
    const double d = glm::dot(p - q, p - q);
    if (d < best) {
      best = d;
      out = q;
    }
  }
  return out;
}

double distanceToMesh(const MeshData& m, const glm::dvec3& p) {
  if (m.indices.size() < 3) return std::numeric_limits<double>::infinity();
  return glm::length(p - closestPointOnMesh(m, p));
}

bool insideMesh(const MeshData& m, const glm::dvec3& p) {
  const glm::dvec3 dir = glm::normalize(glm::dvec3(1.0, 0.0137, 0.0071));
  int crossings = 0;
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    // Moeller-Trumbore, counting hits with a positive ray parameter.
    const glm::dvec3 a = m.positions[m.indices[t]], b = m.positions[m.indices[t + 1]], c = m.positions[m.indices[t + 2]];
    const glm::dvec3 e1 = b - a, e2 = c - a, h = glm::cross(dir, e2);
    const double det = glm::dot(e1, h);
    if (std::abs(det) < 1e-14) continue;
    const double inv = 1.0 / det;
    const glm::dvec3 s = p - a;
    const double u = inv * glm::dot(s, h);
    if (u < 0.0 || u > 1.0) continue;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = inv * glm::dot(dir, q);
    if (v < 0.0 || u + v > 1.0) continue;
    if (inv * glm::dot(e2, q) > 0.0) ++crossings;
  }
  return crossings % 2 == 1;
}

std::size_t coincidentFaceCount(const MeshData& m, double tol) {
  // Each triangle's corners, quantised and sorted, as a key; equal keys (or neighbours within one quantum) match.
  struct Key {
    std::array<long long, 9> q;
    bool operator<(const Key& o) const { return q < o.q; }
    bool operator==(const Key& o) const { return q == o.q; }
  };
  const double cell = std::max(tol, 1e-12) * 2.0;
  std::vector<Key> keys;
  keys.reserve(m.triangleCount());
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    std::array<std::array<long long, 3>, 3> c;
    for (int k = 0; k < 3; ++k) {
      const glm::vec3 p = m.positions[m.indices[t + static_cast<std::size_t>(k)]];
      for (int d = 0; d < 3; ++d) c[static_cast<std::size_t>(k)][static_cast<std::size_t>(d)] = std::llround(p[d] / cell);
    }
    std::sort(c.begin(), c.end());
    Key key;
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) key.q[static_cast<std::size_t>(3 * k + d)] = c[static_cast<std::size_t>(k)][static_cast<std::size_t>(d)];
    keys.push_back(key);
  }
  std::sort(keys.begin(), keys.end());
  std::size_t pairs = 0;
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j] == keys[i]) ++j;
    pairs += (j - i) * (j - i - 1) / 2;
    i = j;
  }
  return pairs;
}

bool isOutwardOriented(const MeshData& m) { return isClosedTwoManifold(m) && meshVolume(m) > 0.0; }

std::vector<std::uint32_t> triangulateSimplePolygon(const std::vector<glm::dvec2>& polygon) {
  std::vector<std::uint32_t> out;
  const std::size_t n = polygon.size();
  if (n < 3) return out;
  // Work on a counter-clockwise (positive area) index list.
  std::vector<std::uint32_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = static_cast<std::uint32_t>(i);
  if (polygonArea(polygon) < 0.0) std::reverse(v.begin(), v.end());
  out.reserve(3 * (n - 2));

  // Scale-aware tolerance for "strictly convex" and "inside".
  double extent = 0.0;
  for (const glm::dvec2 p : polygon) extent = std::max({extent, std::abs(p.x), std::abs(p.y)});
  const double eps = 1e-12 * std::max(1.0, extent * extent);

  auto isEar = [&](std::size_t ia, std::size_t ib, std::size_t ic) {
    const glm::dvec2 a = polygon[v[ia]], b = polygon[v[ib]], c = polygon[v[ic]];
    if (cross2(b - a, c - b) <= eps) return false;
    for (std::size_t k = 0; k < v.size(); ++k) {
      if (k == ia || k == ib || k == ic) continue;
      const glm::dvec2 p = polygon[v[k]];
      if (p == a || p == b || p == c) continue;  // a duplicate of a corner touches, it does not overlap
      if (cross2(b - a, p - a) >= -eps && cross2(c - b, p - b) >= -eps && cross2(a - c, p - c) >= -eps) return false;
    }
    return true;
  };

  std::size_t i = 0;     // candidate position in v
  std::size_t miss = 0;  // consecutive candidates that were not ears
  while (v.size() > 3) {
    const std::size_t m = v.size();
    const std::size_t ia = (i + m - 1) % m, ib = i % m, ic = (i + 1) % m;
    const glm::dvec2 a = polygon[v[ia]], b = polygon[v[ib]], c = polygon[v[ic]];
    const double turn = cross2(b - a, c - b);
    const bool collinear = std::abs(turn) <= eps && glm::dot(b - a, c - b) >= 0.0;
    if (collinear) {
      // b lies on the segment a-c: drop it without a (zero-area) triangle.
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(ib));
      i = ib % v.size();
      miss = 0;
      continue;
    }
    if (isEar(ia, ib, ic) || miss > m) {
      // miss > m: no ear in a whole round (only possible through rounding on a nearly degenerate polygon); clip
      // the most convex vertex so the loop ends.
      std::size_t pick = ib;
      if (miss > m) {
        double best = -1e300;
        for (std::size_t k = 0; k < m; ++k) {
          const double t = cross2(polygon[v[k]] - polygon[v[(k + m - 1) % m]], polygon[v[(k + 1) % m]] - polygon[v[k]]);
          if (t > best) {
            best = t;
            pick = k;
          }
        }
      }
      const std::size_t pa = (pick + m - 1) % m, pc = (pick + 1) % m;
      out.push_back(v[pa]);
      out.push_back(v[pick]);
      out.push_back(v[pc]);
      v.erase(v.begin() + static_cast<std::ptrdiff_t>(pick));
      i = pick == 0 ? 0 : pick - 1;  // re-examine the neighbour before the clipped corner
      if (i >= v.size()) i = 0;
      miss = 0;
    } else {
      i = (i + 1) % m;
      ++miss;
    }
  }
  const glm::dvec2 a = polygon[v[0]], b = polygon[v[1]], c = polygon[v[2]];
  if (std::abs(cross2(b - a, c - b)) > eps) {
    out.push_back(v[0]);
    out.push_back(v[1]);
    out.push_back(v[2]);
  }
  return out;
}

}  // namespace fish
