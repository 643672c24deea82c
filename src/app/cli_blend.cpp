// `fishmodel blend`: a blend of database models with given weights, without a target (the editor's blend preview
// and Export, headless): fish::blend of the chosen models' canonical layouts, saved as a model, or with --morph as
// one mesh with every chosen model a glTF morph target (io::exportMorphTargets).
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/blend.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "io/file_util.h"
#include "io/model_database.h"
#include "io/model_file.h"
#include "io/morph_export.h"

namespace fish::cli {

namespace fs = std::filesystem;

const char* const k_blendUsage =
    "usage: fishmodel blend --db DIR --weights W.json -o OUT.glb [--morph]\n"
    "\n"
    "Blends database models with the given weights (Tamiya & Dobashi's blendshapes), without a target: the same\n"
    "blend as the editor's blend preview and Export.\n"
    "\n"
    "  --weights W.json  a JSON object {NAME: weight, ...}: the chosen models (names from the database) and their\n"
    "                    weights, finite numbers >= 0, not all 0; divided by their sum (an affine blend). A model\n"
    "                    listed with weight 0 is chosen (a morph target) but adds nothing to the blend\n"
    "  -o OUT.glb        written atomically; an existing file is untouched on any failure; an existing -o that is\n"
    "                    not a regular file (a folder, a device, a FIFO) is refused\n"
    "  --morph           write one body mesh with every chosen model as a glTF morph target and the weights as its\n"
    "                    default morph weights (any glTF viewer can play with them; not a fishmodel model file)\n"
    "  --db DIR          the database (see fishmodel db --help; default: the user's database)\n"
    "\n"
    "Frame: the blend is computed in the canonical frame (body lengths, tail to snout; README, Blendshapes) and\n"
    "placed like the model with the largest weight (the first such in name order): its photo size, tail point,\n"
    "body length, facing and tilt; so a weight of 1 on one model gives that model as the blend represents it\n"
    "(resampled to the canonical layout), on its own photo's frame: `fishmodel render OUT.glb --silhouette\n"
    "--body-only` then matches the render of the database model. Fins are re-attached on the blended body.\n"
    "\n"
    "Prints {\"models\":[names],\"weights\":{NAME:w},\"frame\":{\"model\",\"photo\":[W,H],\"head_right\",\n"
    "\"length\",\"tilt_degrees\"},\"fins\":[kinds],\"vertices\",\"triangles\",\"morph\",\"seconds\"} on stdout\n"
    "(weights as used: divided by their sum; fins, vertices and triangles of what was written: with --morph the\n"
    "one body mesh and no fins, else the body and every fin mesh, twins included; frame.length in photo px).\n"
    "\n"
    "Exit status: 64 usage; 65 a weights file that is not a JSON object of finite weights >= 0 naming database\n"
    "models, all 0, or a chosen model that does not load; 66 a missing weights file or database; 73 an output that\n"
    "cannot be written.\n";

namespace {

struct BlendArgs {
  fs::path db, weights, out;
  bool morph = false;
};

BlendArgs parseBlend(std::span<const std::string_view> args) {
  BlendArgs a;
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
    } else if (arg == "--weights") {
      a.weights = fs::path(std::string(value()));
    } else if (arg == "--morph") {
      a.morph = true;
    } else {
      usage(arg.starts_with("-") ? "unknown option '" + std::string(arg) + "'"
                                 : "unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (a.weights.empty()) usage("missing --weights W.json");
  if (a.out.empty()) usage("missing -o OUT.glb");
  if (a.db.empty()) a.db = io::defaultDatabasePath();
  return a;
}

}  // namespace

int runBlend(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") {
      std::cout << k_blendUsage;
      return 0;
    }
  const auto t0 = std::chrono::steady_clock::now();
  const BlendArgs a = parseBlend(args);
  checkOutputFile(a.out, {a.weights});

  // The weights file's syntax first, then the database (its names), then the chosen models: nothing is written
  // before all of them passed.
  const nlohmann::json w = parseWeightsFile(a.weights);
  io::ModelDatabase db(a.db, /*create=*/false);
  std::vector<std::string> names;
  for (const io::ModelEntry& e : db.list()) names.push_back(e.name);
  const NamedWeights chosen = namedWeights(w, names, a.weights);

  std::vector<io::ModelDatabase::LoadedCanonical> loaded;
  for (const std::string& name : chosen.names) {
    for (const io::ModelEntry& e : db.list())
      if (e.name == name && e.broken) throw Error(ExitCode::DataErr, "database model '" + name + "': " + e.error);
    loaded.push_back({name, toCanonical(db.load(name))});
  }
  std::vector<const CanonicalModel*> models;
  for (const auto& l : loaded) models.push_back(&l.model);

  double sum = 0.0;
  for (const double x : chosen.weights) sum += x;
  std::vector<double> used(chosen.weights.size());
  for (std::size_t i = 0; i < used.size(); ++i) used[i] = chosen.weights[i] / sum;
  std::size_t heaviest = 0;  // blend()'s frame rule: the largest weight, the first such
  for (std::size_t i = 1; i < used.size(); ++i)
    if (used[i] > used[heaviest]) heaviest = i;

  const FishModel model = fromCanonical(blend(models, used, /*normalise=*/true));
  const MeshData body = bodyMesh(model);
  std::size_t vertices = body.positions.size(), triangles = body.triangleCount();
  if (a.morph) {
    io::exportMorphTargets(models, chosen.names, used, a.out);
  } else {
    const std::vector<FinMesh> fins = finMeshes(model);
    for (const FinMesh& f : fins) {
      vertices += f.mesh.positions.size();
      triangles += f.mesh.triangleCount();
    }
    checkModel(model);  // Software-level bug guard: never save what the loader would refuse
    io::saveModel(model, body, fins, a.out);
  }

  nlohmann::json weights = nlohmann::json::object(), fins = nlohmann::json::array();
  for (std::size_t i = 0; i < used.size(); ++i) weights[chosen.names[i]] = used[i];
  if (!a.morph)
    for (const FinModel& f : model.fins) fins.push_back(std::string(partName(f.kind)));
  const nlohmann::json out = {
      {"models", chosen.names},
      {"weights", weights},
      {"frame",
       {{"model", chosen.names[heaviest]},
        {"photo", {model.photoWidth, model.photoHeight}},
        {"head_right", model.axis.headRight},
        {"length", model.axis.length()},
        {"tilt_degrees", model.axis.tiltDegrees}}},
      {"fins", fins},
      {"vertices", vertices},
      {"triangles", triangles},
      {"morph", a.morph},
      {"seconds", since(t0)}};
  printJson(out);
  return 0;
}

}  // namespace fish::cli
