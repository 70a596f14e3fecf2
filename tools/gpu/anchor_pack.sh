#!/usr/bin/env bash
# Builds the yardstick beside drape for a GPU call: NVIDIA's particles sample with its
# headless driver (sources outside this repo, never copied in) and drape scenes of the
# same start, into .anchor/ (ignored; carry it). Then, on the GPU machine:
#   bash tools/gpu/anchor_compare.sh
set -euo pipefail
src="${1:-../shared/anchors/cuda-particles}"
out=.anchor
mkdir -p "$out"
(cd "$src" && nvcc -O3 -arch=sm_90 -I. -ICommon cuda_particles_driver.cu -o "$OLDPWD/$out/cuda_particles")
rm -rf "$out/scenes"
python3 "$src/sample_scenes.py" "$out/scenes" 100
ls "$out/scenes" | wc -l
