#pragma once
// Per-part GrabCut segmentation (OpenCV's cv::grabCut, GC_INIT_WITH_MASK, inside the .cpp only).
#include <atomic>
#include <functional>

#include "geom/image.h"
#include "geom/project.h"
#include "geom/strokes.h"

namespace fish::seg {

struct GrabCutOptions {
  int iterations = 5;  // GrabCut iterations (1..100)
  // Coarse-to-fine: GrabCut on a downscaled copy, then finer pyramid levels re-solved (see grabcut.cpp). Off: one
  // cv::grabCut on the whole photo (slow, for comparison).
  bool coarseToFine = true;
  int seedPixelBudget = 12000;    // the full GrabCut runs on the first pyramid level with at most this many pixels
  int coarsePixelBudget = 50000;  // levels up to this size get one whole-image iteration; larger ones a band
  int bandRadius = 3;             // half-width in pixels of the band re-solved on the large levels
  // Pieces of the result that miss the foreground marks are dropped unless they are this close (in pixels, through
  // other parts' pixels) to a kept piece; 0 keeps only pieces that touch the marks.
  int bridgeThroughParts = 30;
  // Radius of a morphological opening of the result (removes strands up to about twice as wide); 0 = none,
  // -1 = the part's default (segmentProjectPart: 2 for the body, none for fins; grabCutPart: none).
  int openingRadius = -1;
};

// Progress callback: fraction done in [0, 1]. Cancellation is polled between GrabCut iterations.
using ProgressFn = std::function<void(float)>;

// Segments one part of `photo` (RGB). `labels` are that part's marks (Foreground = definite part, Background =
// definite not-part); pixels of `occupied` (other parts, may be empty) are definite background too, so parts stay
// disjoint. Returns a photo-size mask holding the connected component(s) that touch the foreground marks.
// Throws fish::Error (DataErr) when there is no foreground mark, no background anywhere, or the result is empty;
// ExitCode::Cancelled when *cancel becomes true.
Mask grabCutPart(const Image& photo, const LabelMap& labels, const Mask& occupied, const GrabCutOptions& options,
                 const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});

// RGBA cut-out of `photo` at photo size, alpha = mask (RGB kept only inside, zero outside).
Image cutoutTexture(const Image& photo, const Mask& mask);

// Segments part `p` of `project` from its marks and stores mask, contour and texture in it.
void segmentProjectPart(Project& project, Part p, const GrabCutOptions& options,
                        const std::atomic<bool>* cancel = nullptr, const ProgressFn& progress = {});

}  // namespace fish::seg
