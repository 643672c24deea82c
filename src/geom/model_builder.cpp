#include "model_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <glm/common.hpp>
#include <glm/geometric.hpp>

#include "body_surface.h"
#include "error.h"
#include "texture_fill.h"
#include "moments.h"

namespace fish {

namespace {

constexpr int kMinContourPoints = 16;
constexpr double kBaseDistance = 3.0;       // px: fin-outline samples this close to the body outline form the base
constexpr double kFlankBaseFraction = 0.15;  // of a flank fin's axial extent, from its snout-most point
constexpr int kOutlineSamplesPerSpan = 32;  // dense polyline of the body outline for slicing
constexpr double kDegToRad = std::numbers::pi / 180.0;

[[noreturn]] void dataError(const std::string& msg) { throw Error(ExitCode::DataErr, msg); }

inline double cross2(glm::dvec2 a, glm::dvec2 b) { return a.x * b.y - a.y * b.x; }

bool pointInPolygon(const std::vector<glm::dvec2>& poly, glm::dvec2 p) {
  bool in = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const glm::dvec2 a = poly[i], b = poly[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) in = !in;
  }
  return in;
}

// Dense polyline of the body outline.
std::vector<glm::dvec2> densePolyline(const ClosedBSpline& s) { return s.sample(kOutlineSamplesPerSpan * s.size()); }

// Resamples a closed spline at about `spacing` px along its length.
std::vector<glm::dvec2> resampleBySpacing(const ClosedBSpline& s, double spacing) {
  const std::vector<glm::dvec2> probe = s.sample(16 * s.size());
  double len = 0.0;
  for (std::size_t i = 0; i < probe.size(); ++i) len += glm::length(probe[(i + 1) % probe.size()] - probe[i]);
  const int n = std::clamp(static_cast<int>(std::ceil(len / spacing)), 16, 20000);
  return s.sample(n);
}

// Coordinates of polyline points in an axis frame: along (d) and across (n) from origin o.
struct AxisFrame {
  glm::dvec2 o, d, n;
};

bool sliceAt(const std::vector<double>& al, const std::vector<double>& ac, double along, double& lo, double& hi) {
  return sliceAcross(al, ac, along, lo, hi);
}

void project(const std::vector<glm::dvec2>& poly, const AxisFrame& f, std::vector<double>& al,
             std::vector<double>& ac) {
  al.resize(poly.size());
  ac.resize(poly.size());
  for (std::size_t i = 0; i < poly.size(); ++i) {
    al[i] = glm::dot(poly[i] - f.o, f.d);
    ac[i] = glm::dot(poly[i] - f.o, f.n);
  }
}

// Principal direction of the polygon's area (unit, non-negative x) and the anisotropy (major / minor moment).
// Thickness profile across direction e at `stations` equally spaced positions over the polygon's extent along e.
std::vector<double> thicknessProfile(const std::vector<glm::dvec2>& poly, glm::dvec2 origin, glm::dvec2 e,
                                     int stations) {
  const AxisFrame f{origin, e, glm::dvec2(-e.y, e.x)};
  std::vector<double> al, ac;
  project(poly, f, al, ac);
  const auto [mn, mx] = std::minmax_element(al.begin(), al.end());
  std::vector<double> h(stations, 0.0);
  for (int i = 0; i < stations; ++i) {
    const double along = *mn + (i + 0.5) / stations * (*mx - *mn);
    double lo, hi;
    if (sliceAt(al, ac, along, lo, hi)) h[i] = hi - lo;
  }
  return h;
}

// headRightFromOutline along a given direction e (non-negative x); true when the head is at the +e end.
bool headAtPositiveEnd(const std::vector<glm::dvec2>& poly, glm::dvec2 origin, glm::dvec2 e) {
  constexpr int kStations = 64;
  const std::vector<double> h = thicknessProfile(poly, origin, e, kStations);
  const double hmax = *std::max_element(h.begin(), h.end());
  // 1. The caudal peduncle: the most prominent interior valley.
  std::vector<double> left(kStations), right(kStations);
  double run = 0.0;
  for (int i = 0; i < kStations; ++i) {
    left[i] = run;  // max over [0, i)
    run = std::max(run, h[i]);
  }
  run = 0.0;
  for (int i = kStations - 1; i >= 0; --i) {
    right[i] = run;  // max over (i, end]
    run = std::max(run, h[i]);
  }
  int best = -1;
  double bestProm = 0.0;
  for (int i = 1; i + 1 < kStations; ++i) {
    const double prom = std::min(left[i], right[i]) - h[i];
    if (prom > bestProm) {
      bestProm = prom;
      best = i;
    }
  }
  if (best >= 0 && bestProm >= 0.15 * hmax) {
    if (best < kStations / 3) return true;              // peduncle near the -e end: tail there
    if (best >= kStations - kStations / 3) return false;  // near the +e end
  }
  // 2. The thicker end is the head.
  const int endStations = kStations / 5;
  double lo = 0.0, hi = 0.0;
  for (int i = 0; i < endStations; ++i) {
    lo += h[i];
    hi += h[kStations - 1 - i];
  }
  return hi >= lo;
}

void checkContour(const Contour& c, Part p, int w, int h) {
  const std::string name(partName(p));
  if (c.size() < static_cast<std::size_t>(kMinContourPoints))
    dataError(name + " contour has too few points (" + std::to_string(c.size()) + ", need " +
              std::to_string(kMinContourPoints) + ")");
  for (const glm::ivec2 q : c) {
    if (q.x < 0 || q.y < 0 || q.x >= w || q.y >= h) dataError(name + " contour lies outside the photo");
    if (q.x == 0 || q.y == 0 || q.x == w - 1 || q.y == h - 1)
      dataError(name + " mask touches the photo border at (" + std::to_string(q.x) + ", " + std::to_string(q.y) +
                "): the part is cut off, re-frame the photo or erase the border pixels");
  }
}

// Fits a part's outline. A fit that crosses itself (thin strands of a mask, where a few control points cannot
// follow both sides) is retried with more control points (x1.5, x2, x3, x4, at most maxPoints and a third of the
// contour points); only when all of them cross does the build fail.
SplineFitResult fitPart(const Contour& c, Part p, int controlPoints, int maxPoints) {
  const std::vector<glm::dvec2> pts = outlinePointsFromContour(c);
  const int cap = std::max(controlPoints, std::min(maxPoints, static_cast<int>(pts.size() / 3)));
  int last = 0;
  for (const double f : {1.0, 1.5, 2.0, 3.0, 4.0}) {
    const int n = std::min(cap, static_cast<int>(std::lround(f * controlPoints)));
    if (n == last) continue;
    last = n;
    SplineFitResult fit = fitClosedBSpline(pts, n, 3);
    // Dense enough to see a crossing of the curve itself, plus the exact polygon finMeshes triangulates (4 N).
    if (!selfIntersects(fit.spline, std::max(256, 8 * n)) && !selfIntersects(fit.spline, 4 * n)) return fit;
  }
  dataError("the fitted " + std::string(partName(p)) + " outline crosses itself (" + std::to_string(c.size()) +
            " contour points; the mask may have thin strands)");
}

bool isPaired(Part p) { return p == Part::Pectoral || p == Part::Pelvic; }

}  // namespace

