#!/usr/bin/env bash
# The short check for a machine with a real GPU: what the default mapper
# picks there, both paths forced and VTK's mappers, on three meshes at
# 512x512 and 1920x1080, in about 5 minutes on a GPU (the peers' Z-sweep and
# 256^3 resampling are left out). Writes gpu-check.md (naming the card) in
# the folder given (default: build/gpu-check).
#   Utilities/Benchmarks/gpu-check.sh [output-folder]
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="${1:-$root/build/gpu-check}"
mkdir -p "$out"
if [ -z "${DISPLAY:-}" ]; then source "$root/Utilities/start-xvfb.sh"; fi
export PYTHONPATH="$root/build/lib/python3.11/dist-packages${PYTHONPATH:+:$PYTHONPATH}"
report="$out/gpu-check.md"
{
  echo "# GPU check, $(date -u +%Y-%m-%d), commit $(git -C "$root" rev-parse --short HEAD)"
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null \
    | sed 's/^/card (nvidia-smi): /' || true
  echo
} > "$report"
for mesh in bluntfin comb structgrid; do
  for size in 512 1920x1080; do
    /usr/bin/python3 "$root/Utilities/Benchmarks/MapperBenchmark.py" --mesh "$mesh" --size "$size" \
      --modes default cpu gpu --points 3 --frames 5 --resample 128 --no-zsweep \
      --output "$out/$mesh-$size.md" > "$out/$mesh-$size.log" 2>&1 || echo "($mesh $size failed: see its log)" >> "$report"
    cat "$out/$mesh-$size.md" >> "$report" 2>/dev/null || true
    echo >> "$report"
  done
done
echo "$report"
