#!/usr/bin/env bash
# The main job on a fresh Debian 12 machine: install the packages, build and
# install the module, render the built-in scene to default.png and print the
# time it took.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/Utilities/setup-debian.sh"
"$root/Utilities/build.sh"
cd "$root"
VTK_SMP_BACKEND_IN_USE=STDThread \
  /usr/bin/python3 Examples/Python/RenderDefaultScene.py --output default.png "$@"
