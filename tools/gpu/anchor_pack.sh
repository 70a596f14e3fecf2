#!/usr/bin/env bash
# Builds the yardstick beside drape for a GPU call: NVIDIA's particles sample with its
# headless driver (sources outside this repo, never copied in) and drape scenes of the
# same start, into .anchor/ (ignored; carry it). Then, on the GPU machine:
#   bash tools/gpu/anchor_compare.sh
# Usage: tools/gpu/anchor_pack.sh SAMPLE_DIR
#   SAMPLE_DIR holds cuda_particles_driver.cu, Common/ and sample_scenes.py.
set -euo pipefail
if [ $# -ne 1 ] || [ ! -d "$1" ]; then
  echo "usage: $0 SAMPLE_DIR   (the folder with cuda_particles_driver.cu, Common/ and sample_scenes.py)" >&2
  exit 2
fi
src="$1"
out=.anchor
mkdir -p "$out"
(cd "$src" && nvcc -O3 -arch=sm_90 -I. -ICommon cuda_particles_driver.cu -o "$OLDPWD/$out/cuda_particles")
rm -rf "$out/scenes"
python3 "$src/sample_scenes.py" "$out/scenes" 100
ls "$out/scenes" | wc -l
