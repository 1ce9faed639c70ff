#!/usr/bin/env bash
# The short check for a machine with a real GPU: what the default mapper
# picks there, both paths forced and VTK's mappers, on three meshes at
# 512x512 and 1920x1080 (the peers' Z-sweep and 256^3 resampling are left
# out). Writes gpu-check.md in the folder given (default: build/gpu-check):
# each run's table and verdict (MapperBenchmark.py), then a summary: in how
# many (mesh, size) pairs Default picked the faster path, as measured, the
# card (nvidia-smi and the OpenGL renderer) and the total wall time.
#   Utilities/Benchmarks/gpu-check.sh [output-folder]
#
# A time guard keeps the whole command within 8 minutes on any machine: the
# runs must end by a deadline (450 s after the start), each run gets
# `timeout` of the smaller of the time left and a per-run share (twice the
# deadline over the number of runs), a run stopped by the guard is reported
# as such (with the table and verdict it wrote before its peers, if it got
# that far) and runs that no longer fit are skipped, with a line saying so.
# The 512 runs come first, then the 1920x1080 ones. On a 2-core machine with
# Mesa llvmpipe (the GPU path emulated) the whole check took 377 s at ff56784.
#
# Environment (all optional):
#   HEXRAYCAST_GPU_CHECK_MESHES    meshes (shared_data names), default "bluntfin comb structgrid"
#   HEXRAYCAST_GPU_CHECK_SIZES     sizes, N or WxH, default "512 1920x1080"
#   HEXRAYCAST_GPU_CHECK_DEADLINE  seconds after the start by which the runs end, default 450
#   HEXRAYCAST_GPU_CHECK_RUN_LIMIT seconds a run may take at most, default 2 x deadline / runs
# A quick check of the script on a machine without a GPU (a few seconds a run):
#   HEXRAYCAST_GPU_CHECK_MESHES="bluntfin can" HEXRAYCAST_GPU_CHECK_SIZES="96 128x96" \
#     Utilities/Benchmarks/gpu-check.sh /tmp/gpu-check
# and of the guard: the same with HEXRAYCAST_GPU_CHECK_DEADLINE=20.
# Needs an X display; where DISPLAY is unset it starts Xvfb, whose OpenGL is
# Mesa's software rasterizer, not the card: on a machine with a GPU run it
# in an X session on the card (the summary warns when the renderer is software).
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
out="${1:-$root/build/gpu-check}"
read -r -a meshes <<< "${HEXRAYCAST_GPU_CHECK_MESHES:-bluntfin comb structgrid}"
read -r -a sizes <<< "${HEXRAYCAST_GPU_CHECK_SIZES:-512 1920x1080}"
deadline="${HEXRAYCAST_GPU_CHECK_DEADLINE:-450}"
runs=$(( ${#meshes[@]} * ${#sizes[@]} ))
if [ "$runs" -eq 0 ]; then echo "gpu-check.sh: no meshes or no sizes" >&2; exit 2; fi
run_limit="${HEXRAYCAST_GPU_CHECK_RUN_LIMIT:-$(( (2 * deadline + runs - 1) / runs ))}"
for value in "$deadline" "$run_limit"; do
  case "$value" in ''|*[!0-9]*) echo "gpu-check.sh: '$value' is not a whole number of seconds" >&2; exit 2;; esac
done
shortest=$(( run_limit < 10 ? run_limit : 10 ))  # a run is not started with fewer seconds left
mkdir -p "$out"
if [ -z "${DISPLAY:-}" ]; then source "$root/Utilities/start-xvfb.sh"; fi
export PYTHONPATH="$root/build/lib/python3.11/dist-packages${PYTHONPATH:+:$PYTHONPATH}"
report="$out/gpu-check.md"
card="$(timeout 10 nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>/dev/null || true)"
{
  echo "# GPU check, $(date -u +%Y-%m-%d), commit $(git -C "$root" rev-parse --short HEAD)"
  echo
  if [ -n "$card" ]; then
    echo "$card" | sed 's/^/card (nvidia-smi): /'
  else
    echo "card (nvidia-smi): none (no nvidia-smi, or it found no card)"
  fi
  echo
  echo "Meshes ${meshes[*]} at ${sizes[*]}; $runs runs, by ${deadline} s after the start (the 8-minute" \
       "guard), each at most ${run_limit} s; $(nproc) CPU cores."
  echo
} > "$report"

verdicts=()      # the verdict lines of all runs
missing=()       # (mesh size): why there is no verdict
renderers=()     # the OpenGL renderers the runs reported
faster=0
decided=0
for size in "${sizes[@]}"; do
  for mesh in "${meshes[@]}"; do
    name="$mesh-$size"
    rm -f "$out/$name.md" "$out/$name.log"
    echo "## $mesh $size" >> "$report"
    echo >> "$report"
    left=$(( deadline - SECONDS ))
    if [ "$left" -lt "$shortest" ]; then
      echo "(skipped: ${left} s left before the 8-minute guard's deadline of ${deadline} s)" >> "$report"
      echo >> "$report"
      missing+=("$mesh $size: skipped by the 8-minute guard")
      continue
    fi
    limit=$(( left < run_limit ? left : run_limit ))
    started=$SECONDS
    rc=0
    timeout -k 5 "$limit" /usr/bin/python3 "$root/Utilities/Benchmarks/MapperBenchmark.py" \
      --mesh "$mesh" --size "$size" --modes default cpu gpu --points 3 --frames 5 --resample 128 \
      --no-zsweep --output "$out/$name.md" > "$out/$name.log" 2>&1 || rc=$?
    took=$(( SECONDS - started ))
    if [ "$rc" -eq 124 ] || { [ "$rc" -eq 137 ] && [ "$took" -ge "$limit" ]; }; then
      if [ "$limit" -lt "$run_limit" ]; then why="at the deadline, ${deadline} s after the start"
      else why="at its per-run limit of ${run_limit} s"; fi
      if [ -s "$out/$name.md" ]; then wrote="what it wrote before is below"
      else wrote="it wrote no table"; fi
      echo "(stopped by the 8-minute guard after ${took} s, ${why}; ${wrote}; its log is" \
           "$name.log)" >> "$report"
      echo >> "$report"
      status="stopped by the 8-minute guard"
    elif [ "$rc" -ne 0 ]; then
      echo "(failed with exit status $rc after ${took} s: see $name.log)" >> "$report"
      echo >> "$report"
      status="failed (exit status $rc)"
    else
      status=""
    fi
    cat "$out/$name.md" >> "$report" 2>/dev/null || true
    echo >> "$report"
    renderer="$(sed -n 's/^OpenGL renderer: //p' "$out/$name.log" | head -n 1)"
    if [ -n "$renderer" ]; then renderers+=("$renderer"); fi
    verdict="$(grep -m 1 '^Verdict' "$out/$name.md" 2>/dev/null || true)"
    if [ -z "$verdict" ]; then
      if [ -n "$status" ]; then missing+=("$mesh $size: $status before its verdict")
      else missing+=("$mesh $size: no verdict line in its report"); fi
    elif [[ "$verdict" == *"Default picked the faster path"* ]]; then
      verdicts+=("$verdict${status:+ (then $status, in the peers)}")
      faster=$((faster + 1)); decided=$((decided + 1))
    elif [[ "$verdict" == *"Default picked the slower path"* ]]; then
      verdicts+=("$verdict${status:+ (then $status, in the peers)}")
      decided=$((decided + 1))
    else
      missing+=("$verdict${status:+ (then $status, in the peers)}")
    fi
  done
done

{
  echo "## Summary"
  echo
  echo "Default picked the faster path in $faster of $decided (case, size) pairs measured" \
       "($runs pairs asked)."
  echo
  for line in "${verdicts[@]+"${verdicts[@]}"}"; do echo "- $line"; done
  for line in "${missing[@]+"${missing[@]}"}"; do echo "- $line"; done
  echo
  if [ -n "$card" ]; then echo "$card" | sed 's/^/Card (nvidia-smi): /'
  else echo "Card (nvidia-smi): none"; fi
  echo
  if [ "${#renderers[@]}" -gt 0 ]; then
    printf '%s\n' "${renderers[@]}" | sort -u | sed 's/^/OpenGL renderer (MapperBenchmark): /'
  else
    echo "OpenGL renderer (MapperBenchmark): none reported (no run got that far)"
  fi
  software=no
  for renderer in "${renderers[@]+"${renderers[@]}"}"; do
    if [[ "$renderer" == *"(a software rasterizer)" ]]; then software=yes; fi
  done
  if [ -n "$card" ] && [ "$software" = yes ]; then
    echo
    echo "Warning: nvidia-smi finds a card but OpenGL is a software rasterizer: these runs did not" \
         "draw on the card (Xvfb, or an X server without its driver). Run in an X session on the card."
  fi
  echo
  echo "Total wall time: ${SECONDS} s (the guard's deadline for the runs: ${deadline} s)."
} >> "$report"
echo "$report"
