#include "grabcut.h"

#include <algorithm>
#include <cmath>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "geom/contour.h"
#include "band_cut.h"
#include "geom/error.h"

namespace fish::seg {

namespace {

// Fewest samples of each class that cv::grabCut can take: its GMM initialisation runs k-means with 5 clusters
// and its learning step asserts on an empty class, so we refuse earlier with a clear message.
constexpr int k_minSamples = 16;

void checkCancel(const std::atomic<bool>* cancel) {
  if (cancel && cancel->load(std::memory_order_relaxed)) throw Error(ExitCode::Cancelled, "segmentation cancelled");
}

int countIf(const cv::Mat& gc, bool fg) {
  int n = 0;
  for (int y = 0; y < gc.rows; ++y) {
    const std::uint8_t* r = gc.ptr<std::uint8_t>(y);
    for (int x = 0; x < gc.cols; ++x) n += ((r[x] & 1) != 0) == fg;  // GC_FGD=1, GC_PR_FGD=3 are odd
  }
  return n;
}

// Runs `iterations` GrabCut iterations on `img` with the label mask `gc` (CV_8U of GC_* values), one at a time so
// cancellation is polled between them. `mode` is GC_INIT_WITH_MASK for a fresh start or GC_EVAL_FREEZE_MODEL to
// re-use given models. Reports progress from p0 to p1.
void runGrabCut(const cv::Mat& img, cv::Mat& gc, cv::Mat& bgd, cv::Mat& fgd, int iterations, int mode,
                const std::atomic<bool>* cancel, const ProgressFn& progress, float p0, float p1) {
  for (int i = 0; i < iterations; ++i) {
    checkCancel(cancel);
    const int m = (i == 0) ? mode : (mode == cv::GC_EVAL_FREEZE_MODEL ? cv::GC_EVAL_FREEZE_MODEL : cv::GC_EVAL);
    if (m == cv::GC_INIT_WITH_MASK && (countIf(gc, true) < k_minSamples || countIf(gc, false) < k_minSamples))
      throw Error(ExitCode::DataErr, "GrabCut needs both foreground and background pixels");
    cv::grabCut(img, gc, cv::Rect(), bgd, fgd, 1, m);
    if (progress) progress(p0 + (p1 - p0) * static_cast<float>(i + 1) / static_cast<float>(iterations));
  }
}

cv::Mat wrap(const Image& img) {
  return cv::Mat(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.pixels.data()));
}

// GrabCut label of a pixel from the part's marks: strokes and other parts are definite, the rest is "probably
// this part" (the same start as GrabCut's rectangle mode, with the whole photo as the rectangle). The colour models
// then separate the part from the background the marks show.
cv::Mat initialLabels(const LabelMap& labels, const Mask& occupied) {
  cv::Mat gc(labels.height, labels.width, CV_8U, cv::Scalar(cv::GC_PR_FGD));
  const bool occ = !occupied.empty();
  for (int y = 0; y < labels.height; ++y) {
    std::uint8_t* r = gc.ptr<std::uint8_t>(y);
    for (int x = 0; x < labels.width; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * labels.width + x;
      if (occ && occupied.data[i]) r[x] = cv::GC_BGD;
      else if (labels.data[i] == static_cast<std::uint8_t>(Label::Background)) r[x] = cv::GC_BGD;
      else if (labels.data[i] == static_cast<std::uint8_t>(Label::Foreground)) r[x] = cv::GC_FGD;
    }
  }
  return gc;
}

// Downsamples a GC label mask: a coarse pixel takes a definite label when any fine pixel in it has one (background
// wins over foreground where both meet, since the foreground is grown back by the refinement), else "probable fg".
cv::Mat downsampleLabels(const cv::Mat& gc, cv::Size coarse) {
  cv::Mat out(coarse, CV_8U, cv::Scalar(cv::GC_PR_FGD));
  const double sx = static_cast<double>(coarse.width) / gc.cols, sy = static_cast<double>(coarse.height) / gc.rows;
  for (int y = 0; y < gc.rows; ++y) {
    const std::uint8_t* r = gc.ptr<std::uint8_t>(y);
    const int cy = std::min(coarse.height - 1, static_cast<int>(y * sy));
    std::uint8_t* o = out.ptr<std::uint8_t>(cy);
    for (int x = 0; x < gc.cols; ++x) {
      const int cx = std::min(coarse.width - 1, static_cast<int>(x * sx));
      if (r[x] == cv::GC_BGD) o[cx] = cv::GC_BGD;
      else if (r[x] == cv::GC_FGD && o[cx] != cv::GC_BGD) o[cx] = cv::GC_FGD;
    }
  }
  return out;
}

cv::Mat foregroundOf(const cv::Mat& gc) {
  cv::Mat fg = (gc & 1);  // GC_FGD and GC_PR_FGD
  return fg * 255;
}

// Other parts are definite background for this part, but their colours must not teach the background model what
// background looks like: a fin next to the body would then lose its body-coloured pixels. They are painted with the
// mean colour of the user's own background marks instead, which also puts a strong edge (a cheap cut) where the
// other part begins. Returns `img` itself when there is nothing to paint or no own background mark.
cv::Mat neutraliseOccupied(const cv::Mat& img, const LabelMap& labels, const Mask& occupied) {
  cv::Vec3d sum(0, 0, 0);
  std::size_t n = 0, nOcc = 0;
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * img.cols + x;
      if (occupied.data[i]) {
        ++nOcc;
      } else if (labels.data[i] == static_cast<std::uint8_t>(Label::Background)) {
        const cv::Vec3b c = img.at<cv::Vec3b>(y, x);
        sum += cv::Vec3d(c[0], c[1], c[2]);
        ++n;
      }
    }
  if (n == 0 || nOcc == 0) return img;
  const cv::Vec3b mean(cv::saturate_cast<std::uint8_t>(sum[0] / n), cv::saturate_cast<std::uint8_t>(sum[1] / n),
                       cv::saturate_cast<std::uint8_t>(sum[2] / n));
  cv::Mat out = img.clone();
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x)
      if (occupied.data[static_cast<std::size_t>(y) * img.cols + x]) out.at<cv::Vec3b>(y, x) = mean;
  return out;
}

