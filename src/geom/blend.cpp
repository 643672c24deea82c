// Blendshapes: FishModel <-> canonical layout, weighted blends, and the body-only silhouette path of the fitting.
#include "blend.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <glm/geometric.hpp>

#include "error.h"
#include "model_builder.h"
#include "texture_fill.h"

namespace fish {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

[[noreturn]] void dataError(const std::string& m) { throw Error(ExitCode::DataErr, m); }

inline double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

// The axis of a frame: direction from headRight + tilt (the BodyAxis convention).
BodyAxis frameAxis(const CanonicalFrame& f) {
  BodyAxis ax;
  ax.headRight = f.headRight;
  ax.tiltDegrees = f.tiltDegrees;
  const double t = f.tiltDegrees * kDegToRad;
  const glm::dvec2 d = f.headRight ? glm::dvec2(std::cos(t), std::sin(t)) : glm::dvec2(-std::cos(t), std::sin(t));
  ax.tail = f.tail;
  ax.snout = f.tail + f.length * d;
  return ax;
}

// Photo <-> canonical for one axis (body length L = axis length).
// yScale stretches canonical y (FromCanonicalOptions::heightScale).
struct Mapper {
  glm::dvec2 tail, dir, up;
  double len, yScale;
  explicit Mapper(const BodyAxis& ax, double ys = 1.0)
      : tail(ax.tail), dir(ax.direction()), up(ax.normalUp()), len(ax.length()), yScale(ys) {}
  glm::dvec2 toCanon(glm::dvec2 p) const {
    const glm::dvec2 r = p - tail;
    return {glm::dot(r, dir) / len, glm::dot(r, up) / (len * yScale)};
  }
  glm::dvec2 toPhoto(glm::dvec2 c) const { return tail + (c.x * len) * dir + (c.y * yScale * len) * up; }
};

// Resamples a closed polyline to n points equal arc length apart, starting at poly[start].
template <std::size_t N>
void resampleClosed(const std::vector<glm::dvec2>& poly, std::size_t start, std::array<glm::dvec2, N>& out) {
  const std::size_t m = poly.size();
  std::vector<double> cum(m + 1, 0.0);
  for (std::size_t i = 0; i < m; ++i)
    cum[i + 1] = cum[i] + glm::length(poly[(start + i + 1) % m] - poly[(start + i) % m]);
  const double total = cum[m];
  std::size_t seg = 0;
  for (std::size_t k = 0; k < N; ++k) {
    const double target = total * static_cast<double>(k) / N;
    while (seg + 1 < m && cum[seg + 1] <= target) ++seg;
    const double len = cum[seg + 1] - cum[seg];
    const double t = len > 0.0 ? (target - cum[seg]) / len : 0.0;
    const glm::dvec2 a = poly[(start + seg) % m], b = poly[(start + seg + 1) % m];
    out[k] = k == 0 ? a : a + t * (b - a);
  }
}

// Control points of the closed uniform cubic B-spline interpolating q at t = j / n:
// (P[j-1] + 4 P[j] + P[j+1]) / 6 = q[j]. Jacobi iterations (diagonally dominant, error halves per sweep).
ClosedBSpline interpolatingSpline(const std::vector<glm::dvec2>& q) {
  const std::size_t n = q.size();
  std::vector<glm::dvec2> p(q), next(n);
  for (int it = 0; it < 80; ++it) {
    for (std::size_t j = 0; j < n; ++j) next[j] = (6.0 * q[j] - p[(j + n - 1) % n] - p[(j + 1) % n]) / 4.0;
    p.swap(next);
  }
  return ClosedBSpline{p};
}

// Bilinear RGBA sample at continuous pixel coordinates (pixel centres at integers); outside = 0.
void sampleRGBA(const Image& img, double x, double y, double out[4]) {
  out[0] = out[1] = out[2] = out[3] = 0.0;
  if (img.empty() || !std::isfinite(x) || !std::isfinite(y)) return;
  const double fx = std::floor(x), fy = std::floor(y);
  const double tx = x - fx, ty = y - fy;
  const int x0 = static_cast<int>(std::clamp(fx, -2.0, 1e9)), y0 = static_cast<int>(std::clamp(fy, -2.0, 1e9));
  const double wts[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
  const int xs[4] = {x0, x0 + 1, x0, x0 + 1}, ys[4] = {y0, y0, y0 + 1, y0 + 1};
  for (int i = 0; i < 4; ++i) {
    if (xs[i] < 0 || ys[i] < 0 || xs[i] >= img.width || ys[i] >= img.height || wts[i] == 0.0) continue;
    const std::uint8_t* px = img.at(xs[i], ys[i]);
    for (int c = 0; c < 4; ++c) out[c] += wts[i] * px[c];
  }
}

void putRGBA(Image& img, int x, int y, const double v[4]) {
  std::uint8_t* px = img.at(x, y);
  for (int c = 0; c < 4; ++c) px[c] = static_cast<std::uint8_t>(std::clamp(std::lround(v[c]), 0L, 255L));
}

// Lowest and highest ring sample (offset + u) of a canonical section, S samples at t = j / S.
void sectionExtent(const CanonicalSection& s, double& lo, double& hi) {
  ClosedBSpline sp;
  sp.control.assign(s.shape.begin(), s.shape.end());
  lo = std::numeric_limits<double>::infinity();
  hi = -lo;
  for (int j = 0; j < kCanonSectionSamples; ++j) {
    const double u = sp.eval(static_cast<double>(j) / kCanonSectionSamples).x;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  lo += s.offset;
  hi += s.offset;
}

// The outline points with the smallest and largest x (the loft's apexes).
void outlineTips(const std::array<glm::dvec2, kCanonOutlinePoints>& o, glm::dvec2& tail, glm::dvec2& snout) {
  tail = snout = o[0];
  for (const glm::dvec2 p : o) {
    if (p.x < tail.x) tail = p;
    if (p.x > snout.x) snout = p;
  }
}

// Where x (canonical) lies between the section stations x_k = (k + 0.5) / K_c, clamped to the first and last:
// section k, fraction t towards k + 1.
struct Station {
  int k;
  double t;
};
Station stationAt(double x) {
  const double f = std::clamp(x * kCanonSections - 0.5, 0.0, kCanonSections - 1.0);
  const int k = std::min(static_cast<int>(f), kCanonSections - 2);
  return {k, f - k};
}
double alongStations(const std::array<double, kCanonSections>& v, double x) {
  const Station s = stationAt(x);
  return v[s.k] + s.t * (v[s.k + 1] - v[s.k]);
}

// The loft's apexes (bodyMesh): the extreme points along the axis of an outline spline sampled at 16 points per
// control point; here for a spline in the canonical frame (x along the axis).
void loftTips(const ClosedBSpline& outline, glm::dvec2& tail, glm::dvec2& snout) {
  const std::vector<glm::dvec2> pts = outline.sample(16 * outline.size());
  tail = snout = pts.front();
  for (const glm::dvec2 p : pts) {
    if (p.x < tail.x) tail = p;
    if (p.x > snout.x) snout = p;
  }
}

// Vertical extent of the body at x (canonical), for the texture layout.
struct BodyProfile {
  std::array<double, kCanonSections> lo{}, hi{};
  glm::dvec2 tailTip{0.0}, snoutTip{0.0};
  explicit BodyProfile(const CanonicalModel& m) {
    for (int k = 0; k < kCanonSections; ++k) sectionExtent(m.sections[k], lo[k], hi[k]);
    outlineTips(m.outline, tailTip, snoutTip);
  }
  // With the given tips instead of the outline points' (the loft's apexes, for the exact side-view silhouette).
  BodyProfile(const CanonicalModel& m, glm::dvec2 tail, glm::dvec2 snout) : BodyProfile(m) {
    tailTip = tail;
    snoutTip = snout;
  }
  static double xk(int k) { return (k + 0.5) / kCanonSections; }
  bool at(double x, double& l, double& h) const {
    if (x < tailTip.x || x > snoutTip.x) return false;
    if (x <= xk(0)) {
      const double d = xk(0) - tailTip.x, t = d > 0 ? (x - tailTip.x) / d : 1.0;
      l = tailTip.y + t * (lo[0] - tailTip.y);
      h = tailTip.y + t * (hi[0] - tailTip.y);
    } else if (x >= xk(kCanonSections - 1)) {
      const double d = snoutTip.x - xk(kCanonSections - 1), t = d > 0 ? (snoutTip.x - x) / d : 1.0;
      l = snoutTip.y + t * (lo[kCanonSections - 1] - snoutTip.y);
      h = snoutTip.y + t * (hi[kCanonSections - 1] - snoutTip.y);
    } else {
      const double f = x * kCanonSections - 0.5;
      const int k = std::clamp(static_cast<int>(std::floor(f)), 0, kCanonSections - 2);
      const double t = f - k;
      l = lo[k] + t * (lo[k + 1] - lo[k]);
      h = hi[k] + t * (hi[k + 1] - hi[k]);
    }
    return h > l;
  }
  // The extent at x clamped to the section stations (never degenerate at the tips): rootBody's reference.
  void band(double x, double& l, double& h) const {
    l = alongStations(lo, x);
    h = alongStations(hi, x);
  }
  // The silhouette polygon: tail tip, lower points of sections 0..K_c-1, snout tip, upper points K_c-1..0 (closed).
  std::vector<glm::dvec2> polygon() const {
    std::vector<glm::dvec2> p;
    p.reserve(2 * kCanonSections + 2);
    p.push_back(tailTip);
    for (int k = 0; k < kCanonSections; ++k) p.push_back({xk(k), lo[k]});
    p.push_back(snoutTip);
    for (int k = kCanonSections - 1; k >= 0; --k) p.push_back({xk(k), hi[k]});
    return p;
  }
  // One side of the silhouette from the tail tip to the snout tip (upper: the hi points, lower: the lo points).
  std::vector<glm::dvec2> side(bool upper) const {
    std::vector<glm::dvec2> pts;
    pts.reserve(kCanonSections + 2);
    pts.push_back(tailTip);
    for (int k = 0; k < kCanonSections; ++k) pts.push_back({xk(k), upper ? hi[k] : lo[k]});
    pts.push_back(snoutTip);
    return pts;
  }
  // CanonicalFin::rootOutline of a point: where on the silhouette its nearest silhouette point lies (see blend.h).
  double tauOf(glm::dvec2 p) const {
    double best = std::numeric_limits<double>::infinity(), tau = 0.0;
    for (const bool upper : {false, true}) {
      const std::vector<glm::dvec2> pts = side(upper);
      for (std::size_t i = 0; i + 1 < pts.size(); ++i) {
        const glm::dvec2 a = pts[i], ab = pts[i + 1] - a;
        const double l2 = glm::dot(ab, ab);
        const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
        const double d = glm::length(p - (a + t * ab));
        if (d < best) {
          best = d;
          // x between the stations; along an end segment (tip to first/last station) by its length instead, over
          // the same x range, so points up a steep tail end stay apart.
          const double u = i == 0 ? tailTip.x + t * (xk(0) - tailTip.x)
                           : i + 2 == pts.size() ? xk(kCanonSections - 1) + t * (snoutTip.x - xk(kCanonSections - 1))
                                                 : a.x + t * ab.x;
          tau = upper ? u : -u;
        }
      }
    }
    return tau;
  }
  // The silhouette point at rootOutline tau (the inverse of tauOf for points on the silhouette).
  glm::dvec2 pointAt(double tau) const {
    const std::vector<glm::dvec2> pts = side(tau >= 0.0);
    const double u = std::abs(tau), x0 = xk(0), x1 = xk(kCanonSections - 1);
    if (u <= x0) {
      const double t = x0 > tailTip.x ? std::clamp((u - tailTip.x) / (x0 - tailTip.x), 0.0, 1.0) : 1.0;
      return pts[0] + t * (pts[1] - pts[0]);
    }
    if (u >= x1) {
      const double t = snoutTip.x > x1 ? std::clamp((u - x1) / (snoutTip.x - x1), 0.0, 1.0) : 0.0;
      return pts[kCanonSections] + t * (pts[kCanonSections + 1] - pts[kCanonSections]);
    }
    double l = 0.0, h = 0.0;
    band(u, l, h);
    return {u, tau >= 0.0 ? h : l};
  }
};

CanonicalSection canonSection(const BodySection& s, const Mapper& mp) {
  CanonicalSection c;
  c.offset = glm::dot(s.center - mp.tail, mp.up) / mp.len;
  c.a = s.a / mp.len;
  c.b = s.b / mp.len;
  if (s.shape.size() == kCanonSectionPoints) {
    for (int j = 0; j < kCanonSectionPoints; ++j) c.shape[j] = s.shape.control[j] / mp.len;
  } else {
    std::vector<glm::dvec2> pts = s.shape.sample(64);
    for (glm::dvec2& p : pts) p /= mp.len;
    const SplineFitResult fit = fitClosedBSpline(pts, kCanonSectionPoints, 2);
    for (int j = 0; j < kCanonSectionPoints; ++j) c.shape[j] = fit.spline.control[j];
  }
  return c;
}

CanonicalSection lerpSection(const CanonicalSection& a, const CanonicalSection& b, double t) {
  CanonicalSection c;
  c.offset = a.offset + t * (b.offset - a.offset);
  c.a = a.a + t * (b.a - a.a);
  c.b = a.b + t * (b.b - a.b);
  for (int j = 0; j < kCanonSectionPoints; ++j) c.shape[j] = a.shape[j] + t * (b.shape[j] - a.shape[j]);
  return c;
}

int finSlot(Part p) {
  for (std::size_t i = 0; i < kCanonFinKinds.size(); ++i)
    if (kCanonFinKinds[i] == p) return static_cast<int>(i);
  return -1;
}

// Fin-local <-> canonical.
struct FinFrame {
  glm::dvec2 mid, X, Y;
  glm::dvec2 toLocal(glm::dvec2 c) const { return {glm::dot(c - mid, X), glm::dot(c - mid, Y)}; }
  glm::dvec2 toCanon(glm::dvec2 l) const { return mid + l.x * X + l.y * Y; }
};

template <std::size_t N>
void boundsOf(const std::array<glm::dvec2, N>& pts, glm::dvec2& lo, glm::dvec2& hi) {
  lo = hi = pts[0];
  for (const glm::dvec2 p : pts) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
}

// Pixels of a W x H photo covering the points' bounding box, with a one-pixel margin (two on the far side for the
// rounding of a bilinear footprint), clipped to the photo. Inclusive bounds.
struct PixelWindow {
  int x0, y0, x1, y1;
};
PixelWindow pixelWindowOf(const std::vector<glm::dvec2>& pts, int W, int H) {
  glm::dvec2 lo(1e300), hi(-1e300);
  for (const glm::dvec2 p : pts) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return {std::max(0, static_cast<int>(std::floor(lo.x)) - 1), std::max(0, static_cast<int>(std::floor(lo.y)) - 1),
          std::min(W - 1, static_cast<int>(hi.x) + 2), std::min(H - 1, static_cast<int>(hi.y) + 2)};
}

// Even-odd point-in-polygon.
template <std::size_t N>
bool insidePolygon(const std::array<glm::dvec2, N>& poly, glm::dvec2 p) {
  bool in = false;
  for (std::size_t i = 0, j = N - 1; i < N; j = i++)
    if ((poly[i].y > p.y) != (poly[j].y > p.y) &&
        p.x < (poly[j].x - poly[i].x) * (p.y - poly[i].y) / (poly[j].y - poly[i].y) + poly[i].x)
      in = !in;
  return in;
}

// Distance from p to a closed polygon.
double distanceToPolygon(const std::vector<glm::dvec2>& poly, glm::dvec2 p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 a = poly[i], ab = poly[(i + 1) % poly.size()] - a;
    const double l2 = glm::dot(ab, ab);
    const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
    best = std::min(best, glm::length(p - (a + t * ab)));
  }
  return best;
}

// n points of an open polyline, equal arc length apart, its first and last point included (all the first point
// when it has no length).
void resampleOpen(const std::vector<glm::dvec2>& p, glm::dvec2* out, int n) {
  std::vector<double> cum(p.size(), 0.0);
  for (std::size_t i = 1; i < p.size(); ++i) cum[i] = cum[i - 1] + glm::length(p[i] - p[i - 1]);
  const double total = cum.back();
  std::size_t seg = 0;
  for (int k = 0; k < n; ++k) {
    const double target = total * k / (n - 1);
    while (seg + 2 < p.size() && cum[seg + 1] < target) ++seg;
    const double d = p.size() > 1 ? cum[seg + 1] - cum[seg] : 0.0;
    const double t = d > 0.0 ? std::clamp((target - cum[seg]) / d, 0.0, 1.0) : 0.0;
    out[k] = p.size() > 1 ? p[seg] + t * (p[seg + 1] - p[seg]) : p[0];
  }
}

CanonicalFin canonFin(const FinModel& f, const Mapper& mp, bool headRight, const BodyProfile& prof,
                      const std::array<glm::dvec2, kCanonOutlinePoints>& body) {
  CanonicalFin c;
  c.present = true;
  c.paired = f.paired;
  glm::dvec2 A = mp.toCanon(f.baseA), B = mp.toCanon(f.baseB);
  const std::vector<glm::dvec2> dense = f.outline.sample(std::max(64, 16 * f.outline.size()));
  const std::size_t n = dense.size();
  std::vector<glm::dvec2> cd(n);
  glm::dvec2 centroid(0.0);
  for (std::size_t i = 0; i < n; ++i) {
    cd[i] = mp.toCanon(dense[i]);
    centroid += cd[i];
  }
  centroid /= static_cast<double>(n);
  FinFrame fr;
  fr.mid = 0.5 * (A + B);
  glm::dvec2 d = B - A;
  if (glm::length(d) < 1e-12) d = {1.0, 0.0};
  d = glm::normalize(d);
  if (cross2(d, centroid - fr.mid) < 0.0) {
    std::swap(A, B);
    d = -d;
  }
  fr.X = d;
  fr.Y = {-d.y, d.x};
  c.flank = insidePolygon(body, centroid);
  // The two arcs between the samples nearest the base ends; the root is the one along the body (see blend.h).
  std::size_t ia = 0, ib = 0;
  for (std::size_t i = 1; i < n; ++i) {
    if (glm::length(cd[i] - A) < glm::length(cd[ia] - A)) ia = i;
    if (glm::length(cd[i] - B) < glm::length(cd[ib] - B)) ib = i;
  }
  if (ib == ia) ib = (ia + 1) % n;
  auto arc = [&](std::size_t from, std::size_t to, bool forwards) {
    std::vector<glm::dvec2> out;
    for (std::size_t i = from;; i = forwards ? (i + 1) % n : (i + n - 1) % n) {
      out.push_back(cd[i]);
      if (i == to) break;
    }
    return out;
  };
  const std::vector<glm::dvec2> silhouette = prof.polygon();
  auto score = [&](const std::vector<glm::dvec2>& a) {
    double sum = 0.0;
    for (const glm::dvec2 q : a) sum += c.flank ? -q.x : distanceToPolygon(silhouette, q);
    return sum / static_cast<double>(a.size());
  };
  std::vector<glm::dvec2> root = arc(ia, ib, true), edge = arc(ib, ia, true);
  if (std::vector<glm::dvec2> back = arc(ia, ib, false); score(back) < score(root)) {
    root = std::move(back);
    edge = arc(ib, ia, false);
  }
  for (glm::dvec2& q : root) q = fr.toLocal(q);
  for (glm::dvec2& q : edge) q = fr.toLocal(q);
  resampleOpen(root, c.outline.data(), kCanonFinRootPoints);
  std::array<glm::dvec2, kCanonFinEdgePoints + 2> e{};
  resampleOpen(edge, e.data(), kCanonFinEdgePoints + 2);
  std::copy(e.begin() + 1, e.end() - 1, c.outline.begin() + kCanonFinRootPoints);
  c.baseHalf = 0.5 * glm::length(B - A);
  c.attach = fr.mid;
  c.baseDir = d;
  c.depth = f.depth / mp.len;
  c.settings.along = f.settings.along / mp.len;
  c.settings.up = f.settings.up / mp.len;
  c.settings.openingDegrees = f.settings.openingDegrees;
  c.settings.tiltDegrees = headRight ? f.settings.tiltDegrees : -f.settings.tiltDegrees;
  if (!f.texture.empty()) {
    glm::dvec2 lo, hi;
    boundsOf(c.outline, lo, hi);
    c.texture = Image(kCanonFinTex, kCanonFinTex, 4);
    for (int j = 0; j < kCanonFinTex; ++j)
      for (int i = 0; i < kCanonFinTex; ++i) {
        const glm::dvec2 l(lo.x + (i + 0.5) / kCanonFinTex * (hi.x - lo.x),
                           hi.y - (j + 0.5) / kCanonFinTex * (hi.y - lo.y));
        const glm::dvec2 p = mp.toPhoto(fr.toCanon(l));
        double v[4];
        sampleRGBA(f.texture, p.x, p.y, v);
        putRGBA(c.texture, i, j, v);
      }
  }
  // The root in body coordinates.
  for (int r = 0; r < kCanonFinRootPoints; ++r) {
    const glm::dvec2 q = fr.toCanon(c.outline[r]);
    c.rootOutline[r] = prof.tauOf(q);
    double l = 0.0, h = 0.0;
    prof.band(q.x, l, h);
    c.rootBody[r] = {q.x, h > l ? (q.y - l) / (h - l) : 0.5};
  }
  return c;
}

bool finite2(glm::dvec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); }

}  // namespace

