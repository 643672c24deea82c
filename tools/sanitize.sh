#!/usr/bin/env bash
# The whole test suite again, built with AddressSanitizer and UndefinedBehaviorSanitizer (-DFISH_SANITIZE=ON).
# Run after tools/test.sh (which installs what is needed). Any sanitizer report fails the test that triggered it.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${FISH_ASAN_BUILD_DIR:-$root/build-asan}"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DFISH_SANITIZE=ON >/dev/null
cmake --build "$build" -j "$(nproc)"
unset DISPLAY WAYLAND_DISPLAY
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
cd "$build"
# Leak checking is on everywhere except the window tests: there GLFW's X11/GLX path loads Mesa's driver with dlopen
# and unloads it before LeakSanitizer runs, so the driver's few hundred bytes show up as leaks from an unknown
# module that no suppression can name. gl_context_test.egl_terminate deliberately switches off the named workaround
# for Mesa's eglTerminate leak (src/gl/workarounds.h), so it is left out here. Tests labelled "heavy" (the fit's
# leave-one-out on the shared fish, tests/app/fit_loo_test.cpp: minutes each under the sanitizers) are skipped too.
# LeakSanitizer's own tracer (GCC 12's libsanitizer, glibc 2.36) crashes at the exit of one `render` child of
# ModelCliFish/coraltrout ("Tracer caught signal 11", no report, exit 1; 5 of 5 runs under ctest, never when the same
# command runs by hand); LSAN_OPTIONS=use_tls=0 avoids it but then reports GDAL's thread-local buffers as leaks
# everywhere. That one case runs in the normal build (tools/test.sh) and here without leak checking.
asan_skip='egl_terminate|ModelCliFish.BuildThenRenderSilhouetteMatchesTheMasks/coraltrout'
ASAN_OPTIONS=detect_leaks=1 ctest --output-on-failure --no-tests=error -j 2 --timeout 900 -LE 'window|heavy' -E "$asan_skip"
ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure --no-tests=error -j 2 --timeout 900 \
  -R 'ModelCliFish.BuildThenRenderSilhouetteMatchesTheMasks/coraltrout'
ASAN_OPTIONS=detect_leaks=0 ctest --output-on-failure --no-tests=error -j 2 --timeout 900 -L window