// After the opening, a bridged piece may fall apart into crumbs; pieces that miss the marks and are smaller than a
// twentieth of the part (at least 32 px) are dropped.
void dropSmallBridgedPieces(Mask& out, const LabelMap& labels) {
  const cv::Mat m(out.height, out.width, CV_8U, out.data.data());
  cv::Mat comp, stats, centroids;
  const int n = cv::connectedComponentsWithStats(m, comp, stats, centroids, 8, CV_32S);
  if (n <= 2) return;
  std::vector<char> marked(static_cast<std::size_t>(n), 0);
  int total = 0;
  for (int c = 1; c < n; ++c) total += stats.at<int>(c, cv::CC_STAT_AREA);
  for (int y = 0; y < labels.height; ++y)
    for (int x = 0; x < labels.width; ++x)
      if (labels.at(x, y) == Label::Foreground) marked[static_cast<std::size_t>(comp.at<int>(y, x))] = 1;
  const int minArea = std::max(32, total / 20);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x) {
      const int c = comp.at<int>(y, x);
      if (c > 0 && !marked[static_cast<std::size_t>(c)] && stats.at<int>(c, cv::CC_STAT_AREA) < minArea)
        out.set(x, y, false);
    }
}

}  // namespace

Mask grabCutPart(const Image& photo, const LabelMap& labels, const Mask& occupied, const GrabCutOptions& options,
                 const std::atomic<bool>* cancel, const ProgressFn& progress) {
  if (photo.empty() || photo.channels != 3) throw Error(ExitCode::DataErr, "no photo to segment");
  if (labels.width != photo.width || labels.height != photo.height)
    throw Error(ExitCode::DataErr, "marks and photo differ in size");
  if (!occupied.empty() && (occupied.width != photo.width || occupied.height != photo.height))
    throw Error(ExitCode::Software, "occupancy mask and photo differ in size");
  if (options.iterations < 1 || options.iterations > 100)
    throw Error(ExitCode::Usage, "GrabCut iterations must be between 1 and 100");

  cv::Mat gc = initialLabels(labels, occupied);
  if (cv::countNonZero(gc == cv::GC_FGD) == 0)
    throw Error(ExitCode::DataErr, labels.count(Label::Foreground) == 0
                                       ? "no foreground strokes for this part"
                                       : "every foreground stroke lies on other parts");
  if (cv::countNonZero(gc == cv::GC_BGD) == 0)
    throw Error(ExitCode::DataErr, "no background anywhere: mark some background (blue) or segment other parts first");

  cv::Mat img = wrap(photo);
  if (!occupied.empty()) img = neutraliseOccupied(img, labels, occupied);
  // Pyramid, halving from the photo's size. Levels are solved coarsest first:
  //  - the seed level (<= seedPixelBudget pixels): the whole GrabCut, model initialisation and every iteration;
  //  - levels up to coarsePixelBudget pixels: one more whole-image GrabCut iteration each, started from the
  //    upsampled result (cheap, since it starts near the solution; it recovers thin parts the seed level missed);
  //  - larger levels: only a band around the upsampled outline is re-solved, with the colour models frozen, so the
  //    work per level grows with the outline's length, not with the image's area.
  std::vector<cv::Size> sizes{img.size()};
  while (options.coarseToFine && static_cast<double>(sizes.back().area()) > options.seedPixelBudget &&
         sizes.back().width >= 32 && sizes.back().height >= 32)
    sizes.emplace_back((sizes.back().width + 1) / 2, (sizes.back().height + 1) / 2);
  const int levels = static_cast<int>(sizes.size());
  auto levelImage = [&](int level) {
    if (level == 0) return img;
    cv::Mat out;
    cv::resize(img, out, sizes[static_cast<std::size_t>(level)], 0, 0, cv::INTER_AREA);
    return out;
  };
  auto levelMarks = [&](int level) { return level == 0 ? gc.clone() : downsampleLabels(gc, sizes[level]); };
  auto upsampledFg = [&](const cv::Mat& labelsPrev, int level) {
    cv::Mat up;
    cv::resize(foregroundOf(labelsPrev), up, sizes[static_cast<std::size_t>(level)], 0, 0, cv::INTER_LINEAR);
    return cv::Mat(up >= 128);
  };
  const float seedShare = levels == 1 ? 1.0f : 0.6f;

  cv::Mat bgd, fgd;
  // k-means inside cv::grabCut draws from OpenCV's thread-local RNG: seed it so a part update is repeatable.
  cv::theRNG().state = 0x9e3779b97f4a7c15ull;
  cv::Mat cur = levelMarks(levels - 1);
  runGrabCut(levelImage(levels - 1), cur, bgd, fgd, options.iterations, cv::GC_INIT_WITH_MASK, cancel, progress,
             0.0f, seedShare);
  const int r = std::max(1, options.bandRadius);
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * r + 1, 2 * r + 1));
  for (int level = levels - 2; level >= 0; --level) {
    checkCancel(cancel);
    const cv::Size sz = sizes[static_cast<std::size_t>(level)];
    const cv::Mat levelImg = levelImage(level);
    cv::Mat lab = levelMarks(level);
    const cv::Mat upFg = upsampledFg(cur, level);
    if (static_cast<double>(sz.area()) <= options.coarsePixelBudget) {
      // Outline pixels blend part and background; starting them as "probably part" (as a full-resolution GrabCut
      // starts every unmarked pixel) keeps the blend from teaching the background model and eroding the outline.
      cv::Mat grown;
      cv::dilate(upFg, grown, cv::Mat());
      lab.setTo(cv::GC_PR_BGD, (lab == cv::GC_PR_FGD) & ~grown);
      runGrabCut(levelImg, lab, bgd, fgd, 1, cv::GC_EVAL, cancel, {}, 0.0f, 0.0f);
    } else {
      const detail::Gmm bgdModel(bgd), fgdModel(fgd);
      if (!bgdModel.valid() || !fgdModel.valid())
        throw Error(ExitCode::Software, "unexpected GrabCut model layout in this OpenCV build");
      cv::Mat dil, ero;
      cv::dilate(upFg, dil, kernel);
      cv::erode(upFg, ero, kernel);
      const cv::Mat band = dil & ~ero;
      const cv::Mat marks = lab.clone();
      lab.setTo(cv::GC_BGD);
      lab.setTo(cv::GC_FGD, upFg);
      lab.setTo(cv::GC_PR_BGD, band & ~upFg);
      lab.setTo(cv::GC_PR_FGD, band & upFg);
      lab.setTo(cv::GC_BGD, marks == cv::GC_BGD);  // the user's marks and other parts always win
      lab.setTo(cv::GC_FGD, marks == cv::GC_FGD);
      detail::solveBand(levelImg, lab, band, bgdModel, fgdModel);
    }
    cur = lab;
    if (progress) progress(seedShare + (1.0f - seedShare) * static_cast<float>(levels - 1 - level) / (levels - 1));
  }
  gc = cur;
  checkCancel(cancel);

  const cv::Mat fg = foregroundOf(gc);

  // Keep the connected component(s) that touch the foreground marks.
  cv::Mat comp;
  const int n = cv::connectedComponents(fg, comp, 8, CV_32S);
  std::vector<char> keep(static_cast<std::size_t>(n), 0);
  for (int y = 0; y < labels.height; ++y)
    for (int x = 0; x < labels.width; ++x)
      if (labels.at(x, y) == Label::Foreground) {
        const int c = comp.at<int>(y, x);
        if (c > 0) keep[static_cast<std::size_t>(c)] = 1;
      }
  // A fin drawn over the body (a pectoral fin, typically) shows on both sides of the body's outline; once the body
  // owns the pixels between, the far piece is its own component. Pieces reached from the kept ones within
  // `bridge` pixels through other parts' pixels are kept too (never through background).
  if (options.bridgeThroughParts > 0 && !occupied.empty() && n > 2) {
    const cv::Mat occ(photo.height, photo.width, CV_8U, const_cast<std::uint8_t*>(occupied.data.data()));
    cv::Mat reach(comp.size(), CV_8U, cv::Scalar(0));
    for (int y = 0; y < comp.rows; ++y)
      for (int x = 0; x < comp.cols; ++x) {
        const int c = comp.at<int>(y, x);
        if (c > 0 && keep[static_cast<std::size_t>(c)]) reach.at<std::uint8_t>(y, x) = 255;
      }
    const cv::Mat through = occ | fg;
    for (int i = 0; i < options.bridgeThroughParts; ++i) {
      cv::dilate(reach, reach, cv::Mat());
      reach &= through;
    }
    for (int y = 0; y < comp.rows; ++y)
      for (int x = 0; x < comp.cols; ++x) {
        const int c = comp.at<int>(y, x);
        if (c > 0 && reach.at<std::uint8_t>(y, x) && !keep[static_cast<std::size_t>(c)])
          keep[static_cast<std::size_t>(c)] = 2;
      }
  }
  // Pieces kept only through the bridge lose their thin strands (a drawn outline running along another part is not
  // a fin): only what survives an opening with a 5 px disc stays.
  cv::Mat solid;
  cv::morphologyEx(fg, solid, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(5, 5)));
  // A solid part (the body) loses thin strands everywhere: opened with a disc of that radius, marks kept.
  cv::Mat body;
  if (options.openingRadius > 0) {
    const int d = 2 * options.openingRadius + 1;
    cv::morphologyEx(fg, body, cv::MORPH_OPEN, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(d, d)));
    body |= (gc == cv::GC_FGD);
  }
  Mask out(photo.width, photo.height);
  std::size_t area = 0;
  for (int y = 0; y < labels.height; ++y) {
    const int* r = comp.ptr<int>(y);
    const std::uint8_t* sol = solid.ptr<std::uint8_t>(y);
    const std::uint8_t* bod = body.empty() ? nullptr : body.ptr<std::uint8_t>(y);
    for (int x = 0; x < labels.width; ++x) {
      const char k = r[x] > 0 ? keep[static_cast<std::size_t>(r[x])] : 0;
      if ((k == 1 || (k == 2 && sol[x])) && (!bod || bod[x])) {
        out.set(x, y, true);
        ++area;
      }
    }
  }
  if (area == 0) throw Error(ExitCode::DataErr, "GrabCut result is empty: add foreground strokes inside the part");
  dropSmallBridgedPieces(out, labels);
  return out;
}

