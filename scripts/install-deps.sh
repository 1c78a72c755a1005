#!/usr/bin/env bash
# Installs every Debian 12 package calmride needs. Idempotent: packages already
# present are left alone, and apt is only consulted when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config git
  clang-format              # the C++ style check (scripts/check-format.sh)
  libeigen3-dev             # linear algebra
  coinor-libipopt-dev       # NLP solver (with MUMPS)
  libbullet-dev             # rigid-body physics, incl. the float64 build
  libegl-dev libegl-mesa0   # offscreen OpenGL: EGL surfaceless (first choice)
  libosmesa6-dev            # offscreen OpenGL: OSMesa (fallback)
  libcairo2-dev             # 2D plots and text
  nlohmann-json3-dev        # JSON
  libpugixml-dev            # OpenDRIVE (XML) import
  libcli11-dev              # command-line parsing
  libgtest-dev libgmock-dev # tests
  ffmpeg                    # MP4 encoding, ffprobe
  fonts-dejavu-core         # text in figures and overlays
  python3-dev pybind11-dev  # the Python module
  python3-numpy python3-pytest
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
