#!/usr/bin/env bash
# Installs what is missing, builds everything and runs the test suite, leaving out the
# tests labelled `long` (run those with: ctest --test-dir build -L long).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/install-deps.sh
./scripts/configure.sh
cmake --build build -j "$(nproc)"
ctest --test-dir build -LE long --output-on-failure -j "$(nproc)" --timeout 600
