#!/usr/bin/env bash
# Every test on a fresh Debian 12 machine: install the packages, build and
# install the module, start one X server for the whole run, and run ctest.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/Utilities/setup-debian.sh"
"$root/Utilities/build.sh"

# One persistent Xvfb for every test that opens a VTK window.
display=90
while [ -e "/tmp/.X${display}-lock" ]; do display=$((display + 1)); done
Xvfb ":${display}" -screen 0 1280x1024x24 -nolisten tcp > "$root/build/xvfb.log" 2>&1 &
xvfb_pid=$!
trap 'kill $xvfb_pid 2>/dev/null || true' EXIT
export DISPLAY=":${display}"
for _ in $(seq 50); do [ -e "/tmp/.X11-unix/X${display}" ] && break; sleep 0.1; done

cd "$root/build"
ctest --output-on-failure "$@"
