#!/usr/bin/env bash
# Builds a model of every fish of the shared photo set: `fishmodel build` with all of the fish's scribbles (body
# first, then the fins in the canonical order), one OUT/<fish>.glb each (and OUT/<fish>.json, build's summary).
#
#   tools/build_shared_fish.sh FISHMODEL DATA_DIR OUT_DIR [extra build options]
# Exit status: 0 when every fish built, 1 when any failed (its error is printed), 64 for bad arguments.
set -uo pipefail
if (($# < 3)); then
  echo "usage: $0 FISHMODEL DATA_DIR OUT_DIR [build options]" >&2
  exit 64
fi
bin=$1 data=$2 out=$3
shift 3
mkdir -p "$out" || exit 1
status=0 count=0
for dir in "$data"/*/; do
  dir=${dir%/}
  fish=$(basename "$dir")
  [[ -f "$dir/photo.png" && -f "$dir/scribble_body.png" ]] || continue
  args=()
  for part in body dorsal adipose caudal anal pelvic pectoral; do
    [[ -f "$dir/scribble_$part.png" ]] && args+=(--part "$part=$dir/scribble_$part.png")
  done
  if env -u DISPLAY -u WAYLAND_DISPLAY "$bin" build "$dir/photo.png" "${args[@]}" -o "$out/$fish.glb" "$@" \
      >"$out/$fish.json" 2>"$out/$fish.err"; then
    count=$((count + 1))
    rm -f "$out/$fish.err"
  else
    echo "build_shared_fish: $fish failed: $(cat "$out/$fish.err")" >&2
    status=1
  fi
done
if ((count == 0 && status == 0)); then
  echo "build_shared_fish: no fish folders in $data" >&2
  exit 1
fi
echo "build_shared_fish: $count models in $out"
exit $status
