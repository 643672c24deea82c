// fishmodel: the editor (no arguments, or `edit PATH`) and the headless subcommands.
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <new>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include <opencv2/core.hpp>

#include "cli.h"
#include "cli_common.h"
#include "editor/editor_main.h"
#include "geom/error.h"
#include "gl/context.h"
#include "io/file_util.h"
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
    "                       pipeline on the sample into ./fishmodel-sample: segment, build fish.glb, render\n"
    "                       preview.png (three-quarter view); prints where each output is as JSON\n"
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
    "Exit status (one line on stderr for each failure):\n"
    "  0 ok                 65 bad input data        69 no display / no OpenGL   71 out of memory or threads\n"
    "  64 usage error       66 missing or unreadable input   70 internal error (a bug)\n"
    "  73 output cannot be created (folder missing or not writable, not a regular file, name too long)\n"
    "  74 I/O error while writing (disk full, file too large for ulimit -f, quota, standard output)\n"
    "  75 busy: a lock on the model database or output folder was not granted in time (try again)\n"
    "A failed command leaves every output as it was before.\n";

// The bundled sample: next to the executable's source tree at build time, or FISHMODEL_SAMPLE_DIR.
fs::path sampleDir() {
  if (const char* env = std::getenv("FISHMODEL_SAMPLE_DIR")) return env;
  return FISHMODEL_SAMPLE_DIR;
}

// A path that must be there to be read: NoInput (66) with one line when it is missing or cannot be looked up
// (a symbolic link loop, a folder on the way that cannot be searched).
void requireInput(const fs::path& path, const std::string& what = {}) {
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0) return;
  const int err = errno;
  const std::string shown = fish::io::displayPath(path) + (what.empty() ? "" : " (" + what + ")");
  throw fish::Error(fish::ExitCode::NoInput,
                    shown + (err == ENOENT ? ": no such file" : ": cannot read: " + std::string(std::strerror(err))));
}

bool present(const fs::path& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

std::string absoluteText(const fs::path& p) {
  std::error_code ec;
  const fs::path a = fs::absolute(p, ec);
  return (ec ? p : a).lexically_normal().string();
}

// No arguments: the editor on the sample, or without a display the whole headless pipeline on it (the same code
// as `segment`, `build` and `render`), outputs in ./fishmodel-sample, one JSON report on stdout.
int runDefault() {
  const fs::path dir = sampleDir();
  const std::string what = "the bundled sample; FISHMODEL_SAMPLE_DIR=" + fish::io::displayPath(dir);
  requireInput(dir / "photo.png", what);
  requireInput(dir / "scribble_body.png", what);
  if (fish::gl::displayAvailable()) return fish::editor::runEditor(dir / "photo.png");

  const fs::path out = "fishmodel-sample";
  std::vector<std::string> parts;
  for (const char* part : {"body", "dorsal", "adipose", "caudal", "anal", "pelvic", "pectoral"}) {
    const fs::path s = dir / (std::string("scribble_") + part + ".png");
    if (present(s)) {
      parts.push_back("--part");
      parts.push_back(std::string(part) + "=" + s.string());
    }
  }
  auto run = [](const std::vector<std::string>& owned, nlohmann::json (*command)(std::span<const std::string_view>)) {
    const std::vector<std::string_view> args(owned.begin(), owned.end());
    return command(args);
  };
  std::vector<std::string> seg = {(dir / "photo.png").string()};
  seg.insert(seg.end(), parts.begin(), parts.end());
  std::vector<std::string> build = seg;
  seg.insert(seg.end(), {"-o", out.string()});
  const nlohmann::json segment = run(seg, fish::cli::segmentCommand);
  const fs::path model = out / "fish.glb", preview = out / "preview.png";
  build.insert(build.end(), {"-o", model.string()});
  const nlohmann::json built = run(build, fish::cli::buildCommand);
  const nlohmann::json rendered =
      run({model.string(), "-o", preview.string(), "--view", "three-quarter"}, fish::cli::renderCommand);

  nlohmann::json masks = nlohmann::json::array(), textures = nlohmann::json::array();
  for (const nlohmann::json& p : segment["parts"]) {
    const std::string name = p["name"].get<std::string>();
    masks.push_back(absoluteText(out / (name + "_mask.png")));
    textures.push_back(absoluteText(out / (name + "_texture.png")));
  }
  fish::cli::printJson({{"folder", absoluteText(out)},
                        {"outputs",
                         {{"masks", masks},
                          {"textures", textures},
                          {"contours", absoluteText(out / "contours.json")},
                          {"model", absoluteText(model)},
                          {"preview", absoluteText(preview)}}},
                        {"segment", segment},
                        {"build", built},
                        {"render", rendered}});
  return 0;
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
    requireInput(fs::path(std::string(rest[0])));
    if (!fish::gl::displayAvailable()) {
      // Headless: still report a broken input as such (the editor would show the same error in its status bar).
      checkEditInput(fs::path(std::string(rest[0])));
      throw fish::Error(fish::ExitCode::Unavailable, "no display: the editor needs X11 or Wayland (DISPLAY is unset or unusable)");
    }
    return fish::editor::runEditor(fs::path(std::string(rest[0])));
  }
  throw fish::Error(fish::ExitCode::Usage, "unknown command '" + std::string(cmd) + "' (see fishmodel --help)");
}