// See model_builder.h.
double sectionDepthAt(const ClosedBSpline& shape, double u, double inset) {
  constexpr int kSamples = 128;
  const std::vector<glm::dvec2> pts = shape.sample(kSamples);
  if (inset > 0.0) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const glm::dvec2 p : pts) {
      lo = std::min(lo, p.x);
      hi = std::max(hi, p.x);
    }
    const double margin = inset * 0.5 * (hi - lo);
    u = std::clamp(u, lo + margin, std::max(lo + margin, hi - margin));
  }
  double best = 0.0;
  for (int i = 0; i < kSamples; ++i) {
    const glm::dvec2 a = pts[i], b = pts[(i + 1) % kSamples];
    if ((a.x <= u) == (b.x <= u)) continue;
    const double t = (u - a.x) / (b.x - a.x);
    best = std::max(best, a.y + t * (b.y - a.y));
  }
  return best;
}

namespace {

// surfaceDepth with the inset above (see pairedFinDepth).
double surfaceDepthInset(const FishModel& model, glm::dvec2 photo, double inset) {
  const auto& secs = model.sections;
  if (secs.empty()) return 0.0;
  const double s = model.axis.param(photo);
  const glm::dvec2 n = model.axis.normalUp();
  auto depthAt = [&](std::size_t k) {
    return sectionDepthAt(secs[k].shape, glm::dot(photo - secs[k].center, n), inset);
  };
  if (s <= secs.front().s) return depthAt(0);
  if (s >= secs.back().s) return depthAt(secs.size() - 1);
  std::size_t k = 0;
  while (k + 2 < secs.size() && secs[k + 1].s <= s) ++k;
  const double w = (s - secs[k].s) / (secs[k + 1].s - secs[k].s);
  return (1.0 - w) * depthAt(k) + w * depthAt(k + 1);
}

// Depth of a paired fin: the body surface at its base midpoint, the midpoint's u kept 10 % of the section's
// half-height inside the outline. A pelvic fin's base lies on the belly outline, where the surface depth is 0:
// without the inset the fin and its mirrored twin would share the plane z = 0.
double pairedFinDepth(const FishModel& model, const FinModel& fin) {
  return surfaceDepthInset(model, 0.5 * (fin.baseA + fin.baseB), kPairedFinInset);
}

std::vector<BodySection> sliceSections(const FishModel& m) {
  const BodyAxis& ax = m.axis;
  const int K = m.params.sections;
  const AxisFrame f{ax.tail, ax.direction(), ax.normalUp()};
  const std::vector<glm::dvec2> poly = densePolyline(m.bodyOutline);
  std::vector<double> al, ac;
  project(poly, f, al, ac);
  const double len = ax.length();
  std::vector<BodySection> out(K);
  for (int k = 0; k < K; ++k) {
    BodySection& sec = out[k];
    sec.s = (k + 0.5) / K;
    double lo, hi;
    if (!sliceAt(al, ac, sec.s * len, lo, hi)) lo = hi = 0.0;  // cannot happen for s in (0, 1); stay finite
    sec.center = ax.at(sec.s) + 0.5 * (lo + hi) * f.n;
    sec.a = 0.5 * (hi - lo);
    const double profile = m.params.depthProfile == DepthProfile::Natural ? naturalDepthFactor(sec.s) : 1.0;
    sec.b = m.params.depthRatio * profile * sec.a;
    sec.shape = ellipseSection(sec.a, sec.b, m.params.sectionPoints);
  }
  return out;
}

// Longest cyclic run of true flags: [first, last] indices (last may wrap below first); false when none.
bool longestRun(const std::vector<char>& flag, std::size_t& first, std::size_t& last) {
  const std::size_t n = flag.size();
  std::size_t start = n;
  for (std::size_t i = 0; i < n; ++i)
    if (!flag[i]) {
      start = (i + 1) % n;  // begin scanning just after a false flag so runs do not wrap
      break;
    }
  if (start == n) {  // all true
    first = 0;
    last = n - 1;
    return n > 0;
  }
  std::size_t bestLen = 0, curLen = 0, curFirst = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = (start + k) % n;
    if (flag[i]) {
      if (curLen == 0) curFirst = i;
      ++curLen;
      if (curLen > bestLen) {
        bestLen = curLen;
        first = curFirst;
        last = i;
      }
    } else {
      curLen = 0;
    }
  }
  return bestLen > 0;
}

