#!/usr/bin/env bash
# Makes docs/editor.png (or the path given): the editor on the bundled sample under its own Xvfb, driven only through
# its keyboard shortcuts with xdotool, the way a user would: for body, caudal, anal and pelvic, select the part
# (keys 1-7), File > Import scribble (Ctrl+I, Enter accepts the suggested data/sample/scribble_<part>.png), then
# Segment all (Ctrl+Shift+Enter), and capture the window with ImageMagick's `import`. Then Build 3D model (Ctrl+B,
# which opens the model stage) and a second capture, docs/editor_model.png (or MODEL_OUTPUT.png).
#
# usage: tools/screenshot.sh [OUTPUT.png [MODEL_OUTPUT.png]]  (FISHMODEL=path/to/fishmodel to use a given binary)
# Needs: Xvfb, xdotool, ImageMagick (import). Builds fishmodel in build/ when FISHMODEL is not set and it is missing.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:-$root/docs/editor.png}
model_out=${2:-$(dirname "$out")/editor_model.png}
exe=${FISHMODEL:-$root/build/src/app/fishmodel}
for tool in Xvfb xdotool import; do
  command -v "$tool" >/dev/null || { echo "screenshot.sh: $tool is not installed" >&2; exit 69; }
done
if [ -z "${FISHMODEL:-}" ] && [ ! -x "$exe" ]; then
  cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$root/build" --target fishmodel
fi

tmp=$(mktemp -d)
xvfb_pid= app_pid=
cleanup() {
  [ -n "$app_pid" ] && kill "$app_pid" 2>/dev/null || true
  [ -n "$xvfb_pid" ] && kill "$xvfb_pid" 2>/dev/null || true
  wait 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT

# Xvfb picks a free display and writes its number to fd 3.
Xvfb -displayfd 3 -screen 0 1280x800x24 -nolisten tcp 3>"$tmp/display" 2>"$tmp/xvfb.log" &
xvfb_pid=$!
for _ in $(seq 100); do [ -s "$tmp/display" ] && break; sleep 0.1; done
[ -s "$tmp/display" ] || { echo "screenshot.sh: Xvfb did not start" >&2; cat "$tmp/xvfb.log" >&2; exit 70; }
export DISPLAY=":$(head -n1 "$tmp/display")"

state="$tmp/state.json"
FISHMODEL_TEST_STATE="$state" "$exe" edit "$root/data/sample/photo.png" >"$tmp/fishmodel.log" 2>&1 &
app_pid=$!
wid=$(timeout 60 xdotool search --sync --onlyvisible --name '^fishmodel' | head -n1)
[ -n "$wid" ] || { echo "screenshot.sh: no fishmodel window" >&2; cat "$tmp/fishmodel.log" >&2; exit 70; }

# Waits until the editor's state file matches a regular expression (30 s at most).
wait_state() {
  for _ in $(seq 300); do
    grep -Eq "$1" "$state" 2>/dev/null && return 0
    sleep 0.1
  done
  echo "screenshot.sh: timed out waiting for $1; state: $(cat "$state" 2>/dev/null)" >&2
  cat "$tmp/fishmodel.log" >&2
  exit 70
}

wait_state '"photo":\[566,256\]'
xdotool mousemove --window "$wid" 640 400
for key_part in 1:body 4:caudal 5:anal 6:pelvic; do
  xdotool key "${key_part%%:*}"
  sleep 0.2
  xdotool key ctrl+i
  wait_state '"dialog":"Import scribble"'
  xdotool key Return
  wait_state '"dialog":""'
done
xdotool key ctrl+shift+Return
wait_state '"segmented":4,"busy":false'
xdotool key 1  # body selected: its scribble shows in red and blue
# Pointer over the fish's body, so the brush outline and the pixel readout show.
xdotool mousemove --window "$wid" 760 430
sleep 1
mkdir -p "$(dirname "$out")"
import -window "$wid" "png:$out"
echo "wrote $out"

xdotool key ctrl+b
wait_state '"stage":"model","model":true'
# Pointer over the section panel (bottom left of the model stage), away from the 3D viewport.
xdotool mousemove --window "$wid" 420 700
sleep 1
import -window "$wid" "png:$model_out"
echo "wrote $model_out"
