#!/usr/bin/env bash
# Installs the Debian 12 (bookworm) packages fishmodel needs. As root it runs apt-get; otherwise it prints the
# exact command and exits 1. `--tests` adds what the test suite needs (Xvfb, xdotool, ImageMagick, xwd, Node.js,
# python3-venv), installs the pinned glTF validator from the npm registry into tests/io/node_modules and Blender as
# a Python module (bpy, pinned, from PyPI) into the git-ignored venv tests/blender/.venv for the Blender test; bpy
# 4.2 is built for Python 3.11 only: without a python3.11 (or if PyPI has no wheel for it) the Blender test says
# SKIPPED. `--fuzz` adds clang and its libFuzzer runtime (tools/fuzz.sh).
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
  pkgs+=(xvfb xdotool imagemagick x11-apps python3-venv)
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
bpy_version=4.2.0
venv="$(dirname "$0")/../tests/blender/.venv"
if ((tests)) && ! "$venv/bin/python" -c \
    "import importlib.metadata as m, sys; sys.exit(m.version('bpy') != '$bpy_version')" >/dev/null 2>&1; then
  if py=$(command -v python3.11); then
    rm -rf "$venv"
    if ! "$py" -m venv "$venv" || ! "$venv/bin/pip" install --quiet --disable-pip-version-check "bpy==$bpy_version"; then
      echo "setup.sh: could not install bpy==$bpy_version for $py; the Blender test will be SKIPPED" >&2
    fi
  else
    echo "setup.sh: no python3.11 (bpy $bpy_version needs it); the Blender test will be SKIPPED" >&2
  fi
fi