CanonicalModel toCanonical(const FishModel& model) {
  checkModel(model);
  CanonicalModel c;
  const Mapper mp(model.axis);
  c.frame = {model.photoWidth, model.photoHeight, model.axis.tail, mp.len, model.axis.headRight,
             model.axis.tiltDegrees};
  c.depthRatio = model.params.depthRatio;
  c.depthScale = model.params.depthScale;

  // Outline: dense samples, counter-clockwise in the canonical frame, from the snout-most point.
  std::vector<glm::dvec2> dense = model.bodyOutline.sample(std::max(256, 32 * model.bodyOutline.size()));
  for (glm::dvec2& p : dense) p = mp.toCanon(p);
  if (polygonArea(dense) < 0.0) std::reverse(dense.begin(), dense.end());
  std::size_t tip = 0, tailTip = 0;
  for (std::size_t i = 1; i < dense.size(); ++i) {
    if (dense[i].x > dense[tip].x) tip = i;
    if (dense[i].x < dense[tailTip].x) tailTip = i;
  }

  // Sections: linear interpolation along s between the model's sections; beyond the first/last one, towards a
  // section of size zero at the outline's tip (so a model with fewer sections keeps its ends' shape).
  std::vector<CanonicalSection> src;
  src.reserve(model.sections.size());
  for (const BodySection& s : model.sections) src.push_back(canonSection(s, mp));
  const std::size_t K = src.size();
  // Size ~ sqrt(distance to the tip), the profile of a rounded (elliptical) end.
  auto shrinkTo = [](const CanonicalSection& s, glm::dvec2 tipPoint, double t) {
    CanonicalSection z;
    z.offset = tipPoint.y;
    return lerpSection(s, z, 1.0 - std::sqrt(1.0 - t));
  };
  for (int k = 0; k < kCanonSections; ++k) {
    const double x = (k + 0.5) / kCanonSections;
    const double s0 = model.sections.front().s, s1 = model.sections.back().s;
    if (x == s0) {
      c.sections[k] = src.front();
    } else if (x == s1) {
      c.sections[k] = src.back();
    } else if (x < s0) {
      const double d = s0 - dense[tailTip].x;
      c.sections[k] = d > 0.0 ? shrinkTo(src.front(), dense[tailTip], std::clamp((s0 - x) / d, 0.0, 1.0)) : src.front();
    } else if (x > s1) {
      const double d = dense[tip].x - s1;
      c.sections[k] = d > 0.0 ? shrinkTo(src.back(), dense[tip], std::clamp((x - s1) / d, 0.0, 1.0)) : src.back();
    } else {
      std::size_t i = 0;
      while (i + 2 < K && model.sections[i + 1].s <= x) ++i;
      const double s0 = model.sections[i].s, s1 = model.sections[i + 1].s;
      const double t = (x - s0) / (s1 - s0);
      c.sections[k] = t == 0.0 ? src[i] : lerpSection(src[i], src[i + 1], t);
    }
  }

  resampleClosed(dense, tip, c.outline);
  c.fitMeanError = model.fitMeanError / mp.len;
  c.fitMaxError = model.fitMaxError / mp.len;

  if (!model.bodyTexture.empty()) {
    const BodyProfile prof(c);
    c.bodyTexture = Image(kCanonBodyTexW, kCanonBodyTexH, 4);
    for (int i = 0; i < kCanonBodyTexW; ++i) {
      const double x = (i + 0.5) / kCanonBodyTexW;
      double lo = 0, hi = 0;
      if (!prof.at(x, lo, hi)) continue;
      for (int j = 0; j < kCanonBodyTexH; ++j) {
        const double h = 1.0 - (j + 0.5) / kCanonBodyTexH;
        const glm::dvec2 p = mp.toPhoto({x, lo + h * (hi - lo)});
        double v[4];
        sampleRGBA(model.bodyTexture, p.x, p.y, v);
        putRGBA(c.bodyTexture, i, j, v);
      }
    }
  }

  // Fins, with their roots in body coordinates over the model's own side-view silhouette (the loft's apexes as
  // bodyMesh puts them).
  ClosedBSpline canonOutline = model.bodyOutline;
  for (glm::dvec2& q : canonOutline.control) q = mp.toCanon(q);  // the spline is affine-invariant
  glm::dvec2 tailApex, snoutApex;
  loftTips(canonOutline, tailApex, snoutApex);
  const BodyProfile prof(c, tailApex, snoutApex);
  for (const FinModel& f : model.fins) {
    const int slot = finSlot(f.kind);
    if (slot < 0) dataError("toCanonical: a fin of kind " + std::string(partName(f.kind)));
    if (c.fins[slot].present) dataError("toCanonical: two " + std::string(partName(f.kind)) + " fins");
    c.fins[slot] = canonFin(f, mp, model.axis.headRight, prof, c.outline);
  }
  return c;
}

