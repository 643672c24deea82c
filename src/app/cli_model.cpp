// `fishmodel build` (photo + scribbles -> segmented project -> FishModel -> .glb) and `fishmodel render` (.glb ->
// PNG through gl::ModelRenderer on a headless EGL context).
#include <chrono>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "cli_common.h"
#include "geom/error.h"
#include "geom/model_builder.h"
#include "gl/context.h"
#include "gl/gl.h"
#include "gl/objects.h"
#include "gl/model_renderer.h"
#include "gl/render_target.h"
#include "io/atomic_file.h"
#include "io/model_file.h"
#include "seg/eye_detect.h"
#include "seg/image_io.h"

namespace fish::cli {

namespace fs = std::filesystem;

const char* const k_buildUsage =
    "usage: fishmodel build PHOTO --part NAME=SCRIBBLE.png [--part NAME=SCRIBBLE.png ...] -o MODEL.glb\n"
    "                       [--sections K] [--section-points M] [--spline-points N] [--fin-spline-points [KIND=]N]\n"
    "                       [--section-samples S] [--iterations N] [--depth-profile paper|natural]\n"
    "                       [--fin-thickness PERCENT] [--no-eyes] [--length METRES]\n"
    "\n"
    "Segments the parts as `fishmodel segment` does (same --part rules), then builds the 3D model: least-squares\n"
    "closed B-splines through the part outlines, K elliptical cross-sections along the body axis, a lofted body\n"
    "and fins as thin textured solids (roots on the body surface), eyes found on the photo; saves it as glTF 2.0 binary with every editable parameter (reopen with\n"
    "`fishmodel edit MODEL.glb`).\n"
    "\n"
    "  -o MODEL.glb            written atomically; an existing file is untouched on any failure\n"
    "  --sections K            cross-sections along the body, 2..400 (default 40)\n"
    "  --section-points M      control points per cross-section spline, 4..64 (default 8)\n"
    "  --spline-points N       control points of the body outline spline, 8..256 (default 32)\n"
    "  --fin-spline-points N   control points of each fin outline spline, 6..128 (default 16)\n"
    "  --fin-spline-points KIND=N  the same for one fin kind only (dorsal, adipose, caudal, anal, pelvic,\n"
    "                          pectoral; repeatable); other kinds keep the value above\n"
    "  --section-samples S     samples per cross-section in the loft, 8..256 (default 32)\n"
    "  --iterations N          GrabCut iterations per part, 1..100 (default 5)\n"
    "  --depth-profile P       section depth along the body: paper (default: b = a / 2 everywhere, the paper's\n"
    "                          sections) or natural (thinner towards the tail, as real fish are)\n"
    "  --fin-thickness PERCENT thickness of every fin at its root, percent of the body length, 0.1..10 (default\n"
    "                          1.5); it tapers to 0 at the free rim\n"
    "  --no-eyes               no eyes (by default a dark disc in the head region of the photo becomes an eye on\n"
    "                          both sides)\n"
    "  --length METRES         the fish's length in the .glb's viewer frame (+Y up, snout towards +Z), tail to\n"
    "                          snout, 0.001..100 (default 0.3)\n"
    "\n"
    "Prints {\"vertices\",\"triangles\",\"parts\":[names],\"spline_fit\":{\"mean\",\"max\",\n"
    "\"fins\":{NAME:{\"mean\",\"max\"}}},\"body\":{\"vertices\",\"triangles\"},\"eye\":{\"center\",\"radius\"}|null,\n"
    "\"fin_root_gap\":{\"px\",\"percent\"},\"seconds\"} on stdout: counts over the body, all fin meshes (twins\n"
    "included) and the eyes, spline fit errors in photo pixels (the body's at the top level), the eye in photo\n"
    "pixels, the largest distance from a fin's root curve to the body mesh (px and percent of the body length).\n";

const char* const k_renderUsage =
    "usage: fishmodel render MODEL.glb -o OUT.png [--silhouette] [--body-only] [--size WxH]\n"
    "                        [--view side|front|top|three-quarter]\n"
    "\n"
    "Renders a model with the project's renderer on a headless EGL context (no display needed).\n"
    "\n"
    "  -o OUT.png        written atomically: RGBA (transparent background), or with --silhouette 8-bit grey\n"
    "                    (255 inside, 0 outside, no antialiasing)\n"
    "  --silhouette      binary coverage; fins cut by their masks\n"
    "  --body-only       leave the fins out\n"
    "  --view V          side (default): orthographic in the frame of the photo the model was built from, so a\n"
    "                    side-view silhouette lands pixel for pixel on the photo's masks; front: from the snout\n"
    "                    along the body axis; top: from above; three-quarter: perspective, from the front-side above\n"
    "  --size WxH        output size, 1..16384 each, at most 50 megapixels (default: the photo's); side view: the\n"
    "                    photo frame stretched to it (non-uniformly if need be), other views: the model fitted in it\n"
    "\n"
    "Prints {\"width\",\"height\",\"view\",\"silhouette\",\"body_only\",\"covered_px\",\"seconds\"} on stdout\n"
    "(covered_px: pixels inside the silhouette, or not background, of the written image); the front, top and\n"
    "three-quarter views add \"camera\": {\"eye\",\"target\",\"up\",\"fov_y_degrees\",\"perspective\"} in the\n"
    "model's world frame (photo pixels, y up, the meshes' POSITION frame in the .glb; orthographic views: the\n"
    "visible height is 2 |eye - target| tan(fov_y / 2)).\n";

namespace {

constexpr int kMaxRenderSize = 16384;

bool wantsHelp(std::span<const std::string_view> args) {
  for (std::string_view a : args)
    if (a == "--help" || a == "-h") return true;
  return false;
}

int intOption(std::string_view option, std::string_view v) {
  const std::optional<int> n = parseInt(v);
  if (!n) usage(std::string(option) + " must be a non-negative integer, got '" + std::string(v) + "'");
  return *n;
}

// ---- build ----

struct BuildArgs {
  SegmentationArgs input;
  fs::path out;
  ModelParams params;
  std::optional<double> finThickness;  // percent of the body length, for every fin
};

BuildArgs parseBuild(std::span<const std::string_view> args) {
  BuildArgs a;
  bool haveOut = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
      return args[++i];
    };
    if (arg == "-o" || arg == "--output") {
      a.out = fs::path(std::string(value()));
      haveOut = true;
    } else if (arg == "--sections") {
      a.params.sections = intOption(arg, value());
    } else if (arg == "--section-points") {
      a.params.sectionPoints = intOption(arg, value());
    } else if (arg == "--spline-points") {
      a.params.bodySplinePoints = intOption(arg, value());
    } else if (arg == "--fin-spline-points") {
      const std::string_view v = value();
      if (const std::size_t eq = v.find('='); eq != std::string_view::npos) {
        const std::optional<Part> kind = parsePart(v.substr(0, eq));
        if (!kind || *kind == Part::Body)
          usage("--fin-spline-points KIND=N: '" + std::string(v.substr(0, eq)) + "' is not a fin kind");
        a.params.finKindSplinePoints[static_cast<std::size_t>(partIndex(*kind))] = intOption(arg, v.substr(eq + 1));
      } else {
        a.params.finSplinePoints = intOption(arg, v);
      }
    } else if (arg == "--section-samples") {
      a.params.sectionSamples = intOption(arg, value());
    } else if (arg == "--depth-profile") {
      const std::string_view v = value();
      const std::optional<DepthProfile> p = parseDepthProfile(v);
      if (!p) usage("--depth-profile must be paper or natural, got '" + std::string(v) + "'");
      a.params.depthProfile = *p;
    } else if (arg == "--no-eyes") {
      a.params.eyes = false;
    } else if (arg == "--length") {
      const std::string_view v = value();
      const std::optional<double> len = parseDouble(v);
      if (!len || !(*len >= kMinLengthMetres && *len <= kMaxLengthMetres))
        usage("--length must be a number 0.001..100 (metres, tail to snout), got '" + std::string(v) + "'");
      a.params.lengthMetres = *len;
    } else if (arg == "--fin-thickness") {
      const std::string_view v = value();
      const std::optional<double> t = parseDouble(v);
      if (!t || !(*t >= kMinFinThicknessPercent && *t <= kMaxFinThicknessPercent))
        usage("--fin-thickness must be a number 0.1..10 (percent of the body length), got '" + std::string(v) + "'");
      a.finThickness = *t;
    } else if (!parseSegmentationArg(args, i, a.input)) {
      usage("unknown option '" + std::string(arg) + "'");
    }
  }
  checkSegmentationArgs(a.input);
  if (!haveOut || a.out.empty()) usage("missing -o MODEL.glb");
  checkParams(a.params);  // Usage, naming the parameter out of range
  return a;
}

