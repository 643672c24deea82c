#!/usr/bin/env bash
# Install what is missing, build, and run the main job: the editor on the bundled sample photo, or, with no
# display, the whole headless pipeline on the sample: segment, build fish.glb and render a three-quarter
# preview.png into ./fishmodel-sample, printing one JSON object that says where each output is. Extra arguments
# go to fishmodel. Setup and build messages go to stderr, so stdout is fishmodel's own (e.g. `tools/run.sh | jq`).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh" >&2
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" --target fishmodel >&2
exec "$root/build/src/app/fishmodel" "$@"
