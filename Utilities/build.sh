#!/usr/bin/env bash
# Configures, builds and installs the module into /usr/local (or $PREFIX):
# the library and its CMake package under lib/, the Python package where
# Debian's /usr/bin/python3 finds it.
#   Utilities/build.sh [build-folder]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
prefix="${PREFIX:-/usr/local}"
SUDO=""
if [ "$(id -u)" -ne 0 ] && [ ! -w "$prefix" ]; then SUDO="sudo"; fi
cmake -S "$root" -B "$build" -G Ninja \
  -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_INSTALL_PREFIX="$prefix" \
  -DVTK_DIR=/usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk \
  -DPython3_EXECUTABLE=/usr/bin/python3
cmake --build "$build"
$SUDO cmake --install "$build" > "$build/install.log"
