// `fishmodel fit`: blend weights of the database models fitted to a body mask by rendering silhouettes on the GPU
// and counting XOR pixels (gl::fitBodyBlend), saved as a model placed in the target's frame.
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <glm/common.hpp>
#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/blend.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "gl/context.h"
#include "gl/silhouette_evaluator.h"
#include "io/file_util.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "seg/image_io.h"

namespace fish::cli {

namespace fs = std::filesystem;

const char* const k_fitUsage =
    "usage: fishmodel fit --db DIR --target MASK.png -o OUT.glb [--method paper|simplex] [--eps E] [--step T]\n"
    "                     [--iterations N] [--size WxH] [--weights START.json] [--no-tilt]\n"
    "\n"
    "Fits blend weights of the database models so that the blended body's side-view silhouette matches a body mask\n"
    "(Tamiya & Dobashi): E(w) = XOR pixel count of the rendered silhouette (its bounding box mapped onto the mask's)\n"
    "against the mask, rendered on a headless EGL context. The database needs at least 2 models (exit 65): with one\n"
    "there is nothing to fit.\n"
    "\n"
    "  --target MASK.png  8-bit body mask, 255 inside (e.g. segment's body_mask.png); neither empty nor all inside\n"
    "  -o OUT.glb         the blend (weights < 0 clipped to 0, renormalised), placed in the mask's frame: `fishmodel\n"
    "                     render OUT.glb --silhouette --body-only` draws the fitted silhouette at the mask's size\n"
    "                     (with --size WxH, the fit's size); written atomically, untouched on any failure\n"
    "  --method M         simplex (default): weights on the simplex, directional differences, line search,\n"
    "                     coarse-to-fine probe, then the frame tilt jointly with the weights (|tilt| <= 20 degrees);\n"
    "                     paper: central differences + fixed-step gradient descent, axis horizontal\n"
    "  --no-tilt          simplex: keep the axis horizontal (weights only)\n"
    "  --eps E            paper: difference step (default 0.001), > 0\n"
    "  --step T           paper: gradient step (default 0.00002), > 0\n"
    "  --iterations N     iterations (default paper 315, simplex 60); 0 returns the starting weights (the baseline)\n"
    "  --size WxH         resample the mask to WxH before fitting (the paper: 341x213); 1..16384 each\n"
    "  --weights FILE     starting weights, a JSON object {NAME: w}; finite, >= 0, not all 0; missing names 0\n"
    "                     (default: uniform)\n"
    "  --db DIR           the database (see fishmodel db --help)\n"
    "\n"
    "Prints {\"method\",\"weights\":{NAME:w},\"iterations\",\"evaluations\",\"error\":[E per iteration, E(w0)\n"
    "first],\"iou\",\"seconds\",\"head_right\",\"tilt_degrees\",\"size\":[W,H],\"total_seconds\"} on stdout\n"
    "(seconds: the optimisation; tilt_degrees: the fitted axis tilt, positive = snout lower, 0 for paper).\n";

namespace {

constexpr int kMaxFitSize = 16384;

double doubleOption(std::string_view option, std::string_view v) {
  double d = 0.0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), d);
  if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(d))
    usage(std::string(option) + " must be a number, got '" + std::string(v) + "'");
  return d;
}

struct FitArgs {
  fs::path db, target, out, weights;
  gl::BodyFitOptions options;
  std::optional<glm::ivec2> size;
};

FitArgs parseFit(std::span<const std::string_view> args) {
  FitArgs a;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
      return args[++i];
    };
    if (arg == "-o" || arg == "--output") {
      a.out = fs::path(std::string(value()));
    } else if (arg == "--db") {
      a.db = fs::path(std::string(value()));
    } else if (arg == "--target") {
      a.target = fs::path(std::string(value()));
    } else if (arg == "--weights") {
      a.weights = fs::path(std::string(value()));
    } else if (arg == "--method") {
      const std::string_view m = value();
      if (m != gl::kPaperMethod && m != gl::kSimplexMethod)
        usage("unknown method '" + std::string(m) + "' (use paper or simplex)");
      a.options.method = std::string(m);
    } else if (arg == "--eps") {
      a.options.eps = doubleOption(arg, value());
      if (!(a.options.eps > 0.0)) usage("--eps must be > 0");
    } else if (arg == "--step") {
      a.options.step = doubleOption(arg, value());
      if (!(a.options.step > 0.0)) usage("--step must be > 0");
    } else if (arg == "--iterations") {
      const std::string_view v = value();
      const std::optional<int> n = parseInt(v);
      if (!n || *n > 1000000) usage("--iterations must be an integer from 0 to 1000000, got '" + std::string(v) + "'");
      a.options.iterations = *n;
    } else if (arg == "--size") {
      a.size = parseSizeOption(arg, value(), kMaxFitSize);
    } else if (arg == "--no-tilt") {
      a.options.jointTilt = false;
    } else {
      usage(arg.starts_with("-") ? "unknown option '" + std::string(arg) + "'"
                                 : "unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (a.target.empty()) usage("missing --target MASK.png");
  if (a.out.empty()) usage("missing -o OUT.glb");
  if (a.db.empty()) a.db = io::defaultDatabasePath();
  return a;
}

// Box-filtered resample: a destination pixel is inside when at least half of its 4 x 4 sample points (nearest
// source pixel each) are.
std::vector<double> loadStartWeights(const fs::path& file, const std::vector<std::string>& names) {
  const std::string text = io::readFileLimited(file, 1 << 20);
  nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_object())
    throw Error(ExitCode::DataErr, io::displayPath(file) + ": start weights must be a JSON object {NAME: weight}");
  std::vector<double> w(names.size(), 0.0);
  for (auto it = j.begin(); it != j.end(); ++it) {
    std::size_t k = 0;
    while (k < names.size() && names[k] != it.key()) ++k;
    if (k == names.size())
      throw Error(ExitCode::DataErr, io::displayPath(file) + ": no model '" + it.key() + "' in the database");
    // nlohmann parses NaN/Infinity as errors and numbers too large for a double as infinity: all refused here.
    if (!it.value().is_number() || !std::isfinite(it.value().get<double>()) || it.value().get<double>() < 0.0)
      throw Error(ExitCode::DataErr, io::displayPath(file) + ": weight of '" + it.key() +
                                         "' must be a finite number >= 0");
    w[k] = it.value().get<double>();
  }
  double sum = 0.0;
  for (double v : w) sum += v;
  if (!(sum > 0.0)) throw Error(ExitCode::DataErr, io::displayPath(file) + ": start weights are all 0");
  return w;
}

}  // namespace

