#pragma once
// Pieces shared by the headless subcommands: argument helpers and the photo + scribbles -> segmented project step
// that `segment` and `build` both run (same --part rules, same messages).
#include <chrono>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <glm/vec2.hpp>
#include <nlohmann/json.hpp>

#include "geom/part.h"
#include "geom/project.h"

namespace fish::cli {

// Throws fish::Error(Usage, msg).
[[noreturn]] void usage(const std::string& msg);
// Non-negative decimal integer of at most 9 digits; nullopt otherwise (signs, spaces, empty).
std::optional<int> parseInt(std::string_view s);
// A finite decimal number (std::from_chars, the whole string); nullopt otherwise.
std::optional<double> parseDouble(std::string_view s);

// The value of a --size option: "WxH" with 1 <= W, H <= maxSide and W * H within the photo limit
// (seg::kMaxPhotoPixels); anything else is a usage error naming the option.
glm::ivec2 parseSizeOption(std::string_view option, std::string_view v, int maxSide);
// Seconds since t0.
double since(std::chrono::steady_clock::time_point t0);

// One JSON line on stdout. Never throws for text that is not UTF-8 (a path given on the command line): such bytes
// are written as U+FFFD. Errors writing stdout are found by main's final flush (exit 74).
void printJson(const nlohmann::json& j);
// The errno of printJson's first failed write to stdout, 0 when none (main reports it).
int stdoutWriteErrno();

// Refuses an output file before any work (io::checkOutputFile: CantCreate, exit 73, for a missing or unwritable
// folder, a folder, a device node, a FIFO, a dangling or looping link), and an output that is one of `inputs`
// (the same file, through links too: Usage, exit 64). Empty inputs are ignored.
void checkOutputFile(const std::filesystem::path& out, const std::vector<std::filesystem::path>& inputs);
// True when a and b both exist and are the same file (device and inode, links followed).
bool sameFile(const std::filesystem::path& a, const std::filesystem::path& b);

struct PartArg {
  Part part;
  std::filesystem::path scribble;
};

struct SegmentationArgs {
  std::filesystem::path photo;
  std::vector<PartArg> parts;  // in command-line order, each part at most once
  int iterations = 5;
};

// Consumes args[i] when it is `--part NAME=SCRIBBLE.png`, `--iterations N` or the positional PHOTO (advancing i
// past an option's value); throws Usage for a malformed one. Returns false, consuming nothing, for any other option
// (the caller handles its own, then reports the rest as unknown).
bool parseSegmentationArg(std::span<const std::string_view> args, std::size_t& i, SegmentationArgs& a);
// Usage errors for a missing PHOTO or no --part at all.
void checkSegmentationArgs(const SegmentationArgs& a);
// The photo and scribble paths, for checkOutputFile.
std::vector<std::filesystem::path> segmentationInputs(const SegmentationArgs& a);

// Loads the photo and every scribble (refusing one without foreground marks) into a project, before any
// segmentation, so bad inputs fail fast.
Project loadSegmentationInput(const SegmentationArgs& a);
// GrabCut for each part in order (earlier parts are background for later ones); returns the per-part summary
// [{"name", "area_px", "contour_points", "seconds"}].
nlohmann::json segmentParts(Project& project, const SegmentationArgs& a);

// A weights file (`blend --weights`): a JSON object {NAME: weight, ...}, read whole (at most 1 MiB). NoInput when
// it is missing or unreadable, DataErr when it is too large, not valid JSON or not an object; one line naming it.
nlohmann::json parseWeightsFile(const std::filesystem::path& file);
// Its entries against the database's model `names`: every key one of them, every value a finite number >= 0, not
// all 0 (an empty object neither): DataErr naming the file and the entry otherwise. The listed names in the
// order of `names`, with their weights.
struct NamedWeights {
  std::vector<std::string> names;
  std::vector<double> weights;
};
NamedWeights namedWeights(const nlohmann::json& file, const std::vector<std::string>& names,
                          const std::filesystem::path& path);

}  // namespace fish::cli