double pointSegmentDistance(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b) {
  const glm::dvec2 ab = b - a;
  const double l2 = glm::dot(ab, ab);
  const double t = l2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / l2, 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

// Distance of each point to the closed polygon `poly`. Only polygon segments near the points' bounding box are
// tested first; when that finds nothing close, all of them.
std::vector<double> distancesToPolygon(const std::vector<glm::dvec2>& pts, const std::vector<glm::dvec2>& poly) {
  constexpr double kMargin = 24.0;
  glm::dvec2 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
  for (const glm::dvec2 p : pts) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  lo -= kMargin;
  hi += kMargin;
  std::vector<std::size_t> near;
  for (std::size_t j = 0; j < poly.size(); ++j) {
    const glm::dvec2 a = poly[j], b = poly[(j + 1) % poly.size()];
    if (std::max(a.x, b.x) >= lo.x && std::min(a.x, b.x) <= hi.x && std::max(a.y, b.y) >= lo.y &&
        std::min(a.y, b.y) <= hi.y)
      near.push_back(j);
  }
  auto compute = [&](const std::vector<std::size_t>& segs) {
    std::vector<double> d(pts.size(), std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < pts.size(); ++i)
      for (const std::size_t j : segs)
        d[i] = std::min(d[i], pointSegmentDistance(pts[i], poly[j], poly[(j + 1) % poly.size()]));
    return d;
  };
  std::vector<double> d = compute(near);
  // Exact when the closest distance is below the margin minus the base band; otherwise a far segment may matter.
  if (*std::min_element(d.begin(), d.end()) > kMargin - 2.0 * kBaseDistance) {
    std::vector<std::size_t> all(poly.size());
    for (std::size_t j = 0; j < all.size(); ++j) all[j] = j;
    d = compute(all);
  }
  return d;
}

void attachFin(const FishModel& m, const std::vector<glm::dvec2>& body, FinModel& fin) {
  const std::vector<glm::dvec2> pts = resampleBySpacing(fin.outline, 1.0);
  const std::size_t n = pts.size();
  std::vector<char> flag(n, 0);
  const ShapeMoments fm = polygonMoments(pts);
  const bool onFlank = pointInPolygon(body, fm.centroid);
  if (onFlank) {
    const glm::dvec2 d = m.axis.direction();
    double mn = std::numeric_limits<double>::infinity(), mx = -mn;
    for (const glm::dvec2 p : pts) {
      mn = std::min(mn, glm::dot(p, d));
      mx = std::max(mx, glm::dot(p, d));
    }
    const double cut = mx - kFlankBaseFraction * (mx - mn);
    for (std::size_t i = 0; i < n; ++i) flag[i] = glm::dot(pts[i], d) >= cut;
  } else {
    const std::vector<double> dist = distancesToPolygon(pts, body);
    const double thr = *std::min_element(dist.begin(), dist.end()) + kBaseDistance;
    for (std::size_t i = 0; i < n; ++i) flag[i] = dist[i] <= thr;
  }
  std::size_t first = 0, last = 0;
  longestRun(flag, first, last);
  fin.baseA = pts[first];
  fin.baseB = pts[last];
  if (glm::length(fin.baseB - fin.baseA) < 1e-6) {
    // A single-point base: give it a direction (the axis) so tilt and opening stay defined.
    fin.baseA -= 0.5 * m.axis.direction();
    fin.baseB += 0.5 * m.axis.direction();
  }
  fin.paired = isPaired(fin.kind);
  fin.depth = fin.paired ? pairedFinDepth(m, fin) : 0.0;
}

}  // namespace

