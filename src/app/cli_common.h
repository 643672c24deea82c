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

// Loads the photo and every scribble (refusing one without foreground marks) into a project, before any
// segmentation, so bad inputs fail fast.
Project loadSegmentationInput(const SegmentationArgs& a);
// GrabCut for each part in order (earlier parts are background for later ones); returns the per-part summary
// [{"name", "area_px", "contour_points", "seconds"}].
nlohmann::json segmentParts(Project& project, const SegmentationArgs& a);

}  // namespace fish::cli