FishModel fromCanonical(const CanonicalModel& cm, const FromCanonicalOptions& options) {
  const CanonicalFrame& fr = options.frame.photoWidth > 0 ? options.frame : cm.frame;
  if (fr.photoWidth <= 0 || fr.photoHeight <= 0 || !(fr.length > 0.0) || !std::isfinite(fr.length) ||
      !finite2(fr.tail) || !std::isfinite(fr.tiltDegrees))
    dataError("fromCanonical: bad frame (photo " + std::to_string(fr.photoWidth) + " x " +
              std::to_string(fr.photoHeight) + ", length " + std::to_string(fr.length) + ")");
  FishModel m;
  m.photoWidth = fr.photoWidth;
  m.photoHeight = fr.photoHeight;
  m.params.sections = kCanonSections;
  m.params.sectionPoints = kCanonSectionPoints;
  m.params.sectionSamples = options.sectionSamples;
  m.params.bodySplinePoints = kCanonOutlinePoints;
  m.params.finSplinePoints = kCanonFinPoints;
  m.params.depthRatio = cm.depthRatio;
  m.params.depthScale = cm.depthScale;
  m.params.headRight = fr.headRight;
  m.params.tiltDegrees = fr.tiltDegrees;
  if (!(options.heightScale > 0.0) || !std::isfinite(options.heightScale))
    dataError("fromCanonical: the height scale must be > 0");
  m.axis = frameAxis(fr);
  const Mapper mp(m.axis, options.heightScale);
  const double L = mp.len, hs = options.heightScale;

  for (int k = 0; k < kCanonSections; ++k) {
    const CanonicalSection& s = cm.sections[k];
    BodySection b;
    b.s = (k + 0.5) / kCanonSections;
    b.center = mp.toPhoto({b.s, s.offset});
    b.a = s.a * L * hs;
    b.b = s.b * L;
    b.shape.control.resize(kCanonSectionPoints);
    for (int j = 0; j < kCanonSectionPoints; ++j) b.shape.control[j] = {s.shape[j].x * L * hs, s.shape[j].y * L};
    m.sections.push_back(std::move(b));
  }
  std::vector<glm::dvec2> q(cm.outline.size());
  for (std::size_t i = 0; i < q.size(); ++i) q[i] = mp.toPhoto(cm.outline[i]);
  m.bodyOutline = interpolatingSpline(q);
  m.fitMeanError = cm.fitMeanError * L;
  m.fitMaxError = cm.fitMaxError * L;

  const int W = fr.photoWidth, H = fr.photoHeight;
  if (!cm.bodyTexture.empty()) {
    const BodyProfile prof(cm);
    m.bodyTexture = Image(W, H, 4);
    const PixelWindow win = pixelWindowOf(q, W, H);
    for (int y = win.y0; y <= win.y1; ++y)
      for (int x = win.x0; x <= win.x1; ++x) {
        const glm::dvec2 c = mp.toCanon({static_cast<double>(x), static_cast<double>(y)});
        double l = 0, h = 0;
        if (!prof.at(c.x, l, h)) continue;
        const double t = (c.y - l) / (h - l);
        if (t < -0.05 || t > 1.05) continue;  // a pixel outside the body's extent at this x (half a texel slack)
        double v[4];
        sampleRGBA(cm.bodyTexture, c.x * kCanonBodyTexW - 0.5, std::clamp((1.0 - t) * kCanonBodyTexH - 0.5, 0.0,
                                                                           kCanonBodyTexH - 1.0), v);
        putRGBA(m.bodyTexture, x, y, v);
      }
    fillTransparentColors(m.bodyTexture);  // as buildModel leaves it and a model file stores it
  }

  for (std::size_t slot = 0; slot < kCanonFinKinds.size(); ++slot) {
    const CanonicalFin& cf = cm.fins[slot];
    if (!cf.present) continue;
    FinModel f;
    f.kind = kCanonFinKinds[slot];
    f.paired = cf.paired;
    FinFrame ff;
    ff.mid = cf.attach;
    ff.X = glm::length(cf.baseDir) > 1e-12 ? glm::normalize(cf.baseDir) : glm::dvec2(1.0, 0.0);
    ff.Y = {-ff.X.y, ff.X.x};
    std::vector<glm::dvec2> fq(cf.outline.size());
    for (std::size_t i = 0; i < fq.size(); ++i) fq[i] = mp.toPhoto(ff.toCanon(cf.outline[i]));
    f.outline = interpolatingSpline(fq);
    f.baseA = mp.toPhoto(ff.toCanon({-cf.baseHalf, 0.0}));
    f.baseB = mp.toPhoto(ff.toCanon({cf.baseHalf, 0.0}));
    f.depth = cf.depth * L;
    f.settings.along = cf.settings.along * L;
    f.settings.up = cf.settings.up * L;
    f.settings.openingDegrees = cf.settings.openingDegrees;
    f.settings.tiltDegrees = fr.headRight ? cf.settings.tiltDegrees : -cf.settings.tiltDegrees;
    if (!cf.texture.empty()) {
      glm::dvec2 llo, lhi;
      boundsOf(cf.outline, llo, lhi);
      f.texture = Image(W, H, 4);
      const PixelWindow win = pixelWindowOf(fq, W, H);
      const glm::dvec2 ext = lhi - llo;
      if (ext.x > 0 && ext.y > 0)
        for (int y = win.y0; y <= win.y1; ++y)
          for (int x = win.x0; x <= win.x1; ++x) {
            const glm::dvec2 l = ff.toLocal(mp.toCanon({static_cast<double>(x), static_cast<double>(y)}));
            const double u = (l.x - llo.x) / ext.x * kCanonFinTex - 0.5, v = (lhi.y - l.y) / ext.y * kCanonFinTex - 0.5;
            if (u < -1.0 || v < -1.0 || u > kCanonFinTex || v > kCanonFinTex) continue;
            double px[4];
            sampleRGBA(cf.texture, std::clamp(u, 0.0, kCanonFinTex - 1.0), std::clamp(v, 0.0, kCanonFinTex - 1.0), px);
            putRGBA(f.texture, x, y, px);
          }
      fillTransparentColors(f.texture);
    }
    m.fins.push_back(std::move(f));
  }
  checkModel(m);
  return m;
}

