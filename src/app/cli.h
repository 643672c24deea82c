#pragma once
// Headless subcommands of the fishmodel executable. Each returns the process exit status: 0 on success,
// 64 for usage errors, and the fish::ExitCode of any other failure (message already printed to stderr).
#include <span>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace fish::cli {

// `fishmodel segment PHOTO --part NAME=SCRIBBLE.png [...] -o OUTDIR [--iterations N]`
int runSegment(std::span<const std::string_view> args);
// The work of runSegment (and of runBuild, runRender below) without --help and without printing: returns the JSON
// report the command prints. The no-argument default runs all three on the bundled sample.
nlohmann::json segmentCommand(std::span<const std::string_view> args);
extern const char* const k_segmentUsage;

// `fishmodel build PHOTO --part NAME=SCRIBBLE.png [...] -o MODEL.glb [--sections K] [--section-points M]
//  [--spline-points N]`: segmentation as `segment`, then fish::buildModel, saved with io::saveModel (cli_model.cpp).
int runBuild(std::span<const std::string_view> args);
nlohmann::json buildCommand(std::span<const std::string_view> args);
extern const char* const k_buildUsage;

// `fishmodel render MODEL.glb -o OUT.png [--silhouette] [--body-only] [--size WxH] [--view side|front|top|three-quarter]`
int runRender(std::span<const std::string_view> args);
nlohmann::json renderCommand(std::span<const std::string_view> args);
extern const char* const k_renderUsage;

// `fishmodel db add MODEL.glb [--name NAME] --db DIR`, `fishmodel db list --db DIR`, `fishmodel db remove NAME
// --db DIR`, `fishmodel db rename FROM TO --db DIR` (cli_db.cpp).
int runDb(std::span<const std::string_view> args);
extern const char* const k_dbUsage;

// `fishmodel fit --db DIR --target MASK.png [--method paper|simplex] [--eps E] [--step T] [--iterations N]
//  [--size WxH] -o OUT.glb`: blend weights fitted to a body mask by GPU silhouette XOR counts (cli_fit.cpp).
int runFit(std::span<const std::string_view> args);
extern const char* const k_fitUsage;

// `fishmodel blend --db DIR --weights W.json -o OUT.glb [--morph]`: a blend of given weights, no target (cli_blend.cpp).
int runBlend(std::span<const std::string_view> args);
extern const char* const k_blendUsage;

}  // namespace fish::cli
