#include "band_cut.h"

#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/imgproc/detail/gcgraph.hpp>

namespace fish::seg::detail {

Gmm::Gmm(const cv::Mat& model) {
  if (model.type() != CV_64FC1 || model.total() != static_cast<std::size_t>(13 * k_components)) return;
  const double* w = model.ptr<double>(0);
  const double* mean = w + k_components;
  const double* cov = mean + 3 * k_components;
  double total = 0.0;
  for (int k = 0; k < k_components; ++k) {
    m_weight[k] = w[k];
    total += w[k];
    for (int i = 0; i < 3; ++i) m_mean[k][i] = mean[3 * k + i];
    const double* c = cov + 9 * k;
    const double det = c[0] * (c[4] * c[8] - c[5] * c[7]) - c[1] * (c[3] * c[8] - c[5] * c[6]) +
                       c[2] * (c[3] * c[7] - c[4] * c[6]);
    if (w[k] <= 0.0) continue;
    if (!(det > 0.0)) return;  // cv::grabCut regularises its covariances, so this means a different layout
    double* inv = m_inv[k];
    inv[0] = (c[4] * c[8] - c[5] * c[7]) / det;
    inv[1] = (c[2] * c[7] - c[1] * c[8]) / det;
    inv[2] = (c[1] * c[5] - c[2] * c[4]) / det;
    inv[3] = (c[5] * c[6] - c[3] * c[8]) / det;
    inv[4] = (c[0] * c[8] - c[2] * c[6]) / det;
    inv[5] = (c[2] * c[3] - c[0] * c[5]) / det;
    inv[6] = (c[3] * c[7] - c[4] * c[6]) / det;
    inv[7] = (c[1] * c[6] - c[0] * c[7]) / det;
    inv[8] = (c[0] * c[4] - c[1] * c[3]) / det;
    m_norm[k] = w[k] / std::sqrt(std::pow(2.0 * CV_PI, 3.0) * det);
  }
  m_valid = std::abs(total - 1.0) < 1e-3;
}

double Gmm::density(const cv::Vec3b& c) const {
  double p = 0.0;
  for (int k = 0; k < k_components; ++k) {
    if (m_weight[k] <= 0.0) continue;
    const double d0 = c[0] - m_mean[k][0], d1 = c[1] - m_mean[k][1], d2 = c[2] - m_mean[k][2];
    const double* v = m_inv[k];
    const double q = d0 * (d0 * v[0] + d1 * v[3] + d2 * v[6]) + d1 * (d0 * v[1] + d1 * v[4] + d2 * v[7]) +
                     d2 * (d0 * v[2] + d1 * v[5] + d2 * v[8]);
    p += m_norm[k] * std::exp(-0.5 * q);
  }
  return p;
}

namespace {

double colorDistSq(const cv::Vec3b& a, const cv::Vec3b& b) {
  const double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return d0 * d0 + d1 * d1 + d2 * d2;
}

}  // namespace

void solveBand(const cv::Mat& img, cv::Mat& labels, const cv::Mat& band, const Gmm& bgd, const Gmm& fgd) {
  CV_Assert(img.type() == CV_8UC3 && labels.type() == CV_8U && band.type() == CV_8U);
  const int w = img.cols, h = img.rows;
  // The same constants as cv::grabCut: gamma = 50 for the smoothness term, lambda = 9 gamma for fixed pixels.
  constexpr double gamma = 50.0;
  const double gammaDiag = gamma / std::sqrt(2.0);
  // Half-plane of the 8-neighbourhood; each pair is visited once.
  const int dx[4] = {-1, -1, 0, 1}, dy[4] = {0, -1, -1, -1};

  // Free pixels get graph vertices; beta (the inverse contrast scale) is taken over the whole
  // image, as cv::grabCut takes it.
  std::vector<int> vtx(static_cast<std::size_t>(w) * h, -1);
  int nv = 0;
  double sum = 0.0;
  std::size_t pairs = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* b = band.ptr<std::uint8_t>(y);
    const std::uint8_t* l = labels.ptr<std::uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      if (!b[x]) continue;
      if (l[x] != cv::GC_BGD && l[x] != cv::GC_FGD) vtx[static_cast<std::size_t>(y) * w + x] = nv++;
    }
    for (int x = 0; x < w; ++x) {
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k], ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= w) continue;
        sum += colorDistSq(img.at<cv::Vec3b>(y, x), img.at<cv::Vec3b>(ny, nx));
        ++pairs;
      }
    }
  }
  if (nv == 0) return;
  const double beta = (pairs > 0 && sum > 0.0) ? 1.0 / (2.0 * sum / static_cast<double>(pairs)) : 0.0;

  cv::detail::GCGraph<double> graph(static_cast<unsigned>(nv), static_cast<unsigned>(2 * 8 * nv));
  for (int i = 0; i < nv; ++i) graph.addVtx();
  // Data terms (as cv::grabCut: source = foreground).
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int v = vtx[static_cast<std::size_t>(y) * w + x];
      if (v < 0) continue;
      const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
      const double fromSource = -std::log(std::max(bgd.density(c), 1e-300));
      const double toSink = -std::log(std::max(fgd.density(c), 1e-300));
      graph.addTermWeights(v, fromSource, toSink);
    }
  // Smoothness terms; an edge to a fixed pixel becomes a terminal weight towards that pixel's side.
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      for (int k = 0; k < 4; ++k) {
        const int nx = x + dx[k], ny = y + dy[k];
        if (nx < 0 || ny < 0 || nx >= w) continue;
        const int a = vtx[static_cast<std::size_t>(y) * w + x], b = vtx[static_cast<std::size_t>(ny) * w + nx];
        if (a < 0 && b < 0) continue;
        const double g = (dx[k] != 0 && dy[k] != 0) ? gammaDiag : gamma;
        const double wt = g * std::exp(-beta * colorDistSq(img.at<cv::Vec3b>(y, x), img.at<cv::Vec3b>(ny, nx)));
        if (a >= 0 && b >= 0) {
          graph.addEdges(a, b, wt, wt);
        } else {
          const int free = a >= 0 ? a : b;
          const int fx = a >= 0 ? nx : x, fy = a >= 0 ? ny : y;  // the fixed neighbour
          const bool fixedFg = (labels.at<std::uint8_t>(fy, fx) & 1) != 0;
          if (fixedFg) graph.addTermWeights(free, wt, 0.0);
          else graph.addTermWeights(free, 0.0, wt);
        }
      }
    }
  graph.maxFlow();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int v = vtx[static_cast<std::size_t>(y) * w + x];
      if (v >= 0) labels.at<std::uint8_t>(y, x) = graph.inSourceSegment(v) ? cv::GC_PR_FGD : cv::GC_PR_BGD;
    }
}

}  // namespace fish::seg::detail
