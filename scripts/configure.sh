#!/usr/bin/env bash
# Configures the Release build in ./build (once; later calls reuse it).
# CUDA is built when nvcc is on the PATH or in /usr/local/cuda; OpenCL when found.
set -euo pipefail
cd "$(dirname "$0")/.."
if ! command -v nvcc >/dev/null 2>&1 && [ -x /usr/local/cuda/bin/nvcc ]; then
  export PATH="/usr/local/cuda/bin:$PATH"
fi
if [ ! -f build/build.ninja ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
fi
