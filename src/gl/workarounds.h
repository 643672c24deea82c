#pragma once
// Named driver workarounds, after Magnum's: each one is on by default, is named where it is applied, and can be
// switched off for a run to see whether a driver still needs it:
//   FISHMODEL_GL_DISABLE_WORKAROUNDS=mesa-egl-terminate-leaks,other-name ./program
// The list of names, and the bug each works around, is k_workarounds in workarounds.cpp.
#include <string_view>

namespace fish::gl {

// True unless `name` is listed in FISHMODEL_GL_DISABLE_WORKAROUNDS (read on every call; cheap, and rarely called).
// `name` must be one of the known workarounds (checked in debug builds).
bool workaroundEnabled(std::string_view name);

}  // namespace fish::gl
