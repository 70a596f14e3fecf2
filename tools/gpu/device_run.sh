#!/usr/bin/env bash
# Runs on the GPU machine, in the repository root, over binaries packed by pack.sh:
# device facts, the CUDA tests (and compute-sanitizer memcheck over a subset), and the
# benchmarks; prints a short table last. Full logs go to $OUT.
set -uo pipefail
out="${OUT:-/tmp/drape-gpu}"
mkdir -p "$out"
# DRAPE_CARRY: another pack (e.g. .device-carry/base, a baseline build packed into the
# carried folder) to run side by side with the current one in one call.
carry="${DRAPE_CARRY:-.device-carry}"
run() { "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$@"; }
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm,clocks.max.mem --format=csv | tee "$out/device.txt"
run "$carry/bin/drape" info --json > "$out/info.json" 2>&1; cat "$out/info.json"

filter="${DRAPE_TEST_FILTER:-*cuda*}"
start=$(date +%s)
timeout "${DRAPE_TEST_TIMEOUT:-240}" "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$carry/bin/drape_tests" --gtest_filter="$filter" > "$out/cuda_tests.log" 2>&1
tests_rc=$?
tests_s=$(( $(date +%s) - start ))
grep -E "^\[  (PASSED|FAILED|SKIPPED) |tests ran|^\[  FAILED" "$out/cuda_tests.log" | tail -40

sanitizer_rc=skipped
if command -v compute-sanitizer >/dev/null 2>&1 && [ "${DRAPE_SANITIZE:-1}" = 1 ]; then
  timeout "${DRAPE_SANITIZE_TIMEOUT:-120}" compute-sanitizer --tool memcheck --error-exitcode 99 --print-limit 20 \
    "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$carry/bin/drape_tests" \
    --gtest_filter="${DRAPE_SANITIZE_FILTER:-*BackendOps*cuda*:*FreeFall*cuda*:*BackendAgreement*cuda*}" \
    > "$out/memcheck.log" 2>&1
  sanitizer_rc=$?
  tail -5 "$out/memcheck.log"
fi

if [ -x "$carry/bin/drape_bench" ] && [ "${DRAPE_BENCH:-1}" = 1 ]; then
  timeout "${DRAPE_BENCH_TIMEOUT:-150}" "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$carry/bin/drape_bench" --benchmark_filter="${DRAPE_BENCH_FILTER:-.}" --benchmark_min_time="${DRAPE_BENCH_MIN_TIME:-0.2}" \
    --benchmark_format=console --benchmark_out="$out/bench.json" --benchmark_out_format=json > "$out/bench.log" 2>&1
  tail -"${DRAPE_BENCH_TAIL:-60}" "$out/bench.log"
fi
if [ -n "${DRAPE_SCALING:-}" ]; then
  timeout "${DRAPE_SCALING_TIMEOUT:-90}" "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$carry/bin/drape" bench scaling --backend cuda --out "$out/scaling" ${DRAPE_SCALING_ARGS:-} > "$out/scaling.log" 2>&1
  tail -30 "$out/scaling.log"
fi
echo "== summary: cuda tests rc=$tests_rc (${tests_s} s), memcheck rc=$sanitizer_rc"
