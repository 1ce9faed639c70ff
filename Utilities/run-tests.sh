#!/usr/bin/env bash
# Every test on a fresh Debian 12 machine: install the packages, build and
# install the module, start one X server for the whole run, and run ctest.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/Utilities/setup-debian.sh"
"$root/Utilities/build.sh"

# One persistent Xvfb for every test that opens a VTK window.
source "$root/Utilities/start-xvfb.sh"

cd "$root/build"
ctest --output-on-failure "$@"
