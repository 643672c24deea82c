#pragma once
// Project files (*.fishproj): one JSON document holding the whole fish::Project, with images embedded as
// base64 PNG. Written atomically. Format (version 1):
//   { "format": "fishmodel-project", "version": 1, "photo_path": str, "photo": {"width","height","sha256","png"},
//     "segmentation": {"iterations"},
//     "parts": { "<name>": { "base_labels": png|null, "strokes": [{"kind","radius","points":[[x,y],...]}],
//                            "mask": png|null, "contour": [[x,y],...], "texture": png|null } } }
// Details: "png" values are base64 (RFC 4648, padded) PNG files; photo.sha256 is the lower-case hex SHA-256 of the
// photo's PNG bytes (checked on load before decoding); the photo is RGB, base_labels a scribble PNG
// (seg::encodeScribble), mask a 1-channel PNG (255 inside), texture an RGBA PNG, all at photo size. Stroke "kind"
// is "foreground", "background" or "erase"; radius and points are photo pixels (floats); contour points are
// integer pixels inside the photo. Every part listed is optional and so is every field inside a part (missing =
// none); the top-level fields are required. Unknown fields and part names are errors, not ignored.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "geom/project.h"

namespace fish::io {

inline constexpr int kProjectVersion = 1;
// A project file is refused above this size, before it is read.
inline constexpr std::uint64_t kMaxProjectFileBytes = std::uint64_t{256} << 20;  // 256 MiB
// Memory budget of one project's images as decoded (photo 3 bytes per pixel; per part base labels 1, mask 1,
// texture 4), checked on the declared sizes before any image is decoded, and before a project is written, so
// every file written loads. A full 7-part project fits up to about 23 megapixels, one part up to the 50 MP limit.
inline constexpr std::uint64_t kMaxProjectImageBytes = std::uint64_t{1} << 30;  // 1 GiB

// DataErr "<what>: ..." when a width x height photo with `partImageBytesPerPixel` (the sum over parts of 1 for base
// labels, 1 for a mask, 4 for a texture) is over kMaxProjectImageBytes.
void checkProjectImageBudget(int width, int height, std::uint64_t partImageBytesPerPixel, const std::string& what);

// Throws fish::Error(Software) for a project that could not be loaded back (no photo, sizes that do not match,
// NaN radius, iterations outside 1..100, ...), DataErr for one over kMaxProjectImageBytes: every file written
// parses.
std::string serializeProject(const Project& project);
// Throws fish::Error(DataErr, "<what>: <problem>") naming what is wrong (bad JSON, wrong format/version, sizes that
// do not match, corrupted photo data, ...), with the JSON path of the offending value.
Project parseProject(const std::string& text, const std::string& what);

void saveProject(const Project& project, const std::filesystem::path& path);  // atomic (writeFileAtomic)
// NoInput when the file is missing or unreadable; DataErr when it is larger than kMaxProjectFileBytes or does not
// parse (a file whose first 4 KiB already show that it is not JSON, or not a JSON object, is refused before the
// rest is read).
Project loadProject(const std::filesystem::path& path);

// Writes the `segment` outputs into `dir` (created if missing): NAME_mask.png, NAME_texture.png per segmented part
// and contours.json ({"parts": {"name": [[x, y], ...]}}), all together (io::writeFilesTogether, staged_folder.h).
// Masks are 8-bit 1-channel PNGs (255 inside), textures RGBA PNGs, both at photo size; contour points are photo
// pixels. A segmented part without a stored texture or contour gets one derived from its mask. Throws CantCreate
// when `dir` cannot be created, IoErr/CantCreate from the writes; on any failure `dir` holds exactly what it held
// before (old files with their old bytes, no new file, no new folder).
void writeSegmentationOutputs(const Project& project, const std::filesystem::path& dir);
// The file names writeSegmentationOutputs writes for `parts` (for io::checkOutputFolder before any work).
std::vector<std::string> segmentationOutputNames(const std::vector<Part>& parts);

}  // namespace fish::io
