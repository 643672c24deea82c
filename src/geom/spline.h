#pragma once
// Closed (periodic) uniform cubic B-splines and their least-squares fit to ordered contour points.
// A periodic cubic B-spline is C2 everywhere; with N control points it has N segments, parameter t in [0, 1)
// (segment i covers [i/N, (i+1)/N)). Points are in whatever 2D frame the caller uses (photo pixels for outlines,
// section-local units for cross-sections).
//
// Indexing: segment i is weighted by control points i-1, i, i+1, i+2 (mod N), so control point j is the one
// "under" the knot t = j/N: eval(j/N) = (P[j-1] + 4 P[j] + P[j+1]) / 6. Editors can pair control point j with the
// curve point at t = j/N.
#include <vector>

#include <glm/vec2.hpp>

namespace fish {

struct ClosedBSpline {
  std::vector<glm::dvec2> control;  // N >= 3 control points, not repeated

  glm::dvec2 eval(double t) const;              // t wraps into [0, 1)
  glm::dvec2 derivative(double t) const;        // d/dt
  glm::dvec2 secondDerivative(double t) const;  // d2/dt2
  std::vector<glm::dvec2> sample(int n) const;  // n points at t = i / n
  // Same, into `out` (resized to n), for allocation-free hot paths.
  void sampleInto(int n, std::vector<glm::dvec2>& out) const;
  int size() const { return static_cast<int>(control.size()); }
  bool operator==(const ClosedBSpline&) const = default;
};

struct SplineFitResult {
  ClosedBSpline spline;
  double meanError = 0.0;  // mean distance from the input points to the curve (same units as the points)
  double maxError = 0.0;   // largest such distance
};

// Fits N control points by linear least squares to `points` (an ordered closed polygon, last != first), with
// chord-length parameters, then re-parameterises each point to its closest curve point (Newton steps from its
// current parameter, kept in monotone order along the polygon) and refits, `refits` times.
// The normal equations are cyclic banded (bandwidth 3); they are solved by an envelope Cholesky factorisation,
// O(points + N^2). A tiny second-difference penalty (relative weight 1e-6) keeps spans without points well posed.
// Throws fish::Error(DataErr) when there are fewer than max(N, 8) points, N < 3, refits < 0, any point is not
// finite, or the polygon has zero length.
SplineFitResult fitClosedBSpline(const std::vector<glm::dvec2>& points, int controlPoints, int refits = 3);

// Distance from p to the curve (dense sampling, 16 per span, refined by Newton steps).
double distanceToCurve(const ClosedBSpline& s, glm::dvec2 p);

// True when the closed polygon through the curve sampled at `samples` points (t = i / samples) crosses itself:
// any two non-adjacent segments intersecting or touching (collinear overlaps count).
bool selfIntersects(const ClosedBSpline& s, int samples = 256);

// Same test for a closed polygon (last != first).
bool polygonSelfIntersects(const std::vector<glm::dvec2>& polygon);

// Shoelace area of a closed polygon (positive when counter-clockwise in a y-up frame, i.e. clockwise on screen in
// the y-down photo frame).
double polygonArea(const std::vector<glm::dvec2>& polygon);

}  // namespace fish