void checkParams(const ModelParams& p) {
  auto bad = [](const std::string& what) { throw Error(ExitCode::Usage, "model parameter out of range: " + what); };
  if (p.sections < 2 || p.sections > 400) bad("sections (K) must be 2..400, got " + std::to_string(p.sections));
  if (p.sectionPoints < 4 || p.sectionPoints > 64)
    bad("section points (M) must be 4..64, got " + std::to_string(p.sectionPoints));
  if (p.sectionSamples < 8 || p.sectionSamples > 256)
    bad("section samples (S) must be 8..256, got " + std::to_string(p.sectionSamples));
  if (p.bodySplinePoints < 8 || p.bodySplinePoints > 256)
    bad("body spline points (N) must be 8..256, got " + std::to_string(p.bodySplinePoints));
  if (p.finSplinePoints < 6 || p.finSplinePoints > 128)
    bad("fin spline points must be 6..128, got " + std::to_string(p.finSplinePoints));
  for (Part k : kAllParts) {
    const int n = p.finKindSplinePoints[static_cast<std::size_t>(partIndex(k))];
    if (k == Part::Body ? n != 0 : (n != 0 && (n < 6 || n > 128)))
      bad(std::string(partName(k)) + " spline points must be " + (k == Part::Body ? "0 (the body uses N)" : "0 or 6..128") +
          ", got " + std::to_string(n));
  }
  if (!(p.depthRatio >= 0.01 && p.depthRatio <= 4.0)) bad("depth ratio must be 0.01..4");
  if (!(p.depthScale >= 0.05 && p.depthScale <= 4.0)) bad("depth scale must be 0.05..4");
  if (p.tiltDegrees && !(*p.tiltDegrees >= -45.0 && *p.tiltDegrees <= 45.0)) bad("tilt must be -45..45 degrees");
  if (p.depthProfile != DepthProfile::Paper && p.depthProfile != DepthProfile::Natural)
    bad("depth profile must be paper or natural");
  if (!(p.lengthMetres >= kMinLengthMetres && p.lengthMetres <= kMaxLengthMetres))
    bad("length must be 0.001..100 metres");
}

