// `fishmodel fit`: blend weights and placement of the database models fitted to a body mask by rendering
// silhouettes on the GPU and counting XOR pixels (fish::fitBlendToMask with gl::GpuSilhouetteObjective), saved as a
// model placed in the target's frame (fish::placeBlend).
#include <unistd.h>

#include <algorithm>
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
#include "geom/fit.h"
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
    "usage: fishmodel fit --db DIR --target MASK.png -o OUT.glb [--method paper|simplex] [--head left|right|auto]\n"
    "                     [--caudal CAUDAL_MASK.png] [--models A,B,...] [--top-k K] [--eps E] [--step T]\n"
    "                     [--iterations N] [--size WxH] [--weights START.json] [--no-tilt] [--evaluator gpu|cpu]\n"
    "\n"
    "Fits blend weights of the database models, and where the blend sits, so that the blended body's side-view\n"
    "silhouette matches a body mask (Tamiya & Dobashi): E = XOR pixel count of the rendered silhouette against the\n"
    "mask, rendered on a headless EGL context. The placement is a similarity (position, rotation, one scale) plus a\n"
    "height scale, started from the mask's moments (centroid, principal axis, area) and fitted with the weights.\n"
    "At least 2 models must take part (exit 65 for a database of one).\n"
    "\n"
    "  --target MASK.png  8-bit body mask, 255 inside (e.g. segment's body_mask.png); neither empty nor all inside\n"
    "  -o OUT.glb         the fitted blend with the fitted placement in the mask's frame: `fishmodel render OUT.glb\n"
    "                     --silhouette --body-only` draws the fitted silhouette at the mask's size (and with --size\n"
    "                     WxH at that size); written atomically, untouched on any failure\n"
    "  --method M         simplex (default): weights on the simplex, directional differences, line search,\n"
    "                     coarse-to-fine probe, alternating with the placement; paper: the paper's central\n"
    "                     differences + fixed-step gradient descent (along the simplex), then the placement\n"
    "  --head H           which way the fish faces: left, right, or auto (default): the end away from the caudal\n"
    "                     fin (--caudal, or segment's caudal_mask.png beside a target named body_mask.png); without\n"
    "                     one, both facings fitted and the lower E kept\n"
    "  --caudal MASK.png  the caudal fin's mask in the target's frame (segment's caudal_mask.png): tells the facing\n"
    "  --models A,B,...   fit among these database models only (at least 2, each in the database; default all)\n"
    "  --top-k K          with more than K models, fit the K best alone (E of each after alignment); 2..1000,\n"
    "                     default 12\n"
    "  --no-tilt          keep the body axis horizontal (the rest of the placement is still fitted)\n"
    "  --evaluator V      gpu (default): silhouettes drawn on a headless EGL context (the paper's renderer), 32 per\n"
    "                     draw; cpu: the same E by a scanline count on the CPU (the tests' oracle; no GL needed,\n"
    "                     and faster than a software GL renderer)\n"
    "  --eps E            paper: difference step (default 0.001), > 0\n"
    "  --step T           paper: gradient step (default 0.00002), > 0\n"
    "  --iterations N     iterations (default paper 315, simplex 60); 0 keeps the starting weights and fits only\n"
    "                     the placement (the baseline)\n"
    "  --size WxH         resample the mask to WxH before fitting (the paper: 341x213); 1..16384 each\n"
    "  --weights FILE     starting weights, a JSON object {NAME: w}; finite, >= 0, not all 0 on the fitted models;\n"
    "                     missing names 0 (default: uniform)\n"
    "  --db DIR           the database (see fishmodel db --help)\n"
    "\n"
    "Prints {\"method\",\"weights\":{NAME:w},\"fitted\":[NAME],\"iterations\",\"evaluations\",\"error\":[E per\n"
    "iteration, E(w0) first],\"iou\",\"seconds\",\"head_right\",\"facing\":{\"left\":E,\"right\":E},\n"
    "\"facing_source\",[\"caudal_mask\"],\"tilt_degrees\",\"placement\":{\"tail\":[x,y],\"length\",\"height_scale\"},\n"
    "\"evaluator\",\"size\":[W,H],\"total_seconds\"} on stdout (seconds: the fit; facing: the final E of each facing\n"
    "fitted; facing_source: head (--head), caudal (the caudal mask, named in caudal_mask) or error (both facings\n"
    "fitted, the lower E kept); tilt_degrees: the fitted axis tilt, "
    "positive = snout lower; placement: in the mask's photo pixels).\n";

