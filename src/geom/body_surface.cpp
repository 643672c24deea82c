#include "body_surface.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <glm/geometric.hpp>

namespace fish {

namespace {

double smoothstep(double e0, double e1, double x) {
  if (e1 <= e0) return x >= e1 ? 1.0 : 0.0;
  const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// Relative u on the texture for a relative u c in [-1, 1] on the ring (see body_surface.h).
double ridgeTextureU(double c) {
  const double a = std::min(std::abs(c), 1.0);
  const double theta = std::acos(a);
  const double w = 1.0 - smoothstep(0.0, kRidgeTextureAngle, theta);
  const double h = (1.0 - w) * a + w * (1.0 - 2.0 * theta / std::numbers::pi);
  return c < 0.0 ? -h : h;
}

// Half the caudal fin's root thickness; negative without a caudal fin (no taper).
double caudalHalfThickness(const FishModel& m) {
  for (const FinModel& f : m.fins)
    if (f.kind == Part::Caudal) return 0.5 * f.settings.thicknessPercent / 100.0 * m.axis.length();
  return -1.0;
}

// Apexes: the outline's extreme points along the axis (on the outline, so the silhouette keeps its tips).
void outlineTips(const std::vector<glm::dvec2>& dense, glm::dvec2 d, glm::dvec2& lo, glm::dvec2& hi) {
  lo = hi = dense.front();
  for (const glm::dvec2 p : dense) {
    if (glm::dot(p, d) < glm::dot(lo, d)) lo = p;
    if (glm::dot(p, d) > glm::dot(hi, d)) hi = p;
  }
}

}  // namespace

double tailApexParam(const FishModel& m) {
  if (m.bodyOutline.size() < 3) return 0.0;
  glm::dvec2 lo, hi;
  outlineTips(m.bodyOutline.sample(16 * m.bodyOutline.size()), m.axis.direction(), lo, hi);
  return m.axis.param(lo);
}

bool sliceAcross(const std::vector<double>& al, const std::vector<double>& ac, double along, double& lo, double& hi) {
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  const std::size_t n = al.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = (i + 1) % n;
    const double a0 = al[i] - along, a1 = al[j] - along;
    if ((a0 <= 0.0) == (a1 <= 0.0)) continue;
    const double t = a0 / (a0 - a1);
    const double c = ac[i] + t * (ac[j] - ac[i]);
    lo = std::min(lo, c);
    hi = std::max(hi, c);
  }
  return hi >= lo;
}

double tailTaperFactor(const FishModel& m, double s, double tailS, double depth) {
  const double target = caudalHalfThickness(m);
  if (target < 0.0 || !(depth > target)) return 1.0;
  const double w = smoothstep(0.0, kTailTaperLength, s - tailS);
  return (target + (depth - target) * w) / depth;
}

BodyRings loftRings(const FishModel& m) {
  BodyRings out;
  const int K = static_cast<int>(m.sections.size());
  const int S = m.params.sectionSamples;
  if (K < 1 || S < 3 || m.bodyOutline.size() < 3) return out;
  const BodyAxis& ax = m.axis;
  const glm::dvec2 d = ax.direction(), n = ax.normalUp();
  const double L = ax.length();
  const double depthScale = m.params.depthScale;

  const std::vector<glm::dvec2> dense = m.bodyOutline.sample(16 * m.bodyOutline.size());
  glm::dvec2 lo, hi;
  outlineTips(dense, d, lo, hi);
  out.tail = lo;
  out.snout = hi;
  out.tailS = ax.param(lo);
  out.snoutS = ax.param(hi);

  // The outline in the axis frame (origin at the tail, along d, across n), for the cap rings' slices.
  std::vector<double> al(dense.size()), ac(dense.size());
  for (std::size_t i = 0; i < dense.size(); ++i) {
    al[i] = glm::dot(dense[i] - ax.tail, d);
    ac[i] = glm::dot(dense[i] - ax.tail, n);
  }

  // Each section's curve sampled once: S points, their u extent and largest |v|.
  struct Sampled {
    std::vector<glm::dvec2> uv;
    double uMin, uMax, vMax;
    double mid() const { return 0.5 * (uMin + uMax); }
    double half() const { return 0.5 * (uMax - uMin); }
  };
  std::vector<Sampled> sampled(static_cast<std::size_t>(K));
  for (int k = 0; k < K; ++k) {
    Sampled& sm = sampled[static_cast<std::size_t>(k)];
    m.sections[static_cast<std::size_t>(k)].shape.sampleInto(S, sm.uv);
    sm.uMin = std::numeric_limits<double>::infinity();
    sm.uMax = -sm.uMin;
    sm.vMax = 0.0;
    for (const glm::dvec2 q : sm.uv) {
      sm.uMin = std::min(sm.uMin, q.x);
      sm.uMax = std::max(sm.uMax, q.x);
      sm.vMax = std::max(sm.vMax, std::abs(q.y));
    }
  }
  // Distance of section k's centre (its u-extent's middle) from the axis line.
  auto sectionCentre = [&](int k) {
    return glm::dot(m.sections[static_cast<std::size_t>(k)].center - ax.tail, n) +
           sampled[static_cast<std::size_t>(k)].mid();
  };
  // A ring from section k's curve: u about `centreU` (across the axis line), scaled by `scale`, at axis position s.
  auto makeRing = [&](int k, double s, double centreU, double scale) {
    const Sampled& sm = sampled[static_cast<std::size_t>(k)];
    const double mid = sm.mid();
    const double taper = tailTaperFactor(m, s, out.tailS, sm.vMax * scale * depthScale);
    LoftRing r;
    r.s = s;
    r.world.resize(static_cast<std::size_t>(S));
    r.photo.resize(r.world.size());
    r.texPhoto.resize(r.world.size());
    const glm::dvec2 onAxis = ax.tail + s * L * d;
    const double half = sm.half() * scale;
    for (std::size_t j = 0; j < static_cast<std::size_t>(S); ++j) {
      const double u = centreU + (sm.uv[j].x - mid) * scale;
      const glm::dvec2 p = onAxis + u * n;
      r.photo[j] = p;
      r.world[j] = photoToWorld(m, p, sm.uv[j].y * scale * depthScale * taper);
      const double c = half > 0.0 ? (u - centreU) / half : 0.0;
      r.texPhoto[j] = onAxis + (centreU + ridgeTextureU(c) * half) * n;
    }
    return r;
  };
  // Section k's ring: its own centre and size.
  auto sectionRing = [&](int k) { return makeRing(k, m.sections[static_cast<std::size_t>(k)].s, sectionCentre(k), 1.0); };
  // A cap ring at s from end section k: the outline's slice there gives its centre and size.
  auto capRing = [&](int k, double s, double apexS, glm::dvec2 apex) {
    const BodySection& sec = m.sections[static_cast<std::size_t>(k)];
    const double secHalf = sampled[static_cast<std::size_t>(k)].half();
    double a = 0.0, b = 0.0, centreU = 0.0, half = 0.0;
    if (sliceAcross(al, ac, s * L, a, b)) {
      centreU = 0.5 * (a + b);
      half = 0.5 * (b - a);
    } else {
      // The slice misses the outline (cannot happen between a section and its apex; stay finite): linear.
      const double f = std::abs(sec.s - apexS) > 0.0 ? std::clamp((s - apexS) / (sec.s - apexS), 0.0, 1.0) : 0.0;
      const double apexU = glm::dot(apex - ax.tail, n);
      centreU = apexU + f * (sectionCentre(k) - apexU);
      half = f * secHalf;
    }
    const double scale = secHalf > 0.0 ? half / secHalf : 0.0;
    return makeRing(k, s, centreU, scale);
  };

  const int n1 = kBodyCapRings + 1;
  auto capDistance = [&](int i) {  // fraction of the end gap, i = 1..kBodyCapRings (largest first)
    const double f = static_cast<double>(n1 - i) / n1;
    return f * f;
  };
  out.rings.reserve(static_cast<std::size_t>(K + 2 * kBodyCapRings));
  const double tailGap = m.sections.front().s - out.tailS;
  for (int i = kBodyCapRings; i >= 1; --i)
    out.rings.push_back(capRing(0, out.tailS + tailGap * capDistance(i), out.tailS, out.tail));
  for (int k = 0; k < K; ++k) out.rings.push_back(sectionRing(k));
  const double snoutGap = out.snoutS - m.sections.back().s;
  for (int i = 1; i <= kBodyCapRings; ++i)
    out.rings.push_back(capRing(K - 1, out.snoutS - snoutGap * capDistance(i), out.snoutS, out.snout));
  return out;
}

BodySurface::BodySurface(const FishModel& m) {
  const BodyRings br = loftRings(m);
  m_tail = m.axis.tail;
  m_dir = m.axis.direction();
  m_up = m.axis.normalUp();
  m_length = m.axis.length();
  m_tailS = br.tailS;
  m_snoutS = br.snoutS;
  for (const LoftRing& lr : br.rings) {
    Ring r;
    r.s = lr.s;
    r.uMin = std::numeric_limits<double>::infinity();
    r.uMax = -r.uMin;
    r.uz.reserve(lr.world.size());
    for (std::size_t j = 0; j < lr.world.size(); ++j) {
      const double u = glm::dot(lr.photo[j] - m_tail, m_up);
      r.uz.push_back({u, lr.world[j].z});
      r.uMin = std::min(r.uMin, u);
      r.uMax = std::max(r.uMax, u);
    }
    m_rings.push_back(std::move(r));
  }
  if (br.rings.empty()) return;
  // The mesh's section by z = 0: tops (sample 0), then bottoms (sample S / 2) backwards.
  m_outline.push_back(br.tail);
  for (const LoftRing& lr : br.rings) m_outline.push_back(lr.photo.front());
  m_outline.push_back(br.snout);
  for (auto it = br.rings.rbegin(); it != br.rings.rend(); ++it) m_outline.push_back(it->photo[it->photo.size() / 2]);
  m_outlineSign = polygonArea(m_outline) >= 0.0 ? 1.0 : -1.0;
}

double BodySurface::ringDepth(const Ring& r, double u, double inset, double& uUsed) const {
  if (inset > 0.0) {
    const double margin = inset * 0.5 * (r.uMax - r.uMin);
    u = std::clamp(u, r.uMin + margin, std::max(r.uMin + margin, r.uMax - margin));
  }
  uUsed = u;
  double best = 0.0;
  const std::size_t n = r.uz.size();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = r.uz[i], b = r.uz[(i + 1) % n];
    if ((a.x <= u) == (b.x <= u)) continue;
    const double t = (u - a.x) / (b.x - a.x);
    best = std::max(best, a.y + t * (b.y - a.y));
  }
  return best;
}