std::string_view depthProfileName(DepthProfile p) { return p == DepthProfile::Natural ? "natural" : "paper"; }

std::optional<DepthProfile> parseDepthProfile(std::string_view name) {
  if (name == "paper") return DepthProfile::Paper;
  if (name == "natural") return DepthProfile::Natural;
  return std::nullopt;
}

void checkFinSettings(const FinSettings& st) {
  auto bad = [](const std::string& what) { throw Error(ExitCode::Usage, "fin settings: " + what); };
  for (double v : {st.along, st.up, st.openingDegrees, st.tiltDegrees, st.thicknessPercent})
    if (!std::isfinite(v)) bad("values must be finite");
  if (!(st.thicknessPercent >= kMinFinThicknessPercent && st.thicknessPercent <= kMaxFinThicknessPercent))
    bad("thickness must be 0.1..10 % of the body length");
}

void checkModel(const FishModel& m) {
  auto bad = [](const std::string& what) { dataError("invalid model: " + what); };
  auto finite2 = [](glm::dvec2 v) { return std::isfinite(v.x) && std::isfinite(v.y); };
  auto finiteSpline = [&](const ClosedBSpline& s) {
    for (const glm::dvec2 c : s.control)
      if (!finite2(c)) return false;
    return s.size() >= 3;
  };
  auto checkTexture = [&](const Image& t, const std::string& what) {
    if (t.empty() && t.pixels.empty()) return;
    if (t.width != m.photoWidth || t.height != m.photoHeight || t.channels != 4 ||
        t.pixels.size() != static_cast<std::size_t>(t.width) * t.height * 4)
      bad(what + " texture is not a photo-sized RGBA image");
  };
  if (m.photoWidth <= 0 || m.photoHeight <= 0 ||
      static_cast<double>(m.photoWidth) * m.photoHeight > 50'000'000.0)
    bad("photo size " + std::to_string(m.photoWidth) + " x " + std::to_string(m.photoHeight));
  try {
    checkParams(m.params);
  } catch (const Error& e) {
    bad(e.what());
  }
  if (!finiteSpline(m.bodyOutline)) bad("body outline (needs >= 3 finite control points)");
  if (!std::isfinite(m.fitMeanError) || !std::isfinite(m.fitMaxError)) bad("body fit error is not finite");
  if (!finite2(m.axis.tail) || !finite2(m.axis.snout) || !(m.axis.length() > 0.0) ||
      !std::isfinite(m.axis.tiltDegrees))
    bad("body axis");
  if (static_cast<int>(m.sections.size()) != m.params.sections)
    bad(std::to_string(m.sections.size()) + " sections, params say " + std::to_string(m.params.sections));
  for (std::size_t k = 0; k < m.sections.size(); ++k) {
    const BodySection& s = m.sections[k];
    const std::string name = "section " + std::to_string(k);
    if (!std::isfinite(s.s) || !finite2(s.center) || !std::isfinite(s.a) || !std::isfinite(s.b) || s.a < 0.0 ||
        s.b < 0.0)
      bad(name);
    if (s.shape.size() != m.params.sectionPoints || !finiteSpline(s.shape))
      bad(name + " shape (needs " + std::to_string(m.params.sectionPoints) + " finite control points)");
    if (k > 0 && !(s.s > m.sections[k - 1].s)) bad(name + " is out of order along the axis");
  }
  for (std::size_t i = 0; i < m.fins.size(); ++i) {
    const FinModel& f = m.fins[i];
    const std::string name = "fin " + std::to_string(i);
    if (f.kind == Part::Body || partIndex(f.kind) >= kPartCount) bad(name + " kind");
    if (!finiteSpline(f.outline)) bad(name + " outline (needs >= 3 finite control points)");
    const FinSettings& st = f.settings;
    if (!finite2(f.baseA) || !finite2(f.baseB) || !std::isfinite(f.depth) || !std::isfinite(st.along) ||
        !std::isfinite(st.up) || !std::isfinite(st.openingDegrees) || !std::isfinite(st.tiltDegrees) ||
        !std::isfinite(f.fitMeanError) || !std::isfinite(f.fitMaxError))
      bad(name + " has a non-finite number");
    if (f.paired != isPaired(f.kind)) bad(name + " paired flag does not match its kind");
    try {
      checkFinSettings(st);
    } catch (const Error& e) {
      bad(name + " " + e.what());
    }
    checkTexture(f.texture, name);
  }
  checkTexture(m.bodyTexture, "body");
  if (m.eye && (!finite2(m.eye->center) || !std::isfinite(m.eye->radius) || !(m.eye->radius > 0.0) ||
                m.eye->radius > std::max(m.photoWidth, m.photoHeight)))
    bad("eye (needs a finite centre and a radius in (0, photo size])");
}

