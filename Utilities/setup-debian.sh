#!/usr/bin/env bash
# Installs what the project needs on Debian 12: ParaView 5.11 (whose VTK 9.2
# the module builds against), its development files, and the test tools.
# Run as root or with sudo. Do not add libvtk9-dev or python3-vtk9: they
# conflict with python3-paraview. libdouble-conversion-dev: find_package(ParaView)
# needs it and paraview-dev does not pull it in.
set -euo pipefail
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update
$SUDO apt-get install -y --no-install-recommends \
  build-essential cmake ninja-build git \
  paraview paraview-dev python3-paraview \
  libopenmpi-dev openmpi-bin \
  libglm-dev libglew-dev libopenexr-dev libosmesa6-dev \
  libdouble-conversion-dev \
  xvfb xauth \
  python3-pytest python3-numpy python3-matplotlib