Image cutoutTexture(const Image& photo, const Mask& mask) {
  Image out(photo.width, photo.height, 4, 0);
  for (int y = 0; y < photo.height; ++y)
    for (int x = 0; x < photo.width; ++x) {
      if (!mask.at(x, y)) continue;
      const std::uint8_t* s = photo.at(x, y);
      std::uint8_t* d = out.at(x, y);
      d[0] = s[0];
      d[1] = s[1];
      d[2] = s[2];
      d[3] = 255;
    }
  return out;
}

void segmentProjectPart(Project& project, Part p, const GrabCutOptions& options, const std::atomic<bool>* cancel,
                        const ProgressFn& progress) {
  const PartState& s = project.part(p);
  if (!s.hasMarks())
    throw Error(ExitCode::DataErr, std::string(partName(p)) + ": no strokes; paint foreground (red) on the part first");
  Mask mask;
  try {
    GrabCutOptions opt = options;
    // The body is one solid blob: strands a few pixels wide along it (a drawing's outline, a fin's edge) would
    // become spurious slivers of the lofted body. Fins keep their thin rays and lobes.
    if (p == Part::Body && opt.openingRadius < 0) opt.openingRadius = 2;
    mask = grabCutPart(project.photo, project.labels(p), project.occupiedExcept(p), opt, cancel, progress);
  } catch (const Error& e) {
    throw Error(e.code(), std::string(partName(p)) + ": " + e.what());
  }
  PartState& out = project.part(p);
  out.contour = traceOuterContour(mask);
  out.texture = cutoutTexture(project.photo, mask);
  out.mask = std::move(mask);
}

}  // namespace fish::seg