std::vector<glm::dvec2> outlinePointsFromContour(const Contour& c) {
  const std::size_t n = c.size();
  std::vector<glm::dvec2> out(n);
  const double sign = signedArea(c) >= 0.0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < n; ++i) {
    // Tangent over +-2 points smooths the 8-connected staircase.
    const glm::dvec2 t = glm::dvec2(c[(i + 2) % n]) - glm::dvec2(c[(i + n - 2) % n]);
    const double len = glm::length(t);
    glm::dvec2 p(c[i]);
    // Positive shoelace area: the outward normal of edge direction t is (t.y, -t.x).
    if (len > 1e-9) p += 0.5 * sign * glm::dvec2(t.y, -t.x) / len;
    out[i] = p;
  }
  return out;
}

ClosedBSpline ellipseSection(double a, double b, int controlPoints) {
  const int M = controlPoints;
  // Control points c * (cos, sin) on a circle give a curve whose radius swings between its value at the knots,
  // (4 + 2 cos(2 pi / M)) / 6 * c, and at mid-span, (46 cos(pi / M) + 2 cos(3 pi / M)) / 48 * c. Choosing c so the
  // two straddle 1 minimises the largest radial error (0.06 % for M = 8); the ellipse is the affine image.
  const double h = std::numbers::pi / M;
  const double rKnot = (4.0 + 2.0 * std::cos(2.0 * h)) / 6.0;
  const double rMid = (46.0 * std::cos(h) + 2.0 * std::cos(3.0 * h)) / 48.0;
  const double c = 2.0 / (rKnot + rMid);
  ClosedBSpline s;
  s.control.resize(M);
  for (int j = 0; j < M; ++j) {
    const double th = 2.0 * h * j;
    s.control[j] = {c * a * std::cos(th), c * b * std::sin(th)};
  }
  return s;
}

bool headRightFromOutline(const ClosedBSpline& outline) {
  const std::vector<glm::dvec2> poly = densePolyline(outline);
  const ShapeMoments m = polygonMoments(poly);
  return headAtPositiveEnd(poly, m.centroid, bodyAxisDirection(m));
}

BodyAxis computeBodyAxis(const ClosedBSpline& outline, const ModelParams& params,
                         const std::optional<glm::dvec2>& caudalCentroid) {
  const std::vector<glm::dvec2> poly = densePolyline(outline);
  const ShapeMoments m = polygonMoments(poly);
  if (!(m.area > 0.0)) dataError("the body outline encloses no area");
  const glm::dvec2 e = bodyAxisDirection(m);  // non-negative x; (1, 0) for a round or steep body
  const double autoTilt = std::atan2(e.y, e.x) / kDegToRad;

  BodyAxis ax;
  if (params.headRight) {
    ax.headRight = *params.headRight;
  } else if (caudalCentroid) {
    // The head is the end away from the caudal fin.
    ax.headRight = glm::dot(*caudalCentroid - m.centroid, e) < 0.0;
  } else {
    ax.headRight = headAtPositiveEnd(poly, m.centroid, e);
  }
  // e has non-negative x; e = (cos t, sin t). Facing left the direction is -e = (-cos t, -sin t), whose tilt in
  // the BodyAxis convention (-cos t', sin t') is t' = -t.
  ax.tiltDegrees = params.tiltDegrees ? *params.tiltDegrees : (ax.headRight ? autoTilt : -autoTilt);
  const double t = ax.tiltDegrees * kDegToRad;
  const glm::dvec2 d = ax.headRight ? glm::dvec2(std::cos(t), std::sin(t)) : glm::dvec2(-std::cos(t), std::sin(t));
  double mn = std::numeric_limits<double>::infinity(), mx = -mn;
  for (const glm::dvec2 p : poly) {
    const double a = glm::dot(p - m.centroid, d);
    mn = std::min(mn, a);
    mx = std::max(mx, a);
  }
  ax.tail = m.centroid + mn * d;
  ax.snout = m.centroid + mx * d;
  return ax;
}

