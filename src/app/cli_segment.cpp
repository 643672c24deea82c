// `fishmodel segment`: photo + scribble PNGs -> per-part masks, textures and contours, headless.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/error.h"
#include "io/project_file.h"

namespace fish::cli {

namespace fs = std::filesystem;

const char* const k_segmentUsage =
    "usage: fishmodel segment PHOTO --part NAME=SCRIBBLE.png [--part NAME=SCRIBBLE.png ...] -o OUTDIR\n"
    "                         [--iterations N]\n"
    "\n"
    "Segments the parts of a side-view fish photo with GrabCut, in the order given, each part's scribble giving\n"
    "its foreground (red: R>=200, G<=80, B<=80) and background (blue: B>=200, R<=80, G<=80); pixels of parts\n"
    "segmented earlier are background for later ones.\n"
    "\n"
    "  NAME              body, dorsal, adipose, caudal, anal, pelvic or pectoral (each at most once)\n"
    "  SCRIBBLE.png      same size as PHOTO; transparent or other colours are unmarked\n"
    "  -o OUTDIR         writes NAME_mask.png, NAME_texture.png (RGBA) and contours.json (created if missing)\n"
    "  --iterations N    GrabCut iterations per part, 1..100 (default 5)\n"
    "\n"
    "Prints {\"parts\":[{\"name\",\"area_px\",\"contour_points\",\"seconds\"}],\"seconds\"} on stdout.\n";

namespace {

struct SegmentArgs {
  SegmentationArgs input;  // PHOTO, --part, --iterations (cli_common.h, shared with `build`)
  fs::path out;
};

SegmentArgs parse(std::span<const std::string_view> args) {
  SegmentArgs a;
  bool haveOut = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    if (arg == "-o" || arg == "--output") {
      if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
      a.out = fs::path(std::string(args[++i]));
      haveOut = true;
    } else if (!parseSegmentationArg(args, i, a.input)) {
      usage("unknown option '" + std::string(arg) + "'");
    }
  }
  checkSegmentationArgs(a.input);
  if (!haveOut || a.out.empty()) usage("missing -o OUTDIR");
  return a;
}

// Refuses an output folder that cannot be made, before any work (so nothing is created on failure).
void checkOutputFolder(const fs::path& out) {
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw Error(ExitCode::CantCreate, out.string() + ": exists and is not a folder");
    if (::access(out.c_str(), W_OK) != 0) throw Error(ExitCode::CantCreate, out.string() + ": folder is not writable");
    return;
  }
  fs::path p = fs::absolute(out, ec).parent_path();
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  if (p.empty() || !fs::is_directory(p, ec))
    throw Error(ExitCode::CantCreate, out.string() + ": cannot create folder (" + p.string() + " is not a folder)");
  if (::access(p.c_str(), W_OK) != 0)
    throw Error(ExitCode::CantCreate, out.string() + ": cannot create folder (" + p.string() + " is not writable)");
}

}  // namespace

int runSegment(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_segmentUsage;
      return 0;
    }
  const auto t0 = std::chrono::steady_clock::now();
  const SegmentArgs a = parse(args);
  checkOutputFolder(a.out);

  Project project = loadSegmentationInput(a.input);
  const nlohmann::json parts = segmentParts(project, a.input);

  std::error_code ec;
  const bool created = !fs::exists(a.out, ec);
  try {
    io::writeSegmentationOutputs(project, a.out);
  } catch (...) {
    if (created) fs::remove_all(a.out, ec);
    throw;
  }
  const nlohmann::json out = {{"parts", parts}, {"seconds", since(t0)}};
  std::cout << out.dump() << std::endl;
  return 0;
}

}  // namespace fish::cli