// ---- blend ------------------------------------------------------------------------------------------------------

namespace {

// Depth v of the canonical body's surface at p (body lengths, before depthScale), with sectionDepthAt's inset:
// linear between the two nearest section stations (clamped at the ends), as fish::surfaceDepth does for a model.
double canonSurfaceDepth(const CanonicalModel& m, glm::dvec2 p, double inset) {
  const Station st = stationAt(p.x);
  ClosedBSpline sp;
  auto at = [&](int k) {
    sp.control.assign(m.sections[k].shape.begin(), m.sections[k].shape.end());
    return sectionDepthAt(sp, p.y - m.sections[k].offset, inset);
  };
  return (1.0 - st.t) * at(st.k) + st.t * at(st.k + 1);
}

// The body's slice at depth z0 > 0 seen from the side: per section station, the u range (+ offset) of its ring
// polygon (the loft's kCanonSectionSamples samples) where v >= z0; linear between stations, clamped at the ends.
// A section not that deep contributes the u of its deepest sample. At z0 = 0 it would be BodyProfile's extent.
struct SliceProfile {
  std::array<double, kCanonSections> lo{}, hi{};
  SliceProfile(const CanonicalModel& m, double z0) {
    ClosedBSpline sp;
    std::vector<glm::dvec2> pts;
    for (int k = 0; k < kCanonSections; ++k) {
      sp.control.assign(m.sections[k].shape.begin(), m.sections[k].shape.end());
      sp.sampleInto(kCanonSectionSamples, pts);
      double l = std::numeric_limits<double>::infinity(), h = -l;
      glm::dvec2 deepest = pts[0];
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const glm::dvec2 a = pts[i], b = pts[(i + 1) % pts.size()];
        if (a.y > deepest.y) deepest = a;
        if (a.y >= z0) {
          l = std::min(l, a.x);
          h = std::max(h, a.x);
        }
        if ((a.y >= z0) != (b.y >= z0)) {
          const double u = a.x + (z0 - a.y) / (b.y - a.y) * (b.x - a.x);
          l = std::min(l, u);
          h = std::max(h, u);
        }
      }
      if (l > h) l = h = deepest.x;
      lo[k] = l + m.sections[k].offset;
      hi[k] = h + m.sections[k].offset;
    }
  }
  double at(double x, bool upper) const { return alongStations(upper ? hi : lo, x); }
};

