#!/usr/bin/env bash
# Installs the Debian 12 packages the testbed needs, if any are missing.
# Idempotent: with everything present it changes nothing and needs no network.
set -euo pipefail

PACKAGES=(
  cmake g++ make pkg-config
  libeigen3-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
  # number expressions in world files (pi, + - * / ^)
  libmuparser-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libbullet-dev liburdfdom-dev libtinyxml-dev libconsole-bridge-dev libassimp-dev
  # render/: OSMesa (loaded at run time), GL headers, PNG, text, mesh simplification, video, plots
  libosmesa6-dev libgl-dev libpng-dev libfreetype-dev fonts-dejavu-core libmeshoptimizer-dev
  ffmpeg python3 python3-matplotlib
  # MuJoCo, for the comparison benchmark (bench/mujoco_bench.cc)
  libmujoco-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
