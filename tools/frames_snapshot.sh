#!/usr/bin/env bash
# Writes the frames of every shipped scene (scenes/*.json) on the cpu and opencl backends,
# in both precisions, for a few steps, into one folder; with --compare, checks that two
# such folders hold byte-identical frames. For refactors that must not change results:
#   tools/frames_snapshot.sh build/drape /tmp/frames-before
#   ... change, rebuild ...
#   tools/frames_snapshot.sh build/drape /tmp/frames-after
#   tools/frames_snapshot.sh --compare /tmp/frames-before /tmp/frames-after
# STEPS (default 40) sets the steps a scene; the 10^6-sphere lattice runs 2.
set -euo pipefail

if [[ "${1:-}" == "--compare" ]]; then
  a=$2 b=$3 status=0 files=0
  while IFS= read -r f; do
    files=$((files + 1))
    if [[ ! -f "$b/$f" ]]; then echo "missing in $b: $f"; status=1
    elif ! cmp -s "$a/$f" "$b/$f"; then echo "differs: $f"; status=1; fi
  done < <(cd "$a" && find . -type f \( -name '*.ply' -o -name '*.vtp' -o -name '*.csv' \) | sort)
  [[ $files -gt 0 ]] || { echo "no frames in $a"; exit 1; }
  [[ $status -eq 0 ]] && echo "$files frame files identical"
  exit $status
fi

drape=${1:?usage: frames_snapshot.sh DRAPE_BINARY OUT_DIR | --compare DIR_A DIR_B}
out=${2:?usage: frames_snapshot.sh DRAPE_BINARY OUT_DIR | --compare DIR_A DIR_B}
repo=$(cd "$(dirname "$0")/.." && pwd)
export OMP_WAIT_POLICY=${OMP_WAIT_POLICY:-passive}
mkdir -p "$out"
for scene in "$repo"/scenes/*.json; do
  name=$(basename "$scene" .json)
  steps=${STEPS:-40}
  [[ $name == lattice_1m ]] && steps=2
  for backend in cpu opencl; do
    for precision in float64 float32; do
      dir="$out/$name-$backend-$precision"
      # Meshes and fluids run on cpu only for now: a device must refuse them (exit 2), by name.
      if [[ $backend != cpu ]] && grep -q '"meshes"\|"fluids"' "$scene"; then
        status=0
        message=$("$drape" run "$scene" --backend "$backend" --precision "$precision" --steps 1 --out "$dir" \
          --overwrite --quiet 2>&1) || status=$?
        if [[ $status -ne 2 || $message != *"yet; use --backend cpu"* ]]; then
          echo "FAILED: $name $backend $precision should be refused with exit 2 (exit $status): $message"
        fi
        continue
      fi
      "$drape" run "$scene" --backend "$backend" --precision "$precision" --steps "$steps" --format ply \
        --out "$dir" --overwrite --quiet || echo "FAILED: $name $backend $precision (exit $?)"
    done
  done
done