BodySurface::Depth BodySurface::depthAt(glm::dvec2 photo, double inset) const {
  Depth out;
  out.u = glm::dot(photo - m_tail, m_up);
  const double s = m_length > 0.0 ? glm::dot(photo - m_tail, m_dir) / m_length : 0.0;
  // Not a point (a fin moved by a non-finite setting): no surface there; the NaN goes on to the mesh, which the
  // model file writer refuses.
  if (m_rings.empty() || !std::isfinite(s) || !std::isfinite(out.u)) return out;
  double u0 = out.u, u1 = out.u;
  if (s <= m_rings.front().s) {
    const double z = ringDepth(m_rings.front(), out.u, inset, u0);
    const double gap = m_rings.front().s - m_tailS;
    const double w = gap > 0.0 ? std::clamp((s - m_tailS) / gap, 0.0, 1.0) : 0.0;
    out.z = w * z;
    out.u = u0;
    return out;
  }
  if (s >= m_rings.back().s) {
    const double z = ringDepth(m_rings.back(), out.u, inset, u0);
    const double gap = m_snoutS - m_rings.back().s;
    const double w = gap > 0.0 ? std::clamp((m_snoutS - s) / gap, 0.0, 1.0) : 0.0;
    out.z = w * z;
    out.u = u0;
    return out;
  }
  const auto it = std::upper_bound(m_rings.begin(), m_rings.end(), s, [](double v, const Ring& r) { return v < r.s; });
  const Ring& b = *it;
  const Ring& a = *(it - 1);
  const double w = b.s > a.s ? (s - a.s) / (b.s - a.s) : 0.0;
  const double za = ringDepth(a, out.u, inset, u0), zb = ringDepth(b, out.u, inset, u1);
  out.z = (1.0 - w) * za + w * zb;
  out.u = (1.0 - w) * u0 + w * u1;
  return out;
}

glm::dvec2 BodySurface::atU(glm::dvec2 photo, double u) const {
  return photo + (u - glm::dot(photo - m_tail, m_up)) * m_up;
}

glm::dvec2 BodySurface::closestOutlinePoint(glm::dvec2 p, glm::dvec2* inward) const {
  glm::dvec2 best = p, bestDir(0.0);
  double bestD = std::numeric_limits<double>::infinity();
  const std::size_t n = m_outline.size();
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = m_outline[i], b = m_outline[(i + 1) % n];
    const glm::dvec2 ab = b - a;
    const double l2 = glm::dot(ab, ab);
    const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    const glm::dvec2 q = a + t * ab;
    const double dd = glm::dot(p - q, p - q);
    if (dd < bestD) {
      bestD = dd;
      best = q;
      bestDir = ab;
    }
  }
  if (inward) {
    // Counter-clockwise (positive polygonArea): the inside is to the left of each segment, (-dy, dx).
    const double len = glm::length(bestDir);
    *inward = len > 0.0 ? m_outlineSign * glm::dvec2(-bestDir.y, bestDir.x) / len : glm::dvec2(0.0);
  }
  return best;
}

}  // namespace fish
