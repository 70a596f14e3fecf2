#!/usr/bin/env bash
# Installs what is missing, builds drape and runs the default scene (compiled into the
# binary: a fountain raining on a sphere and a floor), writing frames to ./drape-out.
# Extra arguments go to `drape run` (e.g. --format vtk, --backend opencl).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/configure.sh
cmake --build build --target drape_cli -j "$(nproc)"
exec ./build/drape run --out drape-out --overwrite "$@"
