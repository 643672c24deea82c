#include "cli_common.h"

#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <iostream>
#include <set>

#include "geom/error.h"
#include "io/atomic_file.h"
#include "io/file_util.h"
#include "seg/grabcut.h"
#include "seg/image_io.h"

namespace fish::cli {

namespace fs = std::filesystem;

void usage(const std::string& msg) { throw Error(ExitCode::Usage, msg); }

std::optional<int> parseInt(std::string_view s) {
  if (s.empty() || s.size() > 9) return std::nullopt;
  int v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

std::optional<double> parseDouble(std::string_view s) {
  double d = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), d);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !std::isfinite(d)) return std::nullopt;
  return d;
}

glm::ivec2 parseSizeOption(std::string_view option, std::string_view v, int maxSide) {
  const std::size_t x = v.find('x');
  std::optional<int> w, h;
  if (x != std::string_view::npos) {
    w = parseInt(v.substr(0, x));
    h = parseInt(v.substr(x + 1));
  }
  if (!w || !h || *w < 1 || *h < 1 || *w > maxSide || *h > maxSide)
    throw Error(ExitCode::Usage, std::string(option) + " takes WxH with W and H from 1 to " + std::to_string(maxSide) +
                                     ", got '" + std::string(v) + "'");
  if (std::uint64_t(*w) * std::uint64_t(*h) > seg::kMaxPhotoPixels)
    throw Error(ExitCode::Usage, std::string(option) + " " + std::string(v) + " is over " +
                                     std::to_string(seg::kMaxPhotoPixels / 1000000) + " megapixels");
  return {*w, *h};
}

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

namespace {
int g_stdoutErrno = 0;
}  // namespace

void printJson(const nlohmann::json& j) {
  errno = 0;
  std::cout << j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) << '\n';
  std::cout.flush();
  if (!std::cout && g_stdoutErrno == 0) g_stdoutErrno = errno ? errno : EIO;
}

int stdoutWriteErrno() { return g_stdoutErrno; }

bool sameFile(const fs::path& a, const fs::path& b) {
  struct stat sa {}, sb {};
  return !a.empty() && !b.empty() && ::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0 &&
         sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

void checkOutputFile(const fs::path& out, const std::vector<fs::path>& inputs) {
  (void)io::checkOutputFile(out);
  for (const fs::path& in : inputs)
    if (sameFile(out, in))
      usage("-o " + io::displayPath(out) + " is also an input (" + io::displayPath(in) +
            "): it would be overwritten; choose another output");
}

bool parseSegmentationArg(std::span<const std::string_view> args, std::size_t& i, SegmentationArgs& a) {
  const std::string_view arg = args[i];
  auto value = [&]() -> std::string_view {
    if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
    return args[++i];
  };
  if (arg == "--part") {
    const std::string_view v = value();
    const std::size_t eq = v.find('=');
    if (eq == std::string_view::npos || eq == 0 || eq + 1 == v.size())
      usage("--part takes NAME=SCRIBBLE.png, got '" + std::string(v) + "'");
    const std::string name(v.substr(0, eq));
    const std::optional<Part> p = parsePart(name);
    if (!p) usage("unknown part '" + name + "' (use body, dorsal, adipose, caudal, anal, pelvic or pectoral)");
    for (const PartArg& seen : a.parts)
      if (seen.part == *p) usage("part '" + name + "' given twice");
    a.parts.push_back({*p, fs::path(std::string(v.substr(eq + 1)))});
    return true;
  }
  if (arg == "--iterations") {
    const std::string_view v = value();
    const std::optional<int> n = parseInt(v);
    if (!n || *n < 1 || *n > 100) usage("--iterations must be an integer from 1 to 100, got '" + std::string(v) + "'");
    a.iterations = *n;
    return true;
  }
  if (arg.starts_with("-") && arg != "-") return false;
  if (!a.photo.empty()) usage("unexpected argument '" + std::string(arg) + "'");
  a.photo = fs::path(std::string(arg));
  return true;
}

void checkSegmentationArgs(const SegmentationArgs& a) {
  if (a.photo.empty()) usage("missing PHOTO");
  if (a.parts.empty()) usage("at least one --part NAME=SCRIBBLE.png is needed");
}

std::vector<fs::path> segmentationInputs(const SegmentationArgs& a) {
  std::vector<fs::path> in = {a.photo};
  for (const PartArg& p : a.parts) in.push_back(p.scribble);
  return in;
}

Project loadSegmentationInput(const SegmentationArgs& a) {
  Project project;
  project.photoPath = a.photo.string();
  project.photo = seg::loadPhoto(a.photo);
  project.segmentation.iterations = a.iterations;
  for (const PartArg& p : a.parts) {
    LabelMap labels = seg::loadScribble(p.scribble, project.photo.width, project.photo.height);
    if (labels.count(Label::Foreground) == 0)
      throw Error(ExitCode::DataErr, p.scribble.string() + ": scribble for " + std::string(partName(p.part)) +
                                         " has no foreground (red) pixels");
    project.part(p.part).baseLabels = std::move(labels);
  }
  return project;
}

nlohmann::json segmentParts(Project& project, const SegmentationArgs& a) {
  seg::GrabCutOptions opt;
  opt.iterations = a.iterations;
  nlohmann::json parts = nlohmann::json::array();
  for (const PartArg& p : a.parts) {
    const auto tp = std::chrono::steady_clock::now();
    seg::segmentProjectPart(project, p.part, opt);
    const PartState& s = project.part(p.part);
    parts.push_back({{"name", std::string(partName(p.part))},
                     {"area_px", s.mask.area()},
                     {"contour_points", s.contour.size()},
                     {"seconds", since(tp)}});
  }
  return parts;
}

nlohmann::json parseWeightsFile(const fs::path& file) {
  const std::string text = io::readFileLimited(file, 1 << 20);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded())
    throw Error(ExitCode::DataErr, io::displayPath(file) + ": not valid JSON (expected {NAME: weight, ...})");
  if (!j.is_object())
    throw Error(ExitCode::DataErr, io::displayPath(file) + ": weights must be a JSON object {NAME: weight, ...}");
  return j;
}

NamedWeights namedWeights(const nlohmann::json& file, const std::vector<std::string>& names, const fs::path& path) {
  const std::string what = io::displayPath(path);
  std::vector<double> w(names.size(), 0.0);
  std::vector<bool> listed(names.size(), false);
  double sum = 0.0;
  for (auto it = file.begin(); it != file.end(); ++it) {
    const auto k = std::find(names.begin(), names.end(), it.key());
    if (k == names.end()) throw Error(ExitCode::DataErr, what + ": no model '" + it.key() + "' in the database");
    // JSON has no NaN or Infinity, and nlohmann refuses a number too large for a double (parseWeightsFile): a
    // finite check still guards what a future parser might let through.
    const double v = it.value().is_number() ? it.value().get<double>() : std::nan("");
    if (!std::isfinite(v) || v < 0.0)
      throw Error(ExitCode::DataErr, what + ": the weight of '" + it.key() + "' must be a finite number >= 0, got " +
                                         it.value().dump());
    const std::size_t i = static_cast<std::size_t>(k - names.begin());
    w[i] = v;
    listed[i] = true;
    sum += v;
  }
  if (!(sum > 0.0))
    throw Error(ExitCode::DataErr, what + (file.empty() ? ": no weights" : ": the weights are all 0"));
  NamedWeights out;
  for (std::size_t i = 0; i < names.size(); ++i)
    if (listed[i]) {
      out.names.push_back(names[i]);
      out.weights.push_back(w[i]);
    }
  return out;
}

}  // namespace fish::cli
