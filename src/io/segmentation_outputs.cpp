// writeSegmentationOutputs (declared in project_file.h): the files the `segment` command leaves behind.
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "geom/contour.h"
#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "io/project_file.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace fish::io {

namespace {

namespace fs = std::filesystem;

bool isFolder(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

bool existsAtAll(const fs::path& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

// Removes what this call created, newest first. Best effort: this runs while another error is on its way out.
void undo(const std::vector<fs::path>& files, const std::vector<fs::path>& folders) {
  for (auto it = files.rbegin(); it != files.rend(); ++it) ::unlink(it->c_str());
  for (auto it = folders.rbegin(); it != folders.rend(); ++it) ::rmdir(it->c_str());  // only if empty
}

// Creates `dir` and any missing parents; appends the folders it created (outermost first) to `created`.
void makeFolders(const fs::path& dir, std::vector<fs::path>& created) {
  fs::path target = dir.empty() ? fs::path(".") : dir;
  if (!target.has_filename() && target.has_parent_path()) target = target.parent_path();  // "out/" -> "out"

  std::vector<fs::path> missing;  // innermost first
  for (fs::path cur = target; !cur.empty() && !existsAtAll(cur); cur = cur.parent_path()) {
    missing.push_back(cur);
    if (cur.parent_path() == cur) break;
  }
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0755) == 0) {
      created.push_back(*it);
      continue;
    }
    int err = errno;
    if (err == EEXIST && isFolder(*it)) continue;  // made by someone else meanwhile
    undo({}, created);
    created.clear();
    throw Error(ExitCode::CantCreate, "cannot create output folder " + displayPath(dir) + ": " + displayPath(*it) +
                                          ": " + std::strerror(err));
  }
  if (!isFolder(target))
    throw Error(ExitCode::CantCreate, "cannot write outputs: " + displayPath(dir) + " exists and is not a folder: " +
                                          std::strerror(ENOTDIR));
}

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

  std::vector<fs::path> folders;
  makeFolders(dir, folders);
  std::vector<fs::path> files;
  auto write = [&](const std::string& fileName, const auto& bytes) {
    fs::path path = dir / fileName;
    // Listed only once written: a failed writeFileAtomic leaves its destination untouched, so that one is not ours.
    writeFileAtomic(path, bytes);
    files.push_back(path);
  };
  try {
    std::vector<std::pair<std::string, Contour>> contours;
    for (Part p : kAllParts) {
      const PartState& s = project.part(p);
      if (!s.segmented()) continue;
      const std::string name(partName(p));
      write(name + "_mask.png", seg::encodePng(s.mask));
      // Derived data may be missing from a hand-assembled project; derive it the same way segmentation does.
      write(name + "_texture.png", seg::encodePng(s.texture.empty() ? seg::cutoutTexture(photo, s.mask) : s.texture));
      contours.emplace_back(name, s.contour.empty() ? traceOuterContour(s.mask) : s.contour);
    }
    write("contours.json", std::string_view(contoursJson(contours)));
  } catch (...) {
    undo(files, folders);
    throw;
  }
}

}  // namespace fish::io
