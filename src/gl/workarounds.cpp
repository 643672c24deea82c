#include "gl/workarounds.h"

#include <algorithm>
#include <cassert>
#include <cstdlib>

namespace fish::gl {

namespace {

struct Workaround {
  std::string_view name;
  std::string_view why;
};

constexpr Workaround k_workarounds[] = {
    {"mesa-egl-terminate-leaks",
     "Mesa 22.3 (Debian bookworm, llvmpipe) leaks a few hundred bytes on every eglTerminate + eglInitialize "
     "cycle of the surfaceless display (LeakSanitizer reports it against the unloaded driver); keep the display "
     "initialised until the process exits instead of terminating it with the last context."},
};

}  // namespace

bool workaroundEnabled(std::string_view name) {
  assert(std::any_of(std::begin(k_workarounds), std::end(k_workarounds),
                     [&](const Workaround& w) { return w.name == name; }) &&
         "unknown workaround name");
  const char* disabled = std::getenv("FISHMODEL_GL_DISABLE_WORKAROUNDS");
  if (disabled == nullptr) return true;
  std::string_view list(disabled);
  for (std::size_t pos = 0; pos <= list.size();) {
    std::size_t end = list.find(',', pos);
    if (end == std::string_view::npos) end = list.size();
    if (list.substr(pos, end - pos) == name) return false;
    pos = end + 1;
  }
  return true;
}

}  // namespace fish::gl
