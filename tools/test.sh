#!/usr/bin/env bash
# Install what is missing, build everything, run every test (unit, GL on EGL/llvmpipe, CLI, the window test under
# Xvfb), then the benchmarks (they print figures; nothing is asserted on time).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build="${FISH_BUILD_DIR:-$root/build}"
"$root/tools/setup.sh" --tests
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
cmake --build "$build" -j "$(nproc)"
# A display left over from the caller would make the headless tests test something else.
unset DISPLAY WAYLAND_DISPLAY
(cd "$build" && ctest --output-on-failure --no-tests=error -j 2 --timeout 600)
echo "== benchmarks (figures only) =="
"$build/tests/seg/seg_bench"
"$build/tests/geom/model_bench" --benchmark_min_time=0.2
"$build/tests/gl/render_bench" --benchmark_min_time=0.2
"$build/tests/editor/editor_bench" --benchmark_min_time=0.2
"$build/tests/gl/fit_bench"
"$build/tests/gl/fit_loo_bench" --no-loo
