#!/usr/bin/env bash
# The README's gallery: builds every fish of the shared photo set with the current fishmodel
# (tools/build_shared_fish.sh), renders its front, top and three-quarter views with `fishmodel render` into
# docs/gallery/<fish>_<view>.png (transparent background) and rewrites the table between the gallery markers in
# README.md.
#
#   tools/gallery.sh [BUILD_DIR] [WxH]      (defaults: build, 240x150)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
size=${2:-240x150}
bin="$build/src/app/fishmodel"
data="${FISH_DATA_DIR:-$root/../shared/data/fish}"
[[ -x "$bin" ]] || { echo "gallery.sh: $bin not found: build fishmodel first" >&2; exit 66; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$root/tools/build_shared_fish.sh" "$bin" "$data" "$tmp"
out="$root/docs/gallery"
mkdir -p "$out"
views=(front top three-quarter)
table="| fish | front | top | three-quarter |"$'\n'"|---|---|---|---|"
for glb in "$tmp"/*.glb; do
  fish=$(basename "$glb" .glb)
  row="| $fish |"
  for view in "${views[@]}"; do
    env -u DISPLAY -u WAYLAND_DISPLAY "$bin" render "$glb" -o "$out/${fish}_$view.png" --view "$view" --size "$size" \
      >/dev/null
    row+=" ![$fish $view](docs/gallery/${fish}_$view.png) |"
  done
  table+=$'\n'"$row"
done
# Replace what lies between the markers (kept) in README.md.
readme="$root/README.md"
if grep -q '<!-- gallery:start -->' "$readme" && grep -q '<!-- gallery:end -->' "$readme"; then
  TABLE="$table" awk '
    /<!-- gallery:start -->/ { print; print ENVIRON["TABLE"]; skip = 1; next }
    /<!-- gallery:end -->/ { skip = 0 }
    !skip { print }' "$readme" >"$tmp/README.md"
  cp "$tmp/README.md" "$readme"
  echo "gallery.sh: $(ls "$out" | wc -l) images in docs/gallery, table updated in README.md"
else
  echo "gallery.sh: no <!-- gallery:start --> / <!-- gallery:end --> markers in README.md; the table:" >&2
  echo "$table"
fi
