#!/usr/bin/env bash
# Installs the Debian 12 packages the testbed needs, if any are missing.
# Idempotent: with everything present it changes nothing and needs no network.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  # bench/free_cores.sh: a command's own CPU time
  time
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  # number expressions in world files (pi, + - * / ^)
  libmuparser-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libbullet-dev libtbb-dev liburdfdom-dev libtinyxml-dev libconsole-bridge-dev libassimp-dev
  # render/: OSMesa and EGL (both loaded at run time; EGL on Mesa's surfaceless platform), GL headers,
  # PNG, text, mesh simplification, video, plots, MCAP files (zstd chunks, zlib CRC32)
  libosmesa6-dev libegl-dev libegl-mesa0 libgl-dev libpng-dev libfreetype-dev fonts-dejavu-core
  libmeshoptimizer-dev ffmpeg python3 python3-matplotlib libzstd-dev zlib1g-dev
  # MuJoCo, for the comparison benchmark (bench/mujoco_bench.cc)
  libmujoco-dev
  # the Python module (python/) and its tests (tests/python/)
  pybind11-dev python3-pybind11 python3-dev python3-numpy python3-pytest
  # the .deb (cpack -G DEB: dpkg-shlibdeps)
  dpkg-dev
)

# The tests read MCAP files back with node (Debian's nodejs and npm, unless a node is installed already).
command -v node >/dev/null || PACKAGES+=(nodejs)
command -v npm >/dev/null || PACKAGES+=(npm)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
    SUDO="sudo"
  fi
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The independent MCAP reader of the tests (tests/mcap: @mcap/core and the
# foxglove schemas, versions pinned in package-lock.json).
mcap_dir="$(dirname "$0")/../tests/mcap"
if [ ! -d "$mcap_dir/node_modules" ]; then
  echo "setup: installing the MCAP reader for the tests (npm ci in tests/mcap)"
  (cd "$mcap_dir" && npm ci --no-audit --no-fund --loglevel=error)
fi
