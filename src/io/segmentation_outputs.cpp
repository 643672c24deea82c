// writeSegmentationOutputs (declared in project_file.h): the files the `segment` command leaves behind.
#include <string>
#include <vector>

#include "geom/contour.h"
#include "geom/error.h"
#include "io/file_util.h"
#include "io/staged_folder.h"
#include "io/project_file.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace fish::io {

namespace {

namespace fs = std::filesystem;

std::string contoursJson(const std::vector<std::pair<std::string, Contour>>& contours) {
  // Written by hand rather than through nlohmann::json so that each part's points stay on one line (dump(2) puts
  // every coordinate on a line of its own). Part names are plain lower-case ASCII and need no escaping.
  std::string out = "{\n  \"parts\": {";
  for (std::size_t i = 0; i < contours.size(); ++i) {
    out += i ? ",\n    \"" : "\n    \"";
    out += contours[i].first;
    out += "\": [";
    const Contour& c = contours[i].second;
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (k) out += ',';
      out += '[' + std::to_string(c[k].x) + ',' + std::to_string(c[k].y) + ']';
    }
    out += ']';
  }
  out += contours.empty() ? "}\n}\n" : "\n  }\n}\n";
  return out;
}

}  // namespace

void writeSegmentationOutputs(const Project& project, const std::filesystem::path& dir) {
  const Image& photo = project.photo;
  // Check everything before touching the disk: an inconsistent project is a bug upstream, not a partial write.
  for (Part p : kAllParts) {
    const PartState& s = project.part(p);
    if (!s.segmented()) continue;
    const std::string name(partName(p));
    if (s.mask.width != photo.width || s.mask.height != photo.height)
      throw Error(ExitCode::Software, "cannot write outputs: the " + name + " mask is not the photo's size");
    if (!s.texture.empty() &&
        (s.texture.width != photo.width || s.texture.height != photo.height || s.texture.channels != 4))
      throw Error(ExitCode::Software,
                  "cannot write outputs: the " + name + " texture is not an RGBA image of the photo's size");
  }

  // Encoded in memory first; then staged and moved in together (staged_folder.h): on any failure `dir` holds
  // exactly what it held before.
  std::vector<StagedFile> files;
  auto add = [&](std::string name, const auto& bytes) {
    files.push_back({std::move(name), std::vector<std::uint8_t>(bytes.begin(), bytes.end())});
  };
  std::vector<std::pair<std::string, Contour>> contours;
  for (Part p : kAllParts) {
    const PartState& s = project.part(p);
    if (!s.segmented()) continue;
    const std::string name(partName(p));
    add(name + "_mask.png", seg::encodePng(s.mask));
    // Derived data may be missing from a hand-assembled project; derive it the same way segmentation does.
    add(name + "_texture.png", seg::encodePng(s.texture.empty() ? seg::cutoutTexture(photo, s.mask) : s.texture));
    contours.emplace_back(name, s.contour.empty() ? traceOuterContour(s.mask) : s.contour);
  }
  add("contours.json", contoursJson(contours));
  writeFilesTogether(dir, files);
}

std::vector<std::string> segmentationOutputNames(const std::vector<Part>& parts) {
  std::vector<std::string> names;
  for (Part p : parts) {
    names.push_back(std::string(partName(p)) + "_mask.png");
    names.push_back(std::string(partName(p)) + "_texture.png");
  }
  names.push_back("contours.json");
  return names;
}

}  // namespace fish::io
