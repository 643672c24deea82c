// fishmodel: the editor (no arguments, or `edit PATH`) and the headless subcommands.
#include <filesystem>
#include <iostream>
#include <string>
#include <string_view>
#include <vector>

#include "cli.h"
#include "editor/editor_main.h"
#include "geom/error.h"
#include "gl/context.h"
#include "io/model_file.h"
#include "io/project_file.h"
#include "seg/image_io.h"

namespace fs = std::filesystem;

namespace {

const char* const k_usage =
    "usage: fishmodel [COMMAND] [ARGS]\n"
    "\n"
    "An interactive fish-shape modeler (after Tamiya & Dobashi, \"An Interactive System for Modeling Fish\n"
    "Shapes\"): paint strokes on a side-view photo, segment the body and fins with GrabCut, build a 3D fish.\n"
    "\n"
    "  (no command)         open the editor on the bundled sample photo; without a display, run the headless\n"
    "                       segmentation on the sample into ./fishmodel-sample\n"
    "  edit PHOTO|PROJECT|MODEL  open the editor on a photo, a .fishproj project or a .glb model\n"
    "  segment ...          segment parts headless (fishmodel segment --help)\n"
    "  build ...            segment and build the 3D model into a .glb (fishmodel build --help)\n"
    "  render ...           render a .glb model to a PNG headless (fishmodel render --help)\n"
    "  db add|list|remove|rename ...  the model database (fishmodel db --help)\n"
    "  fit ...              fit blend weights of the database to a body mask (fishmodel fit --help)\n"
    "  blend ...            blend database models with given weights, no target (fishmodel blend --help)\n"
    "\n"
    "  --help, -h           this text\n"
    "  --version            print the version\n"
    "\n"
    "Exit status: 0 ok, 64 usage, 65 bad input data, 66 missing input, 69 no display, 73 cannot write output.\n";

// The bundled sample: next to the executable's source tree at build time, or FISHMODEL_SAMPLE_DIR.
fs::path sampleDir() {
  if (const char* env = std::getenv("FISHMODEL_SAMPLE_DIR")) return env;
  return FISHMODEL_SAMPLE_DIR;
}

int runDefault() {
  const fs::path dir = sampleDir();
  if (fish::gl::displayAvailable()) return fish::editor::runEditor(dir / "photo.png");
  std::cerr << "fishmodel: no display; running the headless pipeline on the bundled sample into ./fishmodel-sample\n";
  std::vector<std::string> owned = {(dir / "photo.png").string()};
  for (const char* part : {"body", "dorsal", "adipose", "caudal", "anal", "pelvic", "pectoral"}) {
    const fs::path s = dir / (std::string("scribble_") + part + ".png");
    if (fs::exists(s)) {
      owned.push_back("--part");
      owned.push_back(std::string(part) + "=" + s.string());
    }
  }
  owned.push_back("-o");
  owned.push_back("fishmodel-sample");
  const std::vector<std::string_view> args(owned.begin(), owned.end());
  return fish::cli::runSegment(args);
}

// Loads what `edit` would open, as the editor does by extension; throws the loader's fish::Error.
void checkEditInput(const fs::path& path) {
  if (path.extension() == ".fishproj")
    (void)fish::io::loadProject(path);
  else if (path.extension() == ".glb")
    (void)fish::io::loadModel(path);
  else
    (void)fish::seg::loadPhoto(path);
}

int dispatch(const std::vector<std::string_view>& args) {
  if (args.empty()) return runDefault();
  const std::string_view cmd = args[0];
  const std::span<const std::string_view> rest(args.data() + 1, args.size() - 1);
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::cout << k_usage;
    return 0;
  }
  if (cmd == "--version") {
    std::cout << "fishmodel " << FISHMODEL_VERSION << "\n";
    return 0;
  }
  if (cmd == "segment") return fish::cli::runSegment(rest);
  if (cmd == "build") return fish::cli::runBuild(rest);
  if (cmd == "render") return fish::cli::runRender(rest);
  if (cmd == "db") return fish::cli::runDb(rest);
  if (cmd == "fit") return fish::cli::runFit(rest);
  if (cmd == "blend") return fish::cli::runBlend(rest);
  if (cmd == "edit") {
    if (!rest.empty() && (rest[0] == "--help" || rest[0] == "-h")) {
      std::cout << "usage: fishmodel edit PHOTO|PROJECT.fishproj|MODEL.glb\n\nOpens the editor (needs a display). "
                   "Without one the input is still\nloaded and checked: a file that does not open exits 65 or 66 "
                   "with its message, any other 69.\n";
      return 0;
    }
    if (rest.size() != 1) throw fish::Error(fish::ExitCode::Usage, "edit takes one PHOTO or PROJECT argument");
    if (!fs::exists(fs::path(std::string(rest[0]))))
      throw fish::Error(fish::ExitCode::NoInput, std::string(rest[0]) + ": no such file");
    if (!fish::gl::displayAvailable()) {
      // Headless: still report a broken input as such (the editor would show the same error in its status bar).
      checkEditInput(fs::path(std::string(rest[0])));
      throw fish::Error(fish::ExitCode::Unavailable, "no display: the editor needs X11 or Wayland (DISPLAY is unset or unusable)");
    }
    return fish::editor::runEditor(fs::path(std::string(rest[0])));
  }
  throw fish::Error(fish::ExitCode::Usage, "unknown command '" + std::string(cmd) + "' (see fishmodel --help)");
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  try {
    return dispatch(args);
  } catch (const fish::Error& e) {
    std::cerr << "fishmodel: " << e.what() << "\n";
    if (e.code() == fish::ExitCode::Usage) std::cerr << "Try 'fishmodel --help'.\n";
    return e.exitStatus();
  } catch (const std::bad_alloc&) {
    std::cerr << "fishmodel: out of memory\n";
    return static_cast<int>(fish::ExitCode::Software);
  } catch (const std::exception& e) {
    std::cerr << "fishmodel: internal error: " << e.what() << "\n";
    return static_cast<int>(fish::ExitCode::Software);
  }
}