double surfaceDepth(const FishModel& model, glm::dvec2 photo) { return surfaceDepthInset(model, photo, 0.0); }

void attachFins(FishModel& model) {
  if (model.fins.empty()) return;
  const std::vector<glm::dvec2> body = resampleBySpacing(model.bodyOutline, 1.0);
  for (FinModel& fin : model.fins) attachFin(model, body, fin);
}

void updateFinDepths(FishModel& model) {
  for (FinModel& fin : model.fins) fin.depth = fin.paired ? pairedFinDepth(model, fin) : 0.0;
}

void rebuildSections(FishModel& model) {
  checkParams(model.params);
  std::optional<glm::dvec2> caudal;
  for (const FinModel& f : model.fins)
    if (f.kind == Part::Caudal) caudal = polygonMoments(densePolyline(f.outline)).centroid;
  model.axis = computeBodyAxis(model.bodyOutline, model.params, caudal);
  model.sections = sliceSections(model);
  attachFins(model);
}

FishModel buildModel(const Project& project, const ModelParams& params) {
  checkParams(params);
  const PartState& body = project.part(Part::Body);
  bool anyFin = false;
  for (Part p : kAllParts)
    if (p != Part::Body && project.part(p).segmented()) anyFin = true;
  if (!body.segmented()) {
    if (anyFin) dataError("fins without a body: segment the body first");
    dataError("the body is not segmented");
  }
  FishModel m;
  m.photoWidth = body.mask.width;
  m.photoHeight = body.mask.height;
  if (!project.photo.empty() && (project.photo.width != m.photoWidth || project.photo.height != m.photoHeight))
    dataError("the body mask is not the size of the photo");
  m.params = params;

  checkContour(body.contour, Part::Body, m.photoWidth, m.photoHeight);
  SplineFitResult bodyFit = fitPart(body.contour, Part::Body, params.bodySplinePoints, 256);
  m.bodyOutline = std::move(bodyFit.spline);
  m.fitMeanError = bodyFit.meanError;
  m.fitMaxError = bodyFit.maxError;
  m.bodyTexture = body.texture;
  fillTransparentColors(m.bodyTexture);

  for (Part p : kAllParts) {
    if (p == Part::Body) continue;
    const PartState& ps = project.part(p);
    if (!ps.segmented()) continue;
    if (ps.mask.width != m.photoWidth || ps.mask.height != m.photoHeight)
      dataError(std::string(partName(p)) + " mask is not the size of the body mask");
    checkContour(ps.contour, p, m.photoWidth, m.photoHeight);
    // A small fin gets fewer control points than asked for: about 3 contour points per control point at least.
    const int n = std::clamp(static_cast<int>(ps.contour.size() / 3), 6, params.finSplinePointsFor(p));
    SplineFitResult fit = fitPart(ps.contour, p, n, 128);
    FinModel fin;
    fin.kind = p;
    fin.outline = std::move(fit.spline);
    fin.fitMeanError = fit.meanError;
    fin.fitMaxError = fit.maxError;
    fin.texture = ps.texture;
    fillTransparentColors(fin.texture);
    m.fins.push_back(std::move(fin));
  }
  rebuildSections(m);
  return m;
}

std::vector<glm::dvec2> finPolygon(const FinModel& fin) {
  return fin.outline.sample(std::min<std::size_t>(4 * fin.outline.size(), kMaxFinPolygonSamples));
}

std::vector<glm::vec3> sectionCurveWorld(const FishModel& model, int k, int samples) {
  std::vector<glm::vec3> out;
  if (k < 0 || k >= static_cast<int>(model.sections.size()) || samples < 3) return out;
  const std::vector<glm::dvec2> pts = model.sections[k].shape.sample(samples);
  double vMax = 0.0;
  for (const glm::dvec2 uv : pts) vMax = std::max(vMax, std::abs(uv.y));
  // The loft's tail taper (body_surface.h), so the curve lies on the mesh.
  const double tailS = tailApexParam(model);
  const double taper = tailTaperFactor(model, model.sections[k].s, tailS, vMax * model.params.depthScale);
  out.reserve(pts.size());
  for (const glm::dvec2 uv : pts) out.push_back(glm::vec3(sectionToWorld(model, k, {uv.x, uv.y * taper})));
  return out;
}

}  // namespace fish
