// Prints the headless GL context's renderer, version and GLSL version, and whether a display is reachable.
#include <cstdio>

#include "geom/error.h"
#include "gl/context.h"
#include "gl/gl.h"

int main() {
  try {
    const auto context = fish::gl::createHeadlessContext();
    std::printf("headless: %s\n", context->description().c_str());
    std::printf("GLSL: %s\n", reinterpret_cast<const char*>(glGetString(GL_SHADING_LANGUAGE_VERSION)));
  } catch (const fish::Error& e) {
    std::fprintf(stderr, "gl_info: %s\n", e.what());
    return e.exitStatus();
  }
  std::printf("display available: %s\n", fish::gl::displayAvailable() ? "yes" : "no");
  return 0;
}
