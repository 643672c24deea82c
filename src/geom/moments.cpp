// Area moments of polygons and masks. See moments.h.
#include "moments.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>

namespace fish {

namespace {
constexpr double kDegToRad = std::numbers::pi / 180.0;
}  // namespace

double ShapeMoments::axisDegrees() const {
  const double d = xx - yy;
  if (std::abs(d) + std::abs(xy) <= 1e-12 * (xx + yy) || !std::isfinite(d) || !std::isfinite(xy)) return 0.0;
  double a = 0.5 * std::atan2(2.0 * xy, d) / kDegToRad;  // (-90, 90]
  if (a <= -90.0) a += 180.0;
  return a;
}

double ShapeMoments::elongation() const {
  const double m = 0.5 * (xx + yy), r = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  const double lo = m - r, hi = m + r;
  return lo > 0.0 ? hi / lo : std::numeric_limits<double>::infinity();
}

ShapeMoments ShapeMoments::scaled(glm::dvec2 s) const {
  ShapeMoments m;
  m.area = area * s.x * s.y;
  m.centroid = centroid * s;
  m.xx = xx * s.x * s.x;
  m.xy = xy * s.x * s.y;
  m.yy = yy * s.y * s.y;
  return m;
}

glm::dvec2 bodyAxisDirection(const ShapeMoments& m) {
  const double tr = m.xx + m.yy, det = m.xx * m.yy - m.xy * m.xy;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double l1 = 0.5 * tr + disc, l2 = 0.5 * tr - disc;
  const double elongation = l2 > 0.0 ? l1 / l2 : std::numeric_limits<double>::infinity();
  const double theta = 0.5 * std::atan2(2.0 * m.xy, m.xx - m.yy);
  glm::dvec2 d(std::cos(theta), std::sin(theta));
  if (d.x < 0.0) d = -d;
  if (elongation < kMinAxisElongation || std::abs(std::atan2(d.y, d.x) / kDegToRad) > kMaxAutoTiltDegrees)
    return {1.0, 0.0};
  return d;
}

ShapeMoments maskMoments(const Mask& mask) {
  // Sums over pixel squares [i, i+1] x [j, j+1]: centre (i + 0.5, j + 0.5), own variance 1/12 per axis.
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
  for (int y = 0; y < mask.height; ++y) {
    const std::uint8_t* row = mask.data.data() + static_cast<std::size_t>(y) * mask.width;
    double rn = 0, rx = 0, rxx = 0;
    for (int x = 0; x < mask.width; ++x)
      if (row[x]) {
        const double cx = x + 0.5;
        rn += 1;
        rx += cx;
        rxx += cx * cx;
      }
    const double cy = y + 0.5;
    n += rn;
    sx += rx;
    sy += rn * cy;
    sxx += rxx;
    sxy += rx * cy;
    syy += rn * cy * cy;
  }
  ShapeMoments m;
  if (n == 0) return m;
  m.area = n;
  m.centroid = {sx / n, sy / n};
  m.xx = sxx / n - m.centroid.x * m.centroid.x + 1.0 / 12.0;
  m.xy = sxy / n - m.centroid.x * m.centroid.y;
  m.yy = syy / n - m.centroid.y * m.centroid.y + 1.0 / 12.0;
  return m;
}

ShapeMoments polygonMoments(const std::vector<glm::dvec2>& poly) {
  ShapeMoments m;
  if (poly.size() < 3) return m;
  // Shift to the vertex mean first: the formulas subtract large terms otherwise.
  glm::dvec2 o(0.0);
  for (const glm::dvec2 p : poly) o += p;
  o /= static_cast<double>(poly.size());
  double a = 0.0, cx = 0.0, cy = 0.0, ixx = 0.0, iyy = 0.0, ixy = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const glm::dvec2 p = poly[i] - o, q = poly[(i + 1) % poly.size()] - o;
    const double c = p.x * q.y - q.x * p.y;
    a += c;
    cx += (p.x + q.x) * c;
    cy += (p.y + q.y) * c;
    ixx += (p.x * p.x + p.x * q.x + q.x * q.x) * c;
    iyy += (p.y * p.y + p.y * q.y + q.y * q.y) * c;
    ixy += (p.x * q.y + 2.0 * p.x * p.y + 2.0 * q.x * q.y + q.x * p.y) * c;
  }
  a *= 0.5;  // signed: the ratios below do not depend on the orientation
  if (!(std::abs(a) >= 1e-12) || !std::isfinite(a)) return m;
  const glm::dvec2 c(cx / (6.0 * a), cy / (6.0 * a));
  m.area = std::abs(a);
  m.centroid = o + c;
  m.xx = ixx / (12.0 * a) - c.x * c.x;
  m.yy = iyy / (12.0 * a) - c.y * c.y;
  m.xy = ixy / (24.0 * a) - c.x * c.y;
  return m;
}

}  // namespace fish
