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
# The library once, under its soname (what the binaries load): its two symlinks would be
# two more full copies after cp -L, and the carry is limited.
if [ -e "$build/libdrape.so" ]; then
  soname=$(readelf -d "$build/libdrape.so" | sed -n 's/.*(SONAME).*\[\(.*\)\]/\1/p')
  cp -L "$build/${soname:-libdrape.so}" "$out/lib/"
fi
for b in "$out"/bin/*; do
  ldd "$b" | awk '/=> \// {print $3} /^\s*\/lib64\/ld-linux/ {print $1}' | while read -r lib; do
    cp -Ln "$lib" "$out/lib/" 2>/dev/null || true
  done
done
cp -L /lib64/ld-linux-x86-64.so.2 "$out/lib/"
# PoCL is not carried: the GPU machine's OpenCL would need NVIDIA's ICD, which is there.
du -sh "$out"
