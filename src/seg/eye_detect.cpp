#include "seg/eye_detect.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <glm/geometric.hpp>
#include <opencv2/imgproc.hpp>

namespace fish::seg {

std::optional<EyeModel> detectEye(const FishModel& model, const EyeDetectOptions& opt) {
  const Image& tex = model.bodyTexture;
  if (tex.empty() || tex.channels != 4) return std::nullopt;
  const double L = model.axis.length();
  if (!(L > 0.0)) return std::nullopt;
  const int W = tex.width, H = tex.height;
  auto inBody = [&](int x, int y) { return x >= 0 && y >= 0 && x < W && y < H && tex.at(x, y)[3] >= 128; };

  // The head region's bounding box.
  int x0 = W, y0 = H, x1 = -1, y1 = -1;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if (inBody(x, y) && model.axis.param({x, y}) >= 1.0 - opt.headFraction) {
        x0 = std::min(x0, x);
        y0 = std::min(y0, y);
        x1 = std::max(x1, x);
        y1 = std::max(y1, y);
      }
  if (x1 < x0) return std::nullopt;
  const int rw = x1 - x0 + 1, rh = y1 - y0 + 1;
  cv::Mat grey(rh, rw, CV_8U);
  double sum = 0.0;
  std::size_t count = 0;
  for (int y = 0; y < rh; ++y)
    for (int x = 0; x < rw; ++x) {
      const std::uint8_t* p = tex.at(x + x0, y + y0);
      const double g = 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
      grey.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(std::lround(g));
      if (inBody(x + x0, y + y0)) {
        sum += g;
        ++count;
      }
    }
  const auto mean = static_cast<std::uint8_t>(std::lround(count ? sum / static_cast<double>(count) : 128.0));
  cv::Mat masked = grey.clone();
  for (int y = 0; y < rh; ++y)
    for (int x = 0; x < rw; ++x)
      if (!inBody(x + x0, y + y0)) masked.at<std::uint8_t>(y, x) = mean;
  cv::Mat blurred;
  cv::GaussianBlur(masked, blurred, cv::Size(5, 5), 1.2);

  const int minR = std::max(2, static_cast<int>(std::lround(opt.minRadius * L)));
  const int maxR = std::max(minR + 2, static_cast<int>(std::lround(opt.maxRadius * L)));
  std::vector<cv::Vec3f> circles;
  // Low thresholds (Canny 40, accumulator 6): many candidates, which the tests below sort out.
  cv::HoughCircles(blurred, circles, cv::HOUGH_GRADIENT, 1.0, std::max(2.0, 0.5 * minR), 40.0, 6.0, minR, maxR);

  // Mean grey (original, unblurred) of the body pixels at distances [r0, r1) from (cx, cy); -1 when there are none.
  auto ringMean = [&](double cx, double cy, double r0, double r1, bool& allInside) {
    double s = 0.0;
    int n = 0;
    allInside = true;
    const int lo = static_cast<int>(std::floor(-r1)), hi = static_cast<int>(std::ceil(r1));
    for (int dy = lo; dy <= hi; ++dy)
      for (int dx = lo; dx <= hi; ++dx) {
        const int x = static_cast<int>(std::lround(cx)) + dx, y = static_cast<int>(std::lround(cy)) + dy;
        const double d = std::hypot(x - cx, y - cy);
        if (d < r0 || d >= r1) continue;
        if (!inBody(x, y)) {
          allInside = false;
          continue;
        }
        const std::uint8_t* p = tex.at(x, y);
        s += 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
        ++n;
      }
    return n > 0 ? s / n : -1.0;
  };

  // Edge support: the fraction of 48 points around the circle (best of radius r - 1, r, r + 1 per point) where the
  // blurred grey's gradient is strong and points along the radius (either way: a dark disc on a light body, or a
  // light iris ringed by a dark stripe). A stripe's rounded end or a blotch has edges on part of its rim only.
  cv::Mat gx, gy;
  cv::Sobel(blurred, gx, CV_32F, 1, 0, 3);
  cv::Sobel(blurred, gy, CV_32F, 0, 1, 3);
  constexpr int kRimSamples = 48;
  auto edgeSupport = [&](double cx, double cy, double r) {
    int hits = 0;
    for (int k = 0; k < kRimSamples; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / kRimSamples, ca = std::cos(a), sa = std::sin(a);
      bool hit = false;
      for (double dr : {-1.0, 0.0, 1.0}) {
        const int x = static_cast<int>(std::lround(cx - x0 + (r + dr) * ca));
        const int y = static_cast<int>(std::lround(cy - y0 + (r + dr) * sa));
        if (x < 0 || y < 0 || x >= rw || y >= rh) continue;
        const double ex = gx.at<float>(y, x), ey = gy.at<float>(y, x), mag = std::hypot(ex, ey);
        if (mag >= opt.minEdge && std::abs(ex * ca + ey * sa) >= 0.6 * mag) hit = true;
      }
      hits += hit;
    }
    return static_cast<double>(hits) / kRimSamples;
  };

  std::optional<EyeModel> best;
  double bestScore = 0.0;
  for (const cv::Vec3f& c : circles) {
    const double cx = c[0] + x0, cy = c[1] + y0, r = c[2];
    if (model.axis.param({cx, cy}) < 1.0 - opt.headFraction) continue;
    bool inside = true, ignored = true;
    ringMean(cx, cy, 0.0, 1.15 * r, inside);
    if (!inside) continue;
    // Dark: the disc against the body around it, or the pupil against its iris.
    const double disc = ringMean(cx, cy, 0.0, 0.7 * r, ignored), ring = ringMean(cx, cy, 1.3 * r, 2.0 * r, ignored);
    const double pupil = ringMean(cx, cy, 0.0, 0.35 * r, ignored), iris = ringMean(cx, cy, 0.45 * r, 0.9 * r, ignored);
    double darkness = 0.0;
    if (disc >= 0.0 && ring >= 0.0) darkness = ring - disc;
    if (pupil >= 0.0 && iris >= 0.0) darkness = std::max(darkness, iris - pupil);
    const double support = edgeSupport(cx, cy, r);
    if (support < opt.minEdgeSupport) continue;
    if (darkness < opt.minContrast) continue;
    const double score = darkness * support * support * support * support;
    if (score > bestScore) {
      bestScore = score;
      best = EyeModel{{cx, cy}, r};
    }
  }
  if (!best) return best;
  // The radius: Hough's is a quantised guess, and a dark pupil inside a light iris or a white ring wins on its own
  // edge. The eye's rim is the outermost peak (along the radius, 0.5 px steps) of the mean radial gradient about the
  // centre, from 0.6 to 2.5 times Hough's radius, that is a complete edge and at least 0.4 of the strongest peak.
  const double cx = best->center.x - x0, cy = best->center.y - y0;
  auto radialGradient = [&](double r) {
    double sum = 0.0;
    for (int k = 0; k < kRimSamples; ++k) {
      const double a = 2.0 * 3.14159265358979323846 * k / kRimSamples, ca = std::cos(a), sa = std::sin(a);
      const int x = static_cast<int>(std::lround(cx + r * ca)), y = static_cast<int>(std::lround(cy + r * sa));
      if (x < 0 || y < 0 || x >= rw || y >= rh) continue;
      sum += std::abs(gx.at<float>(y, x) * ca + gy.at<float>(y, x) * sa);
    }
    return sum / kRimSamples;
  };
  const double r0 = best->radius, rLo = std::max(0.6 * r0, 1.5), rHi = std::min(2.5 * r0, static_cast<double>(maxR));
  std::vector<double> radii, g;
  for (double r = rLo - 0.5; r <= rHi + 0.5; r += 0.5) {
    radii.push_back(r);
    g.push_back(radialGradient(r));
  }
  double strongest = 0.0;
  for (std::size_t i = 1; i + 1 < g.size(); ++i)
    if (g[i] >= g[i - 1] && g[i] >= g[i + 1]) strongest = std::max(strongest, g[i]);
  for (std::size_t i = 1; i + 1 < g.size(); ++i) {
    if (!(g[i] >= g[i - 1] && g[i] >= g[i + 1]) || g[i] < 0.4 * strongest) continue;
    bool inside = true;
    ringMean(best->center.x, best->center.y, 0.0, 1.15 * radii[i], inside);
    if (inside && edgeSupport(best->center.x, best->center.y, radii[i]) >= opt.minEdgeSupport) best->radius = radii[i];
  }
  return best;
}

}  // namespace fish::seg