// ---- render ----

struct RenderArgs {
  fs::path model;
  fs::path out;
  bool silhouette = false;
  bool bodyOnly = false;
  std::optional<glm::ivec2> size;
  std::string viewName = "side";
};

RenderArgs parseRender(std::span<const std::string_view> args) {
  RenderArgs a;
  bool haveOut = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view arg = args[i];
    auto value = [&]() -> std::string_view {
      if (i + 1 >= args.size()) usage(std::string(arg) + " needs a value");
      return args[++i];
    };
    if (arg == "-o" || arg == "--output") {
      a.out = fs::path(std::string(value()));
      haveOut = true;
    } else if (arg == "--silhouette") {
      a.silhouette = true;
    } else if (arg == "--body-only") {
      a.bodyOnly = true;
    } else if (arg == "--size") {
      a.size = parseSizeOption(arg, value(), kMaxRenderSize);
    } else if (arg == "--view") {
      const std::string_view v = value();
      if (v != "side" && v != "front" && v != "top" && v != "three-quarter")
        usage("unknown view '" + std::string(v) + "' (use side, front, top or three-quarter)");
      a.viewName = std::string(v);
    } else if (arg.starts_with("-") && arg != "-") {
      usage("unknown option '" + std::string(arg) + "'");
    } else if (a.model.empty()) {
      a.model = fs::path(std::string(arg));
    } else {
      usage("unexpected argument '" + std::string(arg) + "'");
    }
  }
  if (a.model.empty()) usage("missing MODEL.glb");
  if (!haveOut || a.out.empty()) usage("missing -o OUT.png");
  return a;
}

}  // namespace

