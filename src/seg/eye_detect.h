#pragma once
// The fish's eye on the photo: a dark disc in the head region of the body texture (OpenCV inside the .cpp only).
#include <optional>

#include "geom/fish_model.h"

namespace fish::seg {

struct EyeDetectOptions {
  double headFraction = 0.35;     // the head region: axis positions s >= 1 - headFraction (s = 1 at the snout)
  double minRadius = 0.012;       // radius range, fraction of the body axis length (at least 2 px)
  double maxRadius = 0.06;
  double minContrast = 15.0;      // grey levels (0..255): the disc darker than the body around it, or the pupil
                                  // darker than its iris
  double minEdge = 40.0;          // Sobel (3 x 3) gradient magnitude of an edge point (about a 10-level step)
  double minEdgeSupport = 0.9;    // fraction of the rim that must be such an edge, across the radius
};

// Hough circles (cv::HOUGH_GRADIENT on the blurred grey body texture, masked area outside the body filled with the
// body's mean grey so the outline makes no circles) in the head region, radius within the range above. A candidate
// counts when
//  - the disc of 1.15 radius lies inside the body mask (alpha >= 128);
//  - it is dark: its mean grey within 0.7 radius at least minContrast below the ring from 1.3 to 2 radii, or its
//    pupil (within 0.35 radius) that much below its iris (0.45 to 0.9 radii), as for a light iris with a pupil;
//  - its rim is an edge: at least minEdgeSupport of 48 points on it have a gradient of minEdge along the radius.
// The candidate with the largest darkness x support^4 wins (a complete rim matters most: a stripe's rounded end or
// a blotch is dark too). Its radius is then the outermost peak of the mean radial gradient about its centre, from
// 0.6 to 2.5 times Hough's radius, that is a complete edge as above and at least 0.4 of the strongest peak (a pupil
// inside a light iris or a white ring -> the whole eye). nullopt when the model has no body texture or no candidate
// counts.
std::optional<EyeModel> detectEye(const FishModel& model, const EyeDetectOptions& options = {});

}  // namespace fish::seg
