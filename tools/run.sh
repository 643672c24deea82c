#!/usr/bin/env bash
# Install what is missing, build, and run the main job: the editor on the bundled sample photo, or, with no
# display, the headless segmentation of the sample (outputs in ./fishmodel-sample). Extra arguments go to fishmodel.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
"$root/tools/setup.sh"
cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$root/build" --target fishmodel
exec "$root/build/src/app/fishmodel" "$@"