nlohmann::json buildCommand(std::span<const std::string_view> args) {
  const auto t0 = std::chrono::steady_clock::now();
  const BuildArgs a = parseBuild(args);
  checkOutputFile(a.out, segmentationInputs(a.input));

  // Every part becomes a photo-size texture of the model: a photo too large for that is refused before any work.
  if (const auto h = seg::peekImageHeader(a.input.photo))
    io::checkModelTextureBudget(h->displayWidth(), h->displayHeight(), a.input.parts.size(), a.input.photo.string());
  Project project = loadSegmentationInput(a.input);
  io::checkModelTextureBudget(project.photo.width, project.photo.height, a.input.parts.size(), a.input.photo.string());
  segmentParts(project, a.input);
  FishModel model = buildModel(project, a.params);
  if (a.finThickness)
    for (FinModel& f : model.fins) f.settings.thicknessPercent = *a.finThickness;
  if (model.params.eyes) model.eye = seg::detectEye(model);
  const MeshData body = bodyMesh(model);
  const std::vector<FinMesh> fins = finMeshes(model);
  io::saveModel(model, body, fins, a.out);

  std::size_t vertices = body.positions.size(), triangles = body.triangleCount();
  for (const FinMesh& f : fins) {
    vertices += f.mesh.positions.size();
    triangles += f.mesh.triangleCount();
  }
  for (const MeshData& e : eyeMeshes(model)) {
    vertices += e.positions.size();
    triangles += e.triangleCount();
  }
  const double gap = maxFinRootGap(body, fins);
  const nlohmann::json eye = model.eye ? nlohmann::json{{"center", {model.eye->center.x, model.eye->center.y}},
                                                        {"radius", model.eye->radius}}
                                       : nlohmann::json(nullptr);
  nlohmann::json names = nlohmann::json::array();
  for (const PartArg& p : a.input.parts) names.push_back(std::string(partName(p.part)));
  nlohmann::json finFits = nlohmann::json::object();
  for (const FinModel& f : model.fins)
    finFits[std::string(partName(f.kind))] = {{"mean", f.fitMeanError}, {"max", f.fitMaxError}};
  const nlohmann::json out = {
      {"vertices", vertices},
      {"triangles", triangles},
      {"parts", names},
      {"spline_fit", {{"mean", model.fitMeanError}, {"max", model.fitMaxError}, {"fins", finFits}}},
      {"body", {{"vertices", body.positions.size()}, {"triangles", body.triangleCount()}}},
      {"eye", eye},
      {"fin_root_gap", {{"px", gap}, {"percent", 100.0 * gap / model.axis.length()}}},
      {"seconds", since(t0)}};
  return out;
}