// Mean value coordinates of p with respect to a closed polygon (Floater 2003; for any simple polygon, inside and
// near it, Hormann & Floater 2006): weights summing to 1 that reproduce p from the vertices. False where they are
// undefined (a sum of weights ~0, far outside a concave polygon).
template <std::size_t N>
bool meanValueCoordinates(const std::array<glm::dvec2, N>& poly, glm::dvec2 p, std::array<double, N>& lambda) {
  std::array<glm::dvec2, N> sv{};
  std::array<double, N> r{}, t{};
  for (std::size_t j = 0; j < N; ++j) {
    sv[j] = poly[j] - p;
    r[j] = glm::length(sv[j]);
    if (r[j] < 1e-12) {  // on a vertex
      lambda.fill(0.0);
      lambda[j] = 1.0;
      return true;
    }
  }
  for (std::size_t j = 0; j < N; ++j) {
    const std::size_t k = (j + 1) % N;
    const double A = cross2(sv[j], sv[k]), D = glm::dot(sv[j], sv[k]);
    if (std::abs(A) < 1e-14 * r[j] * r[k] && D < 0.0) {  // on edge j
      lambda.fill(0.0);
      lambda[j] = r[k] / (r[j] + r[k]);
      lambda[k] = r[j] / (r[j] + r[k]);
      return true;
    }
    // tan(alpha_j / 2), signed, in its well-conditioned form.
    t[j] = D > 0.0 ? A / (r[j] * r[k] + D) : (r[j] * r[k] - D) / A;
  }
  double sum = 0.0;
  for (std::size_t j = 0; j < N; ++j) {
    lambda[j] = (t[(j + N - 1) % N] + t[j]) / r[j];
    sum += lambda[j];
  }
  if (!(std::abs(sum) > 1e-12) || !std::isfinite(sum)) return false;
  for (double& l : lambda) l /= sum;
  return true;
}

// The texture of a blended fin whose outline is `outline` (fin-local): each texel's point, in mean value
// coordinates of that outline, taken to the same coordinates of each contributing fin's outline (the outlines
// correspond point for point) and sampled from its texture; weighted by `w` (those without a texture left out,
// the rest renormalised). So the texture follows the outline however the blend and its re-attachment moved it.
// Empty when no contributor has a texture.
Image finTextureThroughOutlines(const std::array<glm::dvec2, kCanonFinPoints>& outline,
                                const std::vector<const CanonicalFin*>& fins, const std::vector<double>& w) {
  struct Source {
    const CanonicalFin* fin;
    double w;
    glm::dvec2 lo, ext;
  };
  std::vector<Source> src;
  double total = 0.0;
  for (std::size_t i = 0; i < fins.size(); ++i) {
    if (fins[i]->texture.empty() || !(w[i] > 0.0)) continue;
    glm::dvec2 lo, hi;
    boundsOf(fins[i]->outline, lo, hi);
    if (!(hi.x > lo.x) || !(hi.y > lo.y)) continue;
    src.push_back({fins[i], w[i], lo, hi - lo});
    total += w[i];
  }
  if (src.empty()) return {};
  glm::dvec2 lo, hi;
  boundsOf(outline, lo, hi);
  // The map from the fin's local frame to each contributor's is smooth: evaluate it on a (kGrid + 1)^2 grid of
  // texel positions and interpolate bilinearly in between (16x fewer mean value coordinates than per texel).
  constexpr int kGrid = 16;
  constexpr double kStep = (kCanonFinTex - 1.0) / kGrid;  // texels per grid cell
  auto texelPoint = [&](double i, double j) {
    return glm::dvec2(lo.x + (i + 0.5) / kCanonFinTex * (hi.x - lo.x), hi.y - (j + 0.5) / kCanonFinTex * (hi.y - lo.y));
  };
  const std::size_t nodes = (kGrid + 1) * (kGrid + 1);
  std::vector<glm::dvec2> mapped(nodes * src.size());
  std::vector<char> valid(nodes, 0);
  std::array<double, kCanonFinPoints> lambda{};
  for (int gj = 0; gj <= kGrid; ++gj)
    for (int gi = 0; gi <= kGrid; ++gi) {
      const std::size_t node = static_cast<std::size_t>(gj) * (kGrid + 1) + gi;
      if (!meanValueCoordinates(outline, texelPoint(gi * kStep, gj * kStep), lambda)) continue;
      valid[node] = 1;
      for (std::size_t s = 0; s < src.size(); ++s) {
        glm::dvec2 q(0.0);
        for (int k = 0; k < kCanonFinPoints; ++k) q += lambda[k] * src[s].fin->outline[k];
        mapped[node * src.size() + s] = q;
      }
    }
  Image tex(kCanonFinTex, kCanonFinTex, 4);
  for (int j = 0; j < kCanonFinTex; ++j)
    for (int i = 0; i < kCanonFinTex; ++i) {
      const double fi = i / kStep, fj = j / kStep;
      const int ci = std::min(static_cast<int>(fi), kGrid - 1), cj = std::min(static_cast<int>(fj), kGrid - 1);
      const double ti = fi - ci, tj = fj - cj;
      const std::size_t n00 = static_cast<std::size_t>(cj) * (kGrid + 1) + ci, n10 = n00 + 1,
                        n01 = n00 + kGrid + 1, n11 = n01 + 1;
      double acc[4] = {0.0, 0.0, 0.0, 0.0};
      if (valid[n00] && valid[n10] && valid[n01] && valid[n11])
        for (std::size_t s = 0; s < src.size(); ++s) {
          auto at = [&](std::size_t node) { return mapped[node * src.size() + s]; };
          const glm::dvec2 q = (1.0 - tj) * ((1.0 - ti) * at(n00) + ti * at(n10)) + tj * ((1.0 - ti) * at(n01) + ti * at(n11));
          double v[4];
          sampleRGBA(src[s].fin->texture, (q.x - src[s].lo.x) / src[s].ext.x * kCanonFinTex - 0.5,
                     (src[s].lo.y + src[s].ext.y - q.y) / src[s].ext.y * kCanonFinTex - 0.5, v);
          for (int c = 0; c < 4; ++c) acc[c] += src[s].w / total * v[c];
        }
      putRGBA(tex, i, j, acc);
    }
  return tex;
}

// The warp's displacement at fraction u in [0, 1] along the root (linear between the root samples).
glm::dvec2 rootDisplacement(const std::array<glm::dvec2, kCanonFinRootPoints>& d, double u) {
  const double f = std::clamp(u, 0.0, 1.0) * (kCanonFinRootPoints - 1);
  const int r = std::min(static_cast<int>(f), kCanonFinRootPoints - 2);
  return d[r] + (f - r) * (d[r + 1] - d[r]);
}

// Rebuilds a blended fin's root on the blended body `body` (profile `prof`), see blend.h.
void reattachFin(CanonicalFin& f, const CanonicalModel& body, const BodyProfile& prof) {
  constexpr int R = kCanonFinRootPoints;
  // The rebuilt root as a polyline (canonical frame): for a root along the outline the outline itself between its
  // ends (the root samples plus the outline's vertices between them), so that it follows the outline exactly
  // whatever the samples' spacing; across the flank the samples.
  std::vector<glm::dvec2> path;
  if (!f.flank) {
    std::vector<double> taus;
    for (int r = 0; r < R; ++r) {
      const double t = f.rootOutline[r];
      if (r > 0) {
        // The outline's vertices strictly between the previous sample and this one, in order: tau runs along the
        // outline from the snout over the belly (-), through the tail tip (0), over the back (+) to the snout.
        const double prev = taus.back(), lo = std::min(prev, t), hi = std::max(prev, t);
        std::vector<double> between;
        if (lo < 0.0 && hi > 0.0) between.push_back(0.0);
        for (int k = 0; k < kCanonSections; ++k)
          for (const double v : {-BodyProfile::xk(k), BodyProfile::xk(k)})
            if (v > lo && v < hi) between.push_back(v);
        std::sort(between.begin(), between.end());
        if (t < prev) std::reverse(between.begin(), between.end());
        taus.insert(taus.end(), between.begin(), between.end());
      }
      taus.push_back(t);
    }
    for (const double t : taus) path.push_back(prof.pointAt(t));
    if (f.paired) {
      // As attachFins: the surface depth at the base midpoint, inset from the outline; then the root goes where the
      // surface is that deep (the slice's outline), not in front of the body at the silhouette.
      const double z0 = canonSurfaceDepth(body, 0.5 * (path.front() + path.back()), kPairedFinInset);
      f.depth = z0;
      if (z0 > 0.0) {
        const SliceProfile slice(body, z0);
        for (std::size_t i = 0; i < path.size(); ++i) path[i].y = slice.at(path[i].x, taus[i] >= 0.0);
      }
    }
  } else {
    for (int r = 0; r < R; ++r) {
      double l = 0.0, h = 0.0;
      prof.band(f.rootBody[r].x, l, h);
      path.push_back({f.rootBody[r].x, l + f.rootBody[r].y * (h - l)});
    }
    if (f.paired) {
      double mn = std::numeric_limits<double>::infinity(), mx = -mn;
      for (const glm::dvec2 t : path) {
        const double v = canonSurfaceDepth(body, t, kPairedFinInset);
        mn = std::min(mn, v);
        mx = std::max(mx, v);
      }
      f.depth = 0.5 * (mn + mx);
    }
  }
  const glm::dvec2 d = path.back() - path.front();
  const double len = glm::length(d);
  if (!(len > 1e-9) || !(f.baseHalf > 1e-12) || !std::isfinite(len)) return;  // no base line to rebuild on
  const FinFrame nf{0.5 * (path.front() + path.back()), d / len, glm::dvec2(-d.y, d.x) / len};
  const double bh = f.baseHalf;
  // The blended outline in the new fin-local frame (the base line's midpoint and direction now those of the rebuilt
  // root); the root points go to the rebuilt root, evenly spaced along it (the samples bunch up where a source root
  // curled away from its body).
  std::array<glm::dvec2, kCanonFinPoints> out = f.outline;
  for (glm::dvec2& q : path) q = nf.toLocal(q);
  std::array<glm::dvec2, R> newRoot{};
  resampleOpen(path, newRoot.data(), R);
  std::array<glm::dvec2, R> disp{};
  for (int r = 0; r < R; ++r) {
    disp[r] = newRoot[r] - out[r];
    out[r] = newRoot[r];
  }
  // The free edge moves with the root at its place along the (old) base, so the fin keeps its height above its
  // root; what overhangs the base's ends (a caudal fin's lobes) moves with that end, keeping its size.
  for (int j = R; j < kCanonFinPoints; ++j)
    out[j] += rootDisplacement(disp, (std::clamp(out[j].x, -bh, bh) + bh) / (2.0 * bh));
  f.outline = out;
  f.attach = nf.mid;
  f.baseDir = nf.X;
  f.baseHalf = 0.5 * len;
}

