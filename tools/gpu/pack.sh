#!/usr/bin/env bash
# Packs CUDA-enabled binaries from BUILD_DIR (default ./build) into .device-carry/ with
# every shared library they load (ldd), including the loader, so they run on the GPU
# machine, which has a driver but none of Debian's -dev packages. Then run, there:
#   tools/gpu/device_run.sh
set -euo pipefail
build="${1:-build}"
out=.device-carry
rm -rf "$out"
mkdir -p "$out/bin" "$out/lib"
for b in drape tests/drape_tests tests/drape_long_tests bench/drape_bench; do
  [ -x "$build/$b" ] && cp "$build/$b" "$out/bin/"
done
cp -L "$build"/libdrape.so* "$out/lib/" 2>/dev/null || true
for b in "$out"/bin/*; do
  ldd "$b" | awk '/=> \// {print $3} /^\s*\/lib64\/ld-linux/ {print $1}' | while read -r lib; do
    cp -Ln "$lib" "$out/lib/" 2>/dev/null || true
  done
done
cp -L /lib64/ld-linux-x86-64.so.2 "$out/lib/"
# PoCL is not carried: the GPU machine's OpenCL would need NVIDIA's ICD, which is there.
du -sh "$out"
