#include "spline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <glm/geometric.hpp>

#include "error.h"

namespace fish {

namespace {

// Uniform cubic B-spline basis on one span, local parameter u in [0, 1]; weights of P[i-1], P[i], P[i+1], P[i+2].
struct Basis {
  double w[4];
};

inline Basis basis(double u) {
  const double u2 = u * u, u3 = u2 * u, m = 1.0 - u;
  return {{m * m * m / 6.0, (3.0 * u3 - 6.0 * u2 + 4.0) / 6.0, (-3.0 * u3 + 3.0 * u2 + 3.0 * u + 1.0) / 6.0,
           u3 / 6.0}};
}
inline Basis basisD1(double u) {  // d/du
  const double u2 = u * u, m = 1.0 - u;
  return {{-0.5 * m * m, 0.5 * (3.0 * u2 - 4.0 * u), 0.5 * (-3.0 * u2 + 2.0 * u + 1.0), 0.5 * u2}};
}
inline Basis basisD2(double u) {  // d2/du2
  return {{1.0 - u, 3.0 * u - 2.0, 1.0 - 3.0 * u, u}};
}

// Span index and local parameter of t (wrapped into [0, 1)).
inline void locate(double t, int n, int& span, double& u) {
  double x = (t - std::floor(t)) * n;
  span = static_cast<int>(x);
  if (span >= n) span = n - 1;  // t just below 1 can round up
  if (span < 0) span = 0;
  u = x - span;
}

// Control point indices span-1 .. span+2, wrapped without division.
inline void spanIndices(int span, int n, int idx[4]) {
  int i = span - 1;
  while (i < 0) i += n;
  for (int r = 0; r < 4; ++r) {
    idx[r] = i;
    if (++i >= n) i -= n;
  }
}

inline glm::dvec2 combine(const std::vector<glm::dvec2>& c, int span, const Basis& b) {
  int idx[4];
  spanIndices(span, static_cast<int>(c.size()), idx);
  return b.w[0] * c[idx[0]] + b.w[1] * c[idx[1]] + b.w[2] * c[idx[2]] + b.w[3] * c[idx[3]];
}

// Point, first and second derivative at t in one pass (the closest-point iterations need all three).
inline void evalAll(const std::vector<glm::dvec2>& c, double t, glm::dvec2& p, glm::dvec2& d1, glm::dvec2& d2) {
  const int n = static_cast<int>(c.size());
  int span;
  double u;
  locate(t, n, span, u);
  int idx[4];
  spanIndices(span, n, idx);
  const Basis b0 = basis(u), b1 = basisD1(u), b2 = basisD2(u);
  p = d1 = d2 = glm::dvec2(0.0);
  for (int r = 0; r < 4; ++r) {
    const glm::dvec2 q = c[idx[r]];
    p += b0.w[r] * q;
    d1 += b1.w[r] * q;
    d2 += b2.w[r] * q;
  }
  d1 *= static_cast<double>(n);
  d2 *= static_cast<double>(n) * n;
}

void requireSpline(const ClosedBSpline& s) {
  if (s.control.size() < 3) throw Error(ExitCode::Software, "closed B-spline needs at least 3 control points");
}

// Symmetric positive definite N x N system with an envelope (row i has nonzeros from column first[i] to i in its
// lower triangle); dense storage, loops restricted to the envelope. The cyclic band of the B-spline normal
// equations has first[i] = i - 3 except for the last three rows, which reach back to column 0: Cholesky creates no
// fill outside that envelope, so factorisation costs O(N) for the band plus O(N^2) for the three dense rows.
class EnvelopeSystem {
 public:
  explicit EnvelopeSystem(int n) : m_n(n), m_a(static_cast<std::size_t>(n) * n, 0.0) {}
  double& at(int i, int j) { return m_a[static_cast<std::size_t>(i) * m_n + j]; }

  // Factorises in place (lower triangle); false when not positive definite.
  bool factor() {
    m_first.assign(m_n, 0);
    for (int i = 0; i < m_n; ++i) {
      int f = 0;
      while (f < i && at(i, f) == 0.0) ++f;
      m_first[i] = f;
    }
    for (int i = 0; i < m_n; ++i) {
      const int fi = m_first[i];
      for (int j = fi; j <= i; ++j) {
        double sum = at(i, j);
        const int k0 = std::max(fi, m_first[j]);
        const double* li = &m_a[static_cast<std::size_t>(i) * m_n];
        const double* lj = &m_a[static_cast<std::size_t>(j) * m_n];
        for (int k = k0; k < j; ++k) sum -= li[k] * lj[k];
        if (j < i) {
          at(i, j) = sum / at(j, j);
        } else {
          if (!(sum > 0.0)) return false;
          at(i, i) = std::sqrt(sum);
        }
      }
    }
    return true;
  }