// acc += w * x for the length-like quantities of a section/fin.
void addSection(CanonicalSection& acc, const CanonicalSection& s, double w) {
  acc.offset += w * s.offset;
  acc.a += w * s.a;
  acc.b += w * s.b;
  for (int j = 0; j < kCanonSectionPoints; ++j) acc.shape[j] += w * s.shape[j];
}

// Weighted average of same-size RGBA images (weights summing to 1); images that are empty are skipped and the rest
// renormalised. Empty when all are empty.
Image blendImages(const std::vector<const Image*>& imgs, const std::vector<double>& w) {
  double total = 0.0;
  const Image* first = nullptr;
  for (std::size_t i = 0; i < imgs.size(); ++i)
    if (!imgs[i]->empty() && w[i] > 0.0) {
      total += w[i];
      if (!first) first = imgs[i];
    }
  if (!first) return {};
  Image out(first->width, first->height, first->channels);
  std::vector<double> acc(out.pixels.size(), 0.0);
  for (std::size_t i = 0; i < imgs.size(); ++i) {
    if (imgs[i]->empty() || !(w[i] > 0.0) || imgs[i]->pixels.size() != acc.size()) continue;
    const double ww = w[i] / total;
    const std::vector<std::uint8_t>& p = imgs[i]->pixels;
    for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += ww * p[k];
  }
  for (std::size_t k = 0; k < acc.size(); ++k)
    out.pixels[k] = static_cast<std::uint8_t>(std::clamp(std::lround(acc[k]), 0L, 255L));
  return out;
}

}  // namespace

CanonicalModel blend(const std::vector<const CanonicalModel*>& models, const std::vector<double>& weights,
                     bool normalise) {
  if (models.empty()) throw Error(ExitCode::Usage, "blend: no models");
  if (models.size() != weights.size())
    throw Error(ExitCode::Usage, "blend: " + std::to_string(models.size()) + " models but " +
                                     std::to_string(weights.size()) + " weights");
  double sum = 0.0;
  for (std::size_t i = 0; i < weights.size(); ++i) {
    if (!models[i]) throw Error(ExitCode::Usage, "blend: null model");
    if (!std::isfinite(weights[i]) || weights[i] < 0.0)
      dataError("blend: weight " + std::to_string(i) + " is " + std::to_string(weights[i]) +
                " (weights must be finite and >= 0)");
    sum += weights[i];
  }
  if (!(sum > 0.0)) dataError("blend: the weights sum to 0");
  const std::size_t n = models.size();
  // Every canonical quantity is in body lengths, so the blend itself is always the affine one; a raw (unnormalised)
  // sum scales the whole fish, which is the frame's length.
  std::vector<double> wn(n);
  for (std::size_t i = 0; i < n; ++i) wn[i] = weights[i] / sum;
  const std::vector<double>& wl = wn;

  CanonicalModel out;
  std::size_t heaviest = 0;
  for (std::size_t i = 1; i < n; ++i)
    if (weights[i] > weights[heaviest]) heaviest = i;
  out.frame = models[heaviest]->frame;
  if (!normalise) out.frame.length *= sum;
  out.depthRatio = 0.0;
  out.depthScale = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const CanonicalModel& m = *models[i];
    out.depthRatio += wn[i] * m.depthRatio;
    out.depthScale += wn[i] * m.depthScale;
    for (int k = 0; k < kCanonSections; ++k) addSection(out.sections[k], m.sections[k], wl[i]);
    for (int j = 0; j < kCanonOutlinePoints; ++j) out.outline[j] += wl[i] * m.outline[j];
    out.fitMeanError += wl[i] * m.fitMeanError;
    out.fitMaxError += wl[i] * m.fitMaxError;
  }
  {
    std::vector<const Image*> imgs(n);
    for (std::size_t i = 0; i < n; ++i) imgs[i] = &models[i]->bodyTexture;
    out.bodyTexture = blendImages(imgs, wn);
  }
  // A body that is a blend of two or more models gets its fins re-attached (one model's fins are already on it).
  const bool reattach = std::count_if(wn.begin(), wn.end(), [](double w) { return w > 0.0; }) > 1;
  glm::dvec2 tailApex, snoutApex;
  loftTips(interpolatingSpline(std::vector<glm::dvec2>(out.outline.begin(), out.outline.end())), tailApex, snoutApex);
  const BodyProfile prof(out, tailApex, snoutApex);

  // Fins: the missing-fin rule (see blend.h).
  for (std::size_t slot = 0; slot < kCanonFinKinds.size(); ++slot) {
    double has = 0.0, pairedW = 0.0, flankW = 0.0;
    for (std::size_t i = 0; i < n; ++i)
      if (models[i]->fins[slot].present) {
        has += wn[i];
        if (models[i]->fins[slot].paired) pairedW += wn[i];
        if (models[i]->fins[slot].flank) flankW += wn[i];
      }
    if (!(has >= 0.5)) continue;
    CanonicalFin& f = out.fins[slot];
    f.present = true;
    f.paired = pairedW >= 0.5 * has;
    f.flank = flankW >= 0.5 * has;
    f.baseDir = {0.0, 0.0};
    std::vector<const Image*> imgs;
    std::vector<double> iw;
    std::vector<const CanonicalFin*> owners;
    int contributors = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const CanonicalFin& g = models[i]->fins[slot];
      if (!g.present) continue;
      const double a = wn[i] / has;        // renormalised among the models with this fin
      const double wlen = a;
      if (a > 0.0) ++contributors;
      for (int j = 0; j < kCanonFinPoints; ++j) f.outline[j] += wlen * g.outline[j];
      f.baseHalf += wlen * g.baseHalf;
      f.attach += wlen * g.attach;
      f.baseDir += a * g.baseDir;
      f.depth += wlen * g.depth;
      f.settings.along += wlen * g.settings.along;
      f.settings.up += wlen * g.settings.up;
      f.settings.openingDegrees += a * g.settings.openingDegrees;
      f.settings.tiltDegrees += a * g.settings.tiltDegrees;
      for (int r = 0; r < kCanonFinRootPoints; ++r) {
        f.rootOutline[r] += a * g.rootOutline[r];
        f.rootBody[r] += a * g.rootBody[r];
      }
      imgs.push_back(&g.texture);
      iw.push_back(a);
      owners.push_back(&g);
    }
    const double len = glm::length(f.baseDir);
    // Exactly one contributor keeps its (unit) direction bit for bit; otherwise re-normalise.
    if (len > 0.0 && contributors > 1) f.baseDir /= len;
    if (!(len > 0.0)) f.baseDir = {1.0, 0.0};
    if (reattach) {
      reattachFin(f, out, prof);
      f.texture = finTextureThroughOutlines(f.outline, owners, iw);
    } else {
      f.texture = blendImages(imgs, iw);  // one model's fin: its texture, bit for bit
    }
  }
  return out;
}