// The message of an exception as one line (OpenCV's end in a newline; a path may hold one).
std::string oneLine(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

int fail(fish::ExitCode code, const std::string& message) {
  std::cerr << "fishmodel: " << oneLine(message) << "\n";
  if (code == fish::ExitCode::Usage) std::cerr << "Try 'fishmodel --help'.\n";
  return static_cast<int>(code);
}

int runGuarded(const std::vector<std::string_view>& args) {
  using fish::ExitCode;
  try {
    return dispatch(args);
  } catch (const fish::Error& e) {
    return fail(e.code(), e.what());
  } catch (const std::bad_alloc&) {
    return fail(ExitCode::OsErr, "out of memory");
  } catch (const cv::Exception& e) {
    if (e.code == cv::Error::StsNoMem) return fail(ExitCode::OsErr, "out of memory (OpenCV: " + e.err + ")");
    return fail(ExitCode::Software, "internal error: OpenCV: " + e.err + " in " + e.func);
  } catch (const std::system_error& e) {
    // Thread creation (EAGAIN: RLIMIT_NPROC, no memory for a stack) and other refusals of the system; a
    // filesystem_error is one too (every boundary call uses the error_code form, so this is a last resort).
    const std::error_code& c = e.code();
    if (c == std::errc::resource_unavailable_try_again)
      return fail(ExitCode::OsErr, "cannot start a thread: " + c.message());
    if (c == std::errc::not_enough_memory) return fail(ExitCode::OsErr, "out of memory");
    return fail(ExitCode::OsErr, std::string("system error: ") + e.what());
  } catch (const std::exception& e) {
    // oneTBB (OpenCV's thread pool) reports a thread it could not start as a runtime_error naming pthread_create.
    const std::string what = e.what();
    if (what.find("pthread_create") != std::string::npos)
      return fail(ExitCode::OsErr, "cannot start a thread: " + what);
    return fail(ExitCode::Software, "internal error: " + what);
  }
}

// Whatever went to stdout must have arrived: a full disk or a closed pipe behind it is an I/O error (74), not a
// success with the report lost.
int checkStdout(int status) {
  errno = 0;
  std::cout.flush();
  bool bad = !std::cout.good();
  if (std::fflush(stdout) != 0 || std::ferror(stdout)) bad = true;
  int err = fish::cli::stdoutWriteErrno() ? fish::cli::stdoutWriteErrno() : errno;
  if (!bad && ::close(STDOUT_FILENO) != 0 && errno != EBADF && errno != EINTR) {
    bad = true;
    err = errno;
  }
  if (!bad) return status;
  std::cerr << "fishmodel: cannot write to standard output: " << (err ? std::strerror(err) : "write error") << "\n";
  return status == 0 ? static_cast<int>(fish::ExitCode::IoErr) : status;
}

}  // namespace

int main(int argc, char** argv) {
  // Under `ulimit -f` a write past the limit fails with EFBIG (reported, temporaries removed) instead of killing
  // the process with SIGXFSZ midway.
  ::signal(SIGXFSZ, SIG_IGN);
  const std::vector<std::string_view> args(argv + 1, argv + argc);
  return checkStdout(runGuarded(args));
}
