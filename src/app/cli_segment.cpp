// `fishmodel segment`: photo + scribble PNGs -> per-part masks, textures and contours, headless.
#include <chrono>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/error.h"
#include "io/file_util.h"
#include "io/project_file.h"
#include "io/staged_folder.h"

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
    "  -o OUTDIR         writes NAME_mask.png, NAME_texture.png (RGBA) and contours.json (created if missing),\n"
    "                    all or nothing: staged beside or inside OUTDIR and moved in once all are written; on any\n"
    "                    failure OUTDIR holds exactly what it held before\n"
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

// Refuses, before any work, an output folder that cannot take the outputs (io::checkOutputFolder, exit 73) and one
// whose outputs would overwrite an input (a scribble saved as OUTDIR/body_mask.png: exit 64).
void checkOutputs(const SegmentArgs& a) {
  std::vector<Part> parts;
  for (const PartArg& p : a.input.parts) parts.push_back(p.part);
  const std::vector<std::string> names = io::segmentationOutputNames(parts);
  io::checkOutputFolder(a.out, names);
  for (const std::string& n : names)
    for (const fs::path& in : segmentationInputs(a.input))
      if (sameFile(a.out / n, in))
        usage("-o " + io::displayPath(a.out) + " would overwrite the input " + io::displayPath(in) + " (as " + n +
              "); choose another output folder");
}

}  // namespace

nlohmann::json segmentCommand(std::span<const std::string_view> args) {
  const auto t0 = std::chrono::steady_clock::now();
  const SegmentArgs a = parse(args);
  checkOutputs(a);

  Project project = loadSegmentationInput(a.input);
  const nlohmann::json parts = segmentParts(project, a.input);
  io::writeSegmentationOutputs(project, a.out);  // all or nothing: on failure a.out is as it was
  return {{"parts", parts}, {"seconds", since(t0)}};
}

int runSegment(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_segmentUsage;
      return 0;
    }
  printJson(segmentCommand(args));
  return 0;
}

}  // namespace fish::cli