int runFit(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_fitUsage;
      return 0;
    }
  const auto t0 = std::chrono::steady_clock::now();
  FitArgs a = parseFit(args);
  checkOutputFile(a.out, {a.target, a.weights});

  // Inputs before any GL work, so bad ones fail fast.
  const Mask original = seg::loadMask(a.target);
  const std::size_t area = original.area();
  if (area == 0) throw Error(ExitCode::DataErr, io::displayPath(a.target) + ": target mask is empty (no inside pixel)");
  if (area == original.data.size())
    throw Error(ExitCode::DataErr, io::displayPath(a.target) +
                                       ": target mask is all inside (no outline to fit; is it inverted?)");
  const Mask target = a.size ? resampleMask(original, a.size->x, a.size->y) : original;
  if (target.area() == 0 || target.area() == target.data.size())
    throw Error(ExitCode::DataErr, io::displayPath(a.target) + ": target mask is " +
                                       (target.area() == 0 ? "empty" : "all inside") + " after resampling to --size");

  io::ModelDatabase db(a.db, /*create=*/false);
  for (const io::ModelEntry& e : db.list())
    if (e.broken) throw Error(ExitCode::DataErr, "database model '" + e.name + "': " + e.error);
  const std::vector<io::ModelDatabase::LoadedCanonical> loaded = db.loadAllCanonical();
  if (loaded.empty()) throw Error(ExitCode::DataErr, "database " + io::displayPath(db.folder()) + " has no models");
  if (loaded.size() < 2)
    throw Error(ExitCode::DataErr, "database " + io::displayPath(db.folder()) +
                                       " has one model: fitting blend weights needs at least 2");
  std::vector<const CanonicalModel*> models;
  std::vector<std::string> names;
  for (const auto& m : loaded) {
    models.push_back(&m.model);
    names.push_back(m.name);
  }
  if (!a.weights.empty()) a.options.start = loadStartWeights(a.weights, names);

  std::unique_ptr<gl::Context> context;
  // This process draws nothing but ~80-triangle silhouettes into one R8 framebuffer (at --size, or the mask's size).
  gl::preferSingleThreadedRasterizer();
  try {
    context = gl::createHeadlessContext();
  } catch (const Error& e) {
    throw Error(ExitCode::Unavailable, std::string("no headless OpenGL 4.5 context: ") + e.what());
  }
  const gl::BodyFitResult r = gl::fitBodyBlend(models, target, a.options);

  // Placement in the original mask's frame: the fit's box scaled back (exact when --size is not given).
  const RasterBox fitBox = maskBox(target);
  const double fx = double(original.width) / target.width, fy = double(original.height) / target.height;
  const RasterBox box{fitBox.x0 * fx, fitBox.y0 * fy, fitBox.x1 * fx, fitBox.y1 * fy};
  const FishModel model =
      placeBlendInBox(models, r.weights, r.headRight, r.tiltDegrees, box, original.width, original.height);
  checkModel(model);  // Software-level bug guard: never save what the loader would refuse
  io::saveModel(model, a.out);

  nlohmann::json weights = nlohmann::json::object();
  for (std::size_t i = 0; i < names.size(); ++i) weights[names[i]] = r.weights[i];
  const nlohmann::json out = {{"method", r.method},       {"weights", weights},
                              {"iterations", r.iterations}, {"evaluations", r.evaluations},
                              {"error", r.errors},         {"iou", r.iou},
                              {"seconds", r.seconds},      {"head_right", r.headRight},
                              {"tilt_degrees", r.tiltDegrees},
                              {"size", {target.width, target.height}}, {"total_seconds", since(t0)}};
  printJson(out);
  return 0;
}

}  // namespace fish::cli
