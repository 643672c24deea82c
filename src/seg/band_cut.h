#pragma once
// Private to fish_seg: the fine levels of the coarse-to-fine GrabCut. OpenCV types on purpose (not installed as a
// public header of the project).
#include <opencv2/core.hpp>

namespace fish::seg::detail {

// Colour model of one class as cv::grabCut stores it in its bgdModel/fgdModel arrays (1 x 65 CV_64F: 5 weights,
// then 5 RGB means, then 5 row-major 3x3 covariances). OpenCV documents these arrays only as "temporary arrays
// used by the algorithm"; the layout has been the same since OpenCV 2.x and is checked by valid().
class Gmm {
 public:
  explicit Gmm(const cv::Mat& model);
  bool valid() const { return m_valid; }
  // Mixture density at colour c (same channel order as the image given to cv::grabCut).
  double density(const cv::Vec3b& c) const;

 private:
  static constexpr int k_components = 5;
  double m_weight[k_components] = {};
  double m_mean[k_components][3] = {};
  double m_inv[k_components][9] = {};
  double m_norm[k_components] = {};  // weight / sqrt((2 pi)^3 det)
  bool m_valid = false;
};

// Re-solves GrabCut's energy (the same data and smoothness terms, gamma = 50, 8-neighbourhood) on the pixels of
// `band` only, with the colour models frozen. `labels` holds GC_* values for every pixel: pixels outside the band
// keep their label and act as fixed neighbours; GC_BGD/GC_FGD pixels inside the band stay fixed too. On return the
// free band pixels hold GC_PR_FGD or GC_PR_BGD. `img` is CV_8UC3 and `band` CV_8U (non-zero = in band).
void solveBand(const cv::Mat& img, cv::Mat& labels, const cv::Mat& band, const Gmm& bgd, const Gmm& fgd);

}  // namespace fish::seg::detail