int runBuild(std::span<const std::string_view> args) {
  if (wantsHelp(args)) {
    std::cout << k_buildUsage;
    return 0;
  }
  printJson(buildCommand(args));
  return 0;
}

nlohmann::json renderCommand(std::span<const std::string_view> args) {
  const auto t0 = std::chrono::steady_clock::now();
  const RenderArgs a = parseRender(args);
  checkOutputFile(a.out, {a.model});
  const FishModel model = io::loadModel(a.model);

  std::unique_ptr<gl::Context> context;
  gl::preferSingleThreadedRasterizer();  // one frame; and no hang where threads cannot be made (RLIMIT_NPROC)
  try {
    context = gl::createHeadlessContext();
  } catch (const Error& e) {
    throw Error(ExitCode::Unavailable, std::string("no headless OpenGL 4.5 context: ") + e.what());
  }

  const glm::ivec2 photo(model.photoWidth, model.photoHeight);
  const glm::ivec2 size = a.size.value_or(photo);
  std::vector<std::uint8_t> png;
  std::size_t covered = 0;
  nlohmann::json camera;  // orbit views: the camera, so another renderer can take the same picture
  {
    gl::ModelRenderer renderer;
    renderer.setModel(model);
    gl::ViewParams view = gl::ViewParams::photoFrame();
    if (a.viewName != "side") {
      const gl::ViewPreset preset = a.viewName == "front" ? gl::ViewPreset::Front
                                    : a.viewName == "top" ? gl::ViewPreset::Top
                                                          : gl::ViewPreset::ThreeQuarter;
      view = renderer.presetView(preset, size, preset == gl::ViewPreset::ThreeQuarter);
      const gl::OrbitCamera& c = view.orbit;
      const glm::vec3 eye = c.target + c.distance * gl::orbitBack(c), up = gl::orbitUp(c);
      camera = {{"eye", {eye.x, eye.y, eye.z}},
                {"target", {c.target.x, c.target.y, c.target.z}},
                {"up", {up.x, up.y, up.z}},
                {"fov_y_degrees", c.fovYDegrees},
                {"perspective", c.perspective}};
    }
    gl::RenderStyle style;
    style.silhouette = a.silhouette;
    style.bodyOnly = a.bodyOnly;
    style.background = {0.0f, 0.0f, 0.0f, 0.0f};
    gl::RenderTarget target = gl::RenderTarget::create(size);
    renderer.render(target, view, style);
    // An out-of-memory or other GL failure must not be written out as a picture.
    if (const GLenum e = glGetError(); e != GL_NO_ERROR)
      throw Error(ExitCode::Software, "rendering failed: " + gl::glEnumName(e));
    if (a.silhouette) {
      const Mask mask = gl::readSilhouette(target);
      covered = mask.area();
      png = seg::encodePng(mask);
    } else {
      const Image image = target.readRgba();  // top row first (ModelRenderer stores it so)
      for (int i = 0; i < image.width * image.height; ++i) covered += image.pixels[std::size_t(i) * 4 + 3] != 0;
      png = seg::encodePng(image);
    }
  }
  io::writeFileAtomic(a.out, png);
  nlohmann::json out = {{"width", size.x},         {"height", size.y},         {"view", a.viewName},
                              {"silhouette", a.silhouette}, {"body_only", a.bodyOnly}, {"covered_px", covered},
                              {"seconds", since(t0)}};
  if (!camera.is_null()) out["camera"] = camera;
  return out;
}

int runRender(std::span<const std::string_view> args) {
  if (wantsHelp(args)) {
    std::cout << k_renderUsage;
    return 0;
  }
  printJson(renderCommand(args));
  return 0;
}

}  // namespace fish::cli
