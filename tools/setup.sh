#!/usr/bin/env bash
# Installs the Debian 12 (bookworm) packages fishmodel needs. As root it runs apt-get; otherwise it prints the
# exact command and exits 1. `--tests` adds what the test suite needs (Xvfb, xdotool, ImageMagick, xwd, Node.js)
# and installs the pinned glTF validator from the npm registry into tests/io/node_modules. `--fuzz` adds clang and
# its libFuzzer runtime (tools/fuzz.sh).
set -euo pipefail
tests=0 fuzz=0
for a in "$@"; do
  case "$a" in --tests) tests=1 ;; --fuzz) fuzz=1 ;; *) echo "usage: $0 [--tests] [--fuzz]" >&2; exit 64 ;; esac
done
pkgs=(cmake ninja-build g++ pkg-config
      libglfw3-dev libglm-dev libopencv-dev libimgui-dev libtinygltf-dev libopenmesh-dev nlohmann-json3-dev
      libegl-dev libopengl-dev libgl1-mesa-dri libegl-mesa0 libgtest-dev libbenchmark-dev)
((fuzz)) && pkgs+=(clang libclang-rt-14-dev)
if ((tests)); then
  pkgs+=(xvfb xdotool imagemagick x11-apps)
  # Node.js runs the Khronos glTF validator; use an existing node if there is one (it may not come from Debian).
  command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || pkgs+=(nodejs npm)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} > 0)); then
  cmd="apt-get install -y --no-install-recommends ${missing[*]}"
  if [[ $(id -u) -ne 0 ]]; then
    echo "fishmodel needs these packages; as root run:" >&2
    echo "  apt-get update && $cmd" >&2
    exit 1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  # shellcheck disable=SC2086
  $cmd -qq
fi
if ((tests)) && [[ ! -d "$(dirname "$0")/../tests/io/node_modules/gltf-validator" ]]; then
  npm ci --prefix "$(dirname "$0")/../tests/io" --no-audit --no-fund --loglevel=error
fi