  // Solves L L^T x = b in place for two right-hand sides (x and y coordinates).
  void solve(std::vector<glm::dvec2>& b) {
    for (int i = 0; i < m_n; ++i) {
      glm::dvec2 s = b[i];
      for (int k = m_first[i]; k < i; ++k) s -= at(i, k) * b[k];
      b[i] = s / at(i, i);
    }
    for (int i = m_n - 1; i >= 0; --i) {
      b[i] /= at(i, i);
      for (int k = m_first[i]; k < i; ++k) b[k] -= at(i, k) * b[i];
    }
  }

 private:
  int m_n;
  std::vector<double> m_a;
  std::vector<int> m_first;
};

// One least-squares solve for fixed parameters.
ClosedBSpline solveFit(const std::vector<glm::dvec2>& pts, const std::vector<double>& params, int n) {
  EnvelopeSystem sys(n);
  std::vector<glm::dvec2> rhs(n, glm::dvec2(0.0));
  for (std::size_t p = 0; p < pts.size(); ++p) {
    int span;
    double u;
    locate(params[p], n, span, u);
    const Basis b = basis(u);
    int idx[4];
    spanIndices(span, n, idx);
    for (int r = 0; r < 4; ++r) {
      rhs[idx[r]] += b.w[r] * pts[p];
      for (int c = 0; c < 4; ++c)
        if (idx[c] <= idx[r]) sys.at(idx[r], idx[c]) += b.w[r] * b.w[c];
    }
  }
  // Second-difference penalty lambda * sum |P[j-1] - 2 P[j] + P[j+1]|^2, tiny next to the data term (each control
  // point collects roughly points / N data rows), so it only matters where a span holds no points.
  const double lambda = 1e-6 * static_cast<double>(pts.size()) / n;
  for (int j = 0; j < n; ++j) {
    const int idx[3] = {(j + n - 1) % n, j, (j + 1) % n};
    const double w[3] = {1.0, -2.0, 1.0};
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        if (idx[c] <= idx[r]) sys.at(idx[r], idx[c]) += lambda * w[r] * w[c];
  }
  if (!sys.factor())
    throw Error(ExitCode::DataErr, "spline fit is degenerate (" + std::to_string(pts.size()) + " points for " +
                                       std::to_string(n) + " control points)");
  sys.solve(rhs);
  return ClosedBSpline{std::move(rhs)};
}

// Newton steps on |C(t) - p|^2 from t; the step is clamped to half a span so a point cannot jump to a far part
// of the curve.
double project(const ClosedBSpline& s, glm::dvec2 p, double t, int iterations) {
  const double maxStep = 0.5 / s.size();
  glm::dvec2 c, d1, d2;
  for (int it = 0; it < iterations; ++it) {
    evalAll(s.control, t, c, d1, d2);
    const glm::dvec2 d = c - p;
    const double g = glm::dot(d, d1);
    double h = glm::dot(d1, d1) + glm::dot(d, d2);
    if (h <= 1e-12 * glm::dot(d1, d1)) h = glm::dot(d1, d1);  // not convex here: gradient step on the tangent
    if (!(h > 0.0)) break;
    const double step = std::clamp(-g / h, -maxStep, maxStep);
    t += step;
    if (std::abs(step) < 1e-10) break;
  }
  return t;
}

inline double cross(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

inline int orient(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  const double v = cross(b - a, c - a);
  return (v > 0.0) - (v < 0.0);
}

inline bool onSegment(glm::dvec2 a, glm::dvec2 b, glm::dvec2 p) {  // p collinear with a, b
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}

bool segmentsIntersect(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c, glm::dvec2 d) {
  const int o1 = orient(a, b, c), o2 = orient(a, b, d), o3 = orient(c, d, a), o4 = orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && onSegment(a, b, c)) return true;
  if (o2 == 0 && onSegment(a, b, d)) return true;
  if (o3 == 0 && onSegment(c, d, a)) return true;
  if (o4 == 0 && onSegment(c, d, b)) return true;
  return false;
}

}  // namespace

glm::dvec2 ClosedBSpline::eval(double t) const {
  requireSpline(*this);
  int span;
  double u;
  locate(t, size(), span, u);
  return combine(control, span, basis(u));
}

glm::dvec2 ClosedBSpline::derivative(double t) const {
  requireSpline(*this);
  int span;
  double u;
  locate(t, size(), span, u);
  return static_cast<double>(size()) * combine(control, span, basisD1(u));
}

glm::dvec2 ClosedBSpline::secondDerivative(double t) const {
  requireSpline(*this);
  int span;
  double u;
  locate(t, size(), span, u);
  const double n = size();
  return n * n * combine(control, span, basisD2(u));
}

void ClosedBSpline::sampleInto(int n, std::vector<glm::dvec2>& out) const {
  requireSpline(*this);
  out.resize(std::max(n, 0));
  const int nc = size();
  for (int i = 0; i < n; ++i) {
    // Exact rational position: span and local parameter without floating-point wrap.
    const long long num = static_cast<long long>(i) * nc;
    const int span = static_cast<int>(num / n);
    const double u = static_cast<double>(num % n) / n;
    out[i] = combine(control, span, basis(u));
  }
}

std::vector<glm::dvec2> ClosedBSpline::sample(int n) const {
  std::vector<glm::dvec2> out;
  sampleInto(n, out);
  return out;
}

SplineFitResult fitClosedBSpline(const std::vector<glm::dvec2>& points, int controlPoints, int refits) {
  const int n = controlPoints;
  if (n < 3) throw Error(ExitCode::DataErr, "spline fit needs at least 3 control points, got " + std::to_string(n));
  if (refits < 0) throw Error(ExitCode::DataErr, "spline fit: negative refit count");
  const std::size_t need = static_cast<std::size_t>(std::max(n, 8));
  if (points.size() < need)
    throw Error(ExitCode::DataErr, "contour has too few points for the spline fit (" + std::to_string(points.size()) +
                                       ", need " + std::to_string(need) + ")");
  for (const glm::dvec2 p : points)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) throw Error(ExitCode::DataErr, "contour point is not finite");