// ---- body-only fitting path -------------------------------------------------------------------------------------

BodyBlendBasis makeBodyBlendBasis(const std::vector<const CanonicalModel*>& models) {
  if (models.empty()) throw Error(ExitCode::Usage, "blend basis: no models");
  BodyBlendBasis b;
  b.models = static_cast<int>(models.size());
  b.data.assign(static_cast<std::size_t>(b.models) * BodyBlendBasis::stride, 0.0);
  ClosedBSpline sp;
  for (int i = 0; i < b.models; ++i) {
    const CanonicalModel& m = *models[i];
    double* d = b.data.data() + static_cast<std::size_t>(i) * BodyBlendBasis::stride;
    for (int k = 0; k < kCanonSections; ++k) {
      sp.control.assign(m.sections[k].shape.begin(), m.sections[k].shape.end());
      for (int j = 0; j < kCanonSectionSamples; ++j)
        d[k * kCanonSectionSamples + j] =
            m.sections[k].offset + sp.eval(static_cast<double>(j) / kCanonSectionSamples).x;
    }
    glm::dvec2 tail, snout;
    outlineTips(m.outline, tail, snout);
    d[BodyBlendBasis::kRingValues + 0] = tail.x;
    d[BodyBlendBasis::kRingValues + 1] = tail.y;
    d[BodyBlendBasis::kRingValues + 2] = snout.x;
    d[BodyBlendBasis::kRingValues + 3] = snout.y;
  }
  return b;
}

void blendBodyOutline(const BodyBlendBasis& basis, std::span<const double> w, bool normalise,
                      std::vector<glm::dvec2>& out) {
  if (static_cast<int>(w.size()) != basis.models)
    throw Error(ExitCode::Usage, "blend outline: " + std::to_string(w.size()) + " weights for " +
                                     std::to_string(basis.models) + " models");
  double sum = 0.0;
  for (const double x : w) sum += x;
  if (normalise && (sum == 0.0 || !std::isfinite(sum))) {
    out.clear();
    return;
  }
  constexpr int S = BodyBlendBasis::stride;
  double acc[S];
  std::fill(acc, acc + S, 0.0);
  for (int i = 0; i < basis.models; ++i) {
    const double wi = normalise ? w[i] / sum : w[i];
    if (wi == 0.0) continue;
    const double* d = basis.data.data() + static_cast<std::size_t>(i) * S;
    for (int k = 0; k < S; ++k) acc[k] += wi * d[k];
  }
  const double xs = normalise ? 1.0 : sum;
  constexpr int K = kCanonSections, R = kCanonSectionSamples;
  out.resize(2 * K + 2);
  out[0] = {acc[BodyBlendBasis::kRingValues], acc[BodyBlendBasis::kRingValues + 1]};
  out[K + 1] = {acc[BodyBlendBasis::kRingValues + 2], acc[BodyBlendBasis::kRingValues + 3]};
  for (int k = 0; k < K; ++k) {
    double lo = acc[k * R], hi = lo;
    for (int j = 1; j < R; ++j) {
      lo = std::min(lo, acc[k * R + j]);
      hi = std::max(hi, acc[k * R + j]);
    }
    const double x = xs * (k + 0.5) / K;
    out[1 + k] = {x, lo};
    out[2 * K + 1 - k] = {x, hi};
  }
}

void outlineTriangles(const std::vector<glm::dvec2>& o, std::vector<glm::dvec2>& out) {
  out.clear();
  if (o.size() < 6 || o.size() % 2) return;
  const int K = static_cast<int>(o.size() / 2) - 1;
  auto lower = [&](int k) { return o[1 + k]; };
  auto upper = [&](int k) { return o[2 * K + 1 - k]; };
  out.reserve(6 * K);
  out.insert(out.end(), {o[0], lower(0), upper(0)});
  for (int k = 0; k + 1 < K; ++k) {
    out.insert(out.end(), {lower(k), lower(k + 1), upper(k + 1)});
    out.insert(out.end(), {lower(k), upper(k + 1), upper(k)});
  }
  out.insert(out.end(), {lower(K - 1), o[K + 1], upper(K - 1)});
}

RasterBox maskBox(const Mask& mask) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y)
    for (int x = 0; x < mask.width; ++x)
      if (mask.at(x, y)) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  if (x1 < 0) dataError("the target mask is empty");
  return {static_cast<double>(x0), static_cast<double>(y0), x1 + 1.0, y1 + 1.0};
}

namespace {

// Pixel spans [i0, i1) of row y inside the polygon (even-odd, pixel centres), clipped to [0, width). An edge
// (p, q) crosses the centre line yc of a row when min(p.y, q.y) <= yc < max(p.y, q.y); edges are bucketed by their
// first such row, so a row only looks at the edges that cross it (a few for a body outline, not all of them).
template <typename F>
void forEachSpan(const std::vector<glm::dvec2>& poly, int width, int height, F&& span) {
  const std::size_t n = poly.size();
  if (n < 3 || height <= 0) return;
  for (const glm::dvec2 p : poly)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return;
  struct Edge {
    glm::dvec2 p, q;
    int last;  // last row it crosses
  };
  thread_local std::vector<Edge> edges;
  thread_local std::vector<std::vector<std::uint32_t>> starts;
  thread_local std::vector<std::uint32_t> active;
  thread_local std::vector<double> xs;
  edges.clear();
  active.clear();
  if (starts.size() < static_cast<std::size_t>(height)) starts.resize(static_cast<std::size_t>(height));
  int firstRow = height, lastRow = -1;
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 p = poly[i], q = poly[(i + 1) % n];
    const double lo = std::min(p.y, q.y), hi = std::max(p.y, q.y);
    // Rows with lo <= r + 0.5 < hi.
    const double r0 = std::max(std::ceil(lo - 0.5), 0.0), r1 = std::min(std::ceil(hi - 0.5) - 1.0, height - 1.0);
    if (!(r0 <= r1)) continue;
    const int a = static_cast<int>(r0), b = static_cast<int>(r1);
    starts[static_cast<std::size_t>(a)].push_back(static_cast<std::uint32_t>(edges.size()));
    edges.push_back({p, q, b});
    firstRow = std::min(firstRow, a);
    lastRow = std::max(lastRow, b);
  }
  for (int y = firstRow; y <= lastRow; ++y) {
    std::vector<std::uint32_t>& s = starts[static_cast<std::size_t>(y)];
    active.insert(active.end(), s.begin(), s.end());
    s.clear();
    const double yc = y + 0.5;
    xs.clear();
    std::size_t keep = 0;
    for (const std::uint32_t e : active) {
      const Edge& E = edges[e];
      if (E.last < y) continue;
      active[keep++] = e;
      const glm::dvec2 p = E.p, q = E.q;
      if ((p.y <= yc) != (q.y <= yc)) xs.push_back(p.x + (yc - p.y) * (q.x - p.x) / (q.y - p.y));
    }
    active.resize(keep);
    std::sort(xs.begin(), xs.end());
    for (std::size_t i = 0; i + 1 < xs.size(); i += 2) {
      // Pixel i is inside when xs[a] <= i + 0.5 < xs[b].
      const double a = std::clamp(std::ceil(xs[i] - 0.5), 0.0, static_cast<double>(width));
      const double b = std::clamp(std::ceil(xs[i + 1] - 0.5), 0.0, static_cast<double>(width));
      if (b > a) span(y, static_cast<int>(a), static_cast<int>(b));
    }
  }
  for (int y = std::max(firstRow, 0); y < height && y <= lastRow; ++y) starts[static_cast<std::size_t>(y)].clear();
}

}  // namespace

// ---- placement ----

glm::dmat2 BodyPlacement::linear() const {
  const double t = tiltDegrees * kDegToRad, ct = std::cos(t), st = std::sin(t), s = headRight ? 1.0 : -1.0;
  // glm is column-major: column 0 = image of canonical x, column 1 = image of canonical y.
  return glm::dmat2(glm::dvec2(s * ct, st) * length, glm::dvec2(s * st, -ct) * (length * heightScale));
}

glm::dvec2 BodyPlacement::apply(glm::dvec2 c) const { return tail + linear() * c; }

void BodyPlacement::apply(const std::vector<glm::dvec2>& c, std::vector<glm::dvec2>& out) const {
  const glm::dmat2 m = linear();
  out.resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) out[i] = tail + m * c[i];
}

bool BodyPlacement::valid() const {
  return std::isfinite(tiltDegrees) && std::isfinite(length) && length > 0.0 && std::isfinite(heightScale) &&
         heightScale > 0.0 && finite2(tail);
}

