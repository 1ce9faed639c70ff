#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: install the packages, build and
# install the module, render the built-in scene with the mapper (the CPU path
# where OpenGL is software) to default.png and print the frame time. Without a display it runs one Xvfb.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/Utilities/setup-debian.sh"
"$root/Utilities/build.sh"
cd "$root"
if [ -z "${DISPLAY:-}" ]; then
  source "$root/Utilities/start-xvfb.sh"
fi
/usr/bin/python3 Examples/Python/RenderDefaultScene.py --output default.png "$@"