namespace {

constexpr int kMaxFitSize = 16384;

double doubleOption(std::string_view option, std::string_view v) {
  const std::optional<double> d = parseDouble(v);
  if (!d) usage(std::string(option) + " must be a number, got '" + std::string(v) + "'");
  return *d;
}

struct FitArgs {
  fs::path db, target, out, weights;
  BlendFitOptions options;
  std::optional<glm::ivec2> size;
  std::vector<std::string> models;  // --models
  fs::path caudal;                  // --caudal
  bool cpu = false;                 // --evaluator cpu
};

// --models A,B,...: at least 2 distinct non-empty names.
std::vector<std::string> parseModelList(std::string_view v) {
  std::vector<std::string> names;
  std::size_t at = 0;
  for (;;) {
    const std::size_t comma = v.find(',', at);
    const std::string_view name = v.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at);
    if (name.empty()) usage("--models: an empty model name in '" + std::string(v) + "'");
    if (std::find(names.begin(), names.end(), name) != names.end())
      usage("--models: '" + std::string(name) + "' named twice");
    names.emplace_back(name);
    if (comma == std::string_view::npos) break;
    at = comma + 1;
  }
  if (names.size() < 2) usage("--models needs at least 2 models to blend, got " + std::to_string(names.size()));
  return names;
}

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
      const std::optional<FitMethod> method = parseFitMethod(m);
      if (!method) usage("unknown method '" + std::string(m) + "' (use paper or simplex)");
      a.options.method = *method;
    } else if (arg == "--head") {
      const std::string_view h = value();
      const std::optional<Facing> facing = parseFacing(h);
      if (!facing) usage("--head must be left, right or auto, got '" + std::string(h) + "'");
      a.options.facing = *facing;
    } else if (arg == "--caudal") {
      a.caudal = fs::path(std::string(value()));
    } else if (arg == "--models") {
      a.models = parseModelList(value());
    } else if (arg == "--top-k") {
      const std::string_view v = value();
      const std::optional<int> k = parseInt(v);
      if (!k || *k < 2 || *k > kMaxTopK)
        usage("--top-k must be an integer from 2 to " + std::to_string(kMaxTopK) + ", got '" + std::string(v) + "'");
      a.options.topK = *k;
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
    } else if (arg == "--evaluator") {
      const std::string_view v = value();
      if (v != "gpu" && v != "cpu") usage("--evaluator must be gpu or cpu, got '" + std::string(v) + "'");
      a.cpu = v == "cpu";
    } else if (arg == "--no-tilt") {
      a.options.fitTilt = false;
    } else {
      usage(arg.starts_with("-") ? "unknown option '" + std::string(arg) + "'"
                                 : "unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (a.target.empty()) usage("missing --target MASK.png");
  if (a.out.empty()) usage("missing -o OUT.glb");
  if (a.db.empty()) a.db = io::defaultDatabasePath();
  if (!a.caudal.empty() && a.options.facing != Facing::Auto)
    usage("--caudal tells the facing, and so does --head " + std::string(facingName(a.options.facing)) +
          ": give one of them");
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

// The facing when --head is auto: from the caudal fin's mask (--caudal, which must be usable, or segment's
// caudal_mask.png beside a target named body_mask.png, used when it is), else left to the fit (both facings, the
// lower E). Sets a.options.facing and returns the mask it came from.
std::optional<fs::path> resolveFacing(FitArgs& a, const Mask& target) {
  if (a.options.facing != Facing::Auto) return std::nullopt;
  if (!a.caudal.empty()) {
    const Mask caudal = seg::loadMask(a.caudal);
    if (caudal.width != target.width || caudal.height != target.height)
      throw Error(ExitCode::DataErr, io::displayPath(a.caudal) + ": caudal mask is " + std::to_string(caudal.width) +
                                         "x" + std::to_string(caudal.height) + " but the target is " +
                                         std::to_string(target.width) + "x" + std::to_string(target.height));
    const std::optional<Facing> f = facingFromCaudal(target, caudal);
    if (!f)
      throw Error(ExitCode::DataErr, io::displayPath(a.caudal) +
                                         ": caudal mask is empty or centred on the body (it shows no facing)");
    a.options.facing = *f;
    return a.caudal;
  }
  if (a.target.filename() != "body_mask.png") return std::nullopt;
  const fs::path beside = a.target.parent_path() / "caudal_mask.png";
  std::error_code ec;
  if (!fs::is_regular_file(beside, ec)) return std::nullopt;
  try {
    const std::optional<Facing> f = facingFromCaudal(target, seg::loadMask(beside));
    if (!f) return std::nullopt;
    a.options.facing = *f;
    return beside;
  } catch (const Error&) {
    return std::nullopt;  // not usable (unreadable, not a mask): the facing is fitted instead, as without one
  }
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
  checkOutputFile(a.out, {a.target, a.weights, a.caudal});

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

  const std::optional<fs::path> caudalUsed = resolveFacing(a, original);
  const std::string facingSource = caudalUsed ? "caudal" : a.options.facing == Facing::Auto ? "error" : "head";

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
  for (const std::string& name : a.models) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end())
      throw Error(ExitCode::DataErr, "--models: no model '" + name + "' in the database " +
                                         io::displayPath(db.folder()));
    a.options.chosen.push_back(static_cast<std::size_t>(it - names.begin()));
  }
  if (!a.weights.empty()) a.options.start = loadStartWeights(a.weights, names);
  a.options.photoSize = {original.width, original.height};

  std::unique_ptr<gl::Context> context;
  std::unique_ptr<SilhouetteObjective> objective;
  if (a.cpu) {
    objective = std::make_unique<CpuSilhouetteObjective>(target);
  } else {
    // This process draws nothing but small silhouettes into small framebuffers (at --size, or the mask's size).
    gl::preferSingleThreadedRasterizer();
    try {
      context = gl::createHeadlessContext();
    } catch (const Error& e) {
      throw Error(ExitCode::Unavailable, std::string("no headless OpenGL 4.5 context: ") + e.what());
    }
    objective = std::make_unique<gl::GpuSilhouetteObjective>(target);
  }
  const BlendFitResult r = fitBlendToMask(models, *objective, a.options);
  objective.reset();  // its GL objects go while the context is current

  // The placement is in the original mask's frame already (photoSize): the saved model is the fitted one.
  const FishModel model = placeBlend(models, r.weights, r.placement, original.width, original.height);
  checkModel(model);  // Software-level bug guard: never save what the loader would refuse
  io::saveModel(model, a.out);

  nlohmann::json weights = nlohmann::json::object(), facing = nlohmann::json::object(),
                 fitted = nlohmann::json::array();
  for (std::size_t i = 0; i < names.size(); ++i) weights[names[i]] = r.weights[i];
  for (const std::size_t i : r.fitted) fitted.push_back(names[i]);
  if (r.errorLeft) facing["left"] = *r.errorLeft;
  if (r.errorRight) facing["right"] = *r.errorRight;
  const nlohmann::json placement = {{"tail", {r.placement.tail.x - 0.5, r.placement.tail.y - 0.5}},
                                    {"length", r.placement.length},
                                    {"height_scale", r.placement.heightScale}};
  nlohmann::json out = {{"method", fitMethodName(r.method)},
                              {"weights", weights},
                              {"fitted", fitted},
                              {"iterations", r.iterations},
                              {"evaluations", r.evaluations},
                              {"error", r.errors},
                              {"iou", r.iou},
                              {"seconds", r.seconds},
                              {"head_right", r.headRight},
                              {"facing", facing},
                              {"facing_source", facingSource},
                              {"tilt_degrees", r.placement.tiltDegrees},
                              {"placement", placement},
                              {"evaluator", a.cpu ? "cpu" : "gpu"},
                              {"size", {target.width, target.height}},
                              {"total_seconds", since(t0)}};
  if (caudalUsed) out["caudal_mask"] = io::displayPath(*caudalUsed);
  printJson(out);
  return 0;
}

}  // namespace fish::cli