FromCanonicalOptions placementOptions(const BodyPlacement& p, int width, int height) {
  if (!p.valid()) dataError("the model placement is degenerate (length or height scale not > 0, or not finite)");
  if (width <= 0 || height <= 0) dataError("the model placement needs a photo size > 0");
  FromCanonicalOptions o;
  o.frame.photoWidth = width;
  o.frame.photoHeight = height;
  o.frame.length = p.length;
  o.frame.headRight = p.headRight;
  o.frame.tiltDegrees = p.tiltDegrees;
  o.frame.tail = p.tail - glm::dvec2(0.5);  // raster = photo + 0.5
  o.heightScale = p.heightScale;
  return o;
}

BodyPlacement momentPlacement(const ShapeMoments& model, const ShapeMoments& target, bool headRight,
                              double tiltDegrees, double heightScale, double lengthFactor, glm::dvec2 shift) {
  BodyPlacement p;
  p.headRight = headRight;
  p.tiltDegrees = tiltDegrees;
  p.heightScale = heightScale;
  p.length = 0.0;
  if (!(model.area > 0.0) || !(target.area > 0.0) || !(heightScale > 0.0) || !(lengthFactor > 0.0) ||
      !std::isfinite(model.area) || !std::isfinite(target.area) || !std::isfinite(heightScale) ||
      !std::isfinite(lengthFactor) || !std::isfinite(tiltDegrees) || !finite2(shift) || !finite2(model.centroid) ||
      !finite2(target.centroid))
    return p;
  // Placed area = length^2 * heightScale * model area.
  p.length = lengthFactor * std::sqrt(target.area / (heightScale * model.area));
  p.tail = target.centroid + shift - p.linear() * model.centroid;
  return p;
}

std::optional<BodyPlacement> placementForBox(const std::vector<glm::dvec2>& c, const RasterBox& box, bool headRight,
                                             double tiltDegrees) {
  const double bw = box.x1 - box.x0, bh = box.y1 - box.y0;
  if (c.size() < 3 || !(bw > 0.0) || !(bh > 0.0) || !std::isfinite(bw) || !std::isfinite(bh) ||
      !std::isfinite(tiltDegrees) || std::abs(tiltDegrees) >= 45.0)
    return std::nullopt;
  glm::dvec2 lo = c[0], hi = c[0];
  for (const glm::dvec2 v : c) {
    if (!finite2(v)) return std::nullopt;
    lo = glm::min(lo, v);
    hi = glm::max(hi, v);
  }
  const glm::dvec2 ext = hi - lo;
  if (!(ext.x > 0.0) || !(ext.y > 0.0)) return std::nullopt;
  // The drawn extents for a height scale hs (length 1, tail at 0): an axis-aligned box of the linear map's image.
  struct Ext {
    double x0, x1, y0, y1;
    double ratio() const { return (y1 - y0) / (x1 - x0); }
  };
  BodyPlacement unit;
  unit.headRight = headRight;
  unit.tiltDegrees = tiltDegrees;
  auto extents = [&](double hs) {
    unit.heightScale = hs;
    const glm::dmat2 m = unit.linear();
    constexpr double inf = std::numeric_limits<double>::infinity();
    Ext e{inf, -inf, inf, -inf};
    for (const glm::dvec2 v : c) {
      const glm::dvec2 q = m * v;
      e.x0 = std::min(e.x0, q.x);
      e.x1 = std::max(e.x1, q.x);
      e.y0 = std::min(e.y0, q.y);
      e.y1 = std::max(e.y1, q.y);
    }
    return e;
  };
  const double rho = bh / bw;
  double hs = rho * ext.x / ext.y;  // exact at tilt 0
  Ext e = extents(hs);
  for (int it = 0; it < 40 && tiltDegrees != 0.0; ++it) {  // fixed point on the aspect
    const double ratio = e.ratio();
    if (!(ratio > 0.0) || std::abs(ratio - rho) <= 1e-13 * rho) break;
    hs *= rho / ratio;
    if (!(hs > 0.0) || !std::isfinite(hs)) return std::nullopt;
    e = extents(hs);
  }
  if (!(std::abs(e.ratio() - rho) <= 1e-12 * rho)) {
    // The fixed point converges slowly (or not at all) for large tilts: bisect log hs on a bracket instead (the
    // aspect grows with hs).
    double a = std::log(rho * ext.x / ext.y) - 6.0, b = a + 12.0;
    if (!(extents(std::exp(a)).ratio() < rho) || !(extents(std::exp(b)).ratio() > rho)) return std::nullopt;
    for (int it = 0; it < 200 && b - a > 1e-15; ++it) {
      const double mid = 0.5 * (a + b);
      (extents(std::exp(mid)).ratio() < rho ? a : b) = mid;
    }
    hs = std::exp(0.5 * (a + b));
    e = extents(hs);
  }
  if (!(e.x1 > e.x0) || !(e.y1 > e.y0) || std::abs(e.ratio() - rho) > 1e-9 * rho) return std::nullopt;
  BodyPlacement p = unit;
  p.heightScale = hs;
  p.length = bw / (e.x1 - e.x0);
  p.tail = {box.x0 - p.length * e.x0, box.y0 - p.length * e.y0};
  return p;
}

void placeInBox(const std::vector<glm::dvec2>& c, const RasterBox& box, bool headRight, double tiltDegrees,
                std::vector<glm::dvec2>& out) {
  out.clear();
  if (const std::optional<BodyPlacement> p = placementForBox(c, box, headRight, tiltDegrees)) p->apply(c, out);
}

void placeInBox(const std::vector<glm::dvec2>& c, const RasterBox& box, bool headRight,
                std::vector<glm::dvec2>& out) {
  placeInBox(c, box, headRight, 0.0, out);
}

FishModel placeBlend(const std::vector<const CanonicalModel*>& models, std::span<const double> weights,
                     const BodyPlacement& placement, int width, int height) {
  const FromCanonicalOptions opt = placementOptions(placement, width, height);
  return fromCanonical(blend(models, std::vector<double>(weights.begin(), weights.end()), /*normalise=*/true), opt);
}

Mask rasterizeTriangles(const std::vector<glm::dvec2>& tris, int width, int height) {
  Mask m(std::max(0, width), std::max(0, height));
  std::vector<glm::dvec2> t(3);
  for (std::size_t i = 0; i + 2 < tris.size(); i += 3) {
    t.assign(tris.begin() + static_cast<std::ptrdiff_t>(i), tris.begin() + static_cast<std::ptrdiff_t>(i) + 3);
    forEachSpan(t, m.width, m.height, [&](int y, int a, int b) {
      std::fill(m.data.begin() + static_cast<std::ptrdiff_t>(y) * m.width + a,
                m.data.begin() + static_cast<std::ptrdiff_t>(y) * m.width + b, std::uint8_t{255});
    });
  }
  return m;
}

Mask rasterizePolygon(const std::vector<glm::dvec2>& raster, int width, int height) {
  Mask m(std::max(0, width), std::max(0, height));
  forEachSpan(raster, m.width, m.height, [&](int y, int a, int b) {
    std::fill(m.data.begin() + static_cast<std::ptrdiff_t>(y) * m.width + a,
              m.data.begin() + static_cast<std::ptrdiff_t>(y) * m.width + b, std::uint8_t{255});
  });
  return m;
}

XorTarget makeXorTarget(const Mask& target) {
  if (target.empty()) dataError("the target mask has no pixels");
  XorTarget t;
  t.width = target.width;
  t.height = target.height;
  t.box = maskBox(target);
  t.prefix.assign(static_cast<std::size_t>(t.width + 1) * t.height, 0);
  for (int y = 0; y < t.height; ++y) {
    std::uint32_t* row = t.prefix.data() + static_cast<std::size_t>(y) * (t.width + 1);
    for (int x = 0; x < t.width; ++x) row[x + 1] = row[x] + (target.at(x, y) ? 1u : 0u);
    t.area += row[t.width];
  }
  if (t.area == static_cast<std::uint64_t>(t.width) * t.height)
    dataError("the target mask is all foreground (no outline to fit)");
  return t;
}

std::uint64_t cpuSilhouetteXor(const std::vector<glm::dvec2>& raster, const XorTarget& t) {
  std::uint64_t inside = 0, both = 0;
  forEachSpan(raster, t.width, t.height, [&](int y, int a, int b) {
    const std::uint32_t* row = t.prefix.data() + static_cast<std::size_t>(y) * (t.width + 1);
    inside += static_cast<std::uint64_t>(b - a);
    both += row[b] - row[a];
  });
  return t.area + inside - 2 * both;
}

std::uint64_t xorCount(const Mask& a, const Mask& b) {
  if (a.width != b.width || a.height != b.height || a.data.size() != b.data.size())
    throw Error(ExitCode::Usage, "xorCount: masks of different sizes");
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) n += (a.data[i] != 0) != (b.data[i] != 0);
  return n;
}

}  // namespace fish