  // Chord-length parameters over the closed polygon.
  const std::size_t m = points.size();
  std::vector<double> params(m);
  double len = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    params[i] = len;
    len += glm::length(points[(i + 1) % m] - points[i]);
  }
  if (!(len > 0.0)) throw Error(ExitCode::DataErr, "contour has zero length");
  for (double& t : params) t /= len;

  ClosedBSpline s = solveFit(points, params, n);
  for (int r = 0; r < refits; ++r) {
    // Closest-point parameters, unwrapped (params[0] <= params[i] < params[0] + 1) and kept non-decreasing so the
    // points keep their order along the curve.
    for (std::size_t i = 0; i < m; ++i) params[i] = project(s, points[i], params[i], 2);
    for (std::size_t i = 1; i < m; ++i) params[i] = std::max(params[i], params[i - 1]);
    const double hi = std::nextafter(params[0] + 1.0, params[0]);
    for (std::size_t i = 1; i < m; ++i) params[i] = std::min(params[i], hi);
    s = solveFit(points, params, n);
  }

  SplineFitResult res;
  double sum = 0.0, mx = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    const double t = project(s, points[i], params[i], 3);
    const double d = glm::length(s.eval(t) - points[i]);
    sum += d;
    mx = std::max(mx, d);
  }
  res.spline = std::move(s);
  res.meanError = sum / static_cast<double>(m);
  res.maxError = mx;
  return res;
}

double distanceToCurve(const ClosedBSpline& s, glm::dvec2 p) {
  requireSpline(s);
  const int n = 16 * s.size();
  double best = std::numeric_limits<double>::infinity(), bestT = 0.0;
  for (int i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) / n;
    const glm::dvec2 d = s.eval(t) - p;
    const double d2 = glm::dot(d, d);
    if (d2 < best) {
      best = d2;
      bestT = t;
    }
  }
  const double t = project(s, p, bestT, 4);
  return std::min(std::sqrt(best), glm::length(s.eval(t) - p));
}

bool polygonSelfIntersects(const std::vector<glm::dvec2>& poly) {
  const std::size_t n = poly.size();
  if (n < 4) return false;
  // Segment i runs from poly[i] to poly[i + 1]; bounding boxes reject most pairs before the orientation tests.
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> box(n);
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = poly[i], b = poly[(i + 1) % n];
    box[i] = {std::min(a.x, b.x), std::min(a.y, b.y), std::max(a.x, b.x), std::max(a.y, b.y)};
  }
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 2; j < n; ++j) {
      if (i == 0 && j == n - 1) continue;  // neighbours through the closing segment
      const Box& p = box[i];
      const Box& q = box[j];
      if (p.x1 < q.x0 || q.x1 < p.x0 || p.y1 < q.y0 || q.y1 < p.y0) continue;
      if (segmentsIntersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])) return true;
    }
  }
  // Neighbouring segments only share their common vertex, unless one folds back onto the other.
  for (std::size_t i = 0; i < n; ++i) {
    const glm::dvec2 a = poly[i], b = poly[(i + 1) % n], c = poly[(i + 2) % n];
    if (orient(a, b, c) == 0 && glm::dot(b - a, c - b) < 0.0) return true;
  }
  return false;
}

bool selfIntersects(const ClosedBSpline& s, int samples) {
  if (samples < 3) samples = 3;
  return polygonSelfIntersects(s.sample(samples));
}

double polygonArea(const std::vector<glm::dvec2>& poly) {
  double a = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) a += cross(poly[i], poly[(i + 1) % poly.size()]);
  return 0.5 * a;
}

}  // namespace fish
