#pragma once
// The whole editable state of one fish project, as plain data. editor::Document owns one of these and changes it
// only through undoable commands; io::saveProject/loadProject serialise it; the CLI fills one headless.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "contour.h"
#include "image.h"
#include "part.h"
#include "strokes.h"

namespace fish {

struct SegmentationParams {
  int iterations = 5;  // GrabCut iterations per part update, 1..100
  bool operator==(const SegmentationParams&) const = default;
};

// Everything about one part. `mask`, `contour` and `texture` are derived by segmentation from the photo and the
// marks; they are stored (and saved) so reopening a project restores them without re-running GrabCut.
struct PartState {
  LabelMap baseLabels;           // imported scribble raster; empty when none
  std::vector<Stroke> strokes;   // painted over baseLabels in order
  Mask mask;                     // photo size; empty until segmented
  Contour contour;               // outer boundary of mask
  Image texture;                 // RGBA cut-out, photo size, alpha = mask; empty until segmented
  bool operator==(const PartState&) const = default;

  bool hasMarks() const { return !baseLabels.empty() || !strokes.empty(); }
  bool segmented() const { return !mask.empty(); }
};

struct Project {
  std::string photoPath;     // where the photo came from (informational; the pixels are `photo`)
  Image photo;               // RGB
  std::array<PartState, kPartCount> parts;
  SegmentationParams segmentation;
  bool operator==(const Project&) const = default;

  PartState& part(Part p) { return parts[partIndex(p)]; }
  const PartState& part(Part p) const { return parts[partIndex(p)]; }
  // Labels of a part at photo size: baseLabels with strokes painted over.
  LabelMap labels(Part p) const;
  // Pixels already owned by any segmented part other than `p` (these are background for p).
  Mask occupiedExcept(Part p) const;
};

}  // namespace fish
