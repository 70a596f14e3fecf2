#!/usr/bin/env bash
# One GPU call for a short lease, most important first: device facts, the CUDA tests, the
# side-by-side table against NVIDIA's particles sample, the benchmarks, then
# compute-sanitizer memcheck and racecheck over the kernels that matter most (and, with
# BASE_CARRY, the same benchmarks of a baseline build). Each stage
# has its own time limit; logs under /tmp/o are packed into $OUT/all.tgz after every
# stage, so a call cut at its limit still brings back what ran.
#   here:  tools/gpu/pack.sh build && tools/gpu/anchor_pack.sh SAMPLE_DIR
#   there: bash tools/gpu/session.sh       (carry .device-carry and .anchor)
set -uo pipefail
C="${DRAPE_CARRY:-.device-carry}"
O=/tmp/o; mkdir -p $O
t0=$(date +%s)
pack() { tar czf "$OUT/all.tgz" -C /tmp o; }
stage() { echo "=== $1 at +$(( $(date +%s) - t0 )) s"; }
run() { "$C/lib/ld-linux-x86-64.so.2" --library-path "$C/lib" "$@"; }
sanitize() {  # tool, seconds, gtest filter
  timeout "$2" compute-sanitizer --tool "$1" --error-exitcode 99 --print-limit 20 \
    "$C/lib/ld-linux-x86-64.so.2" --library-path "$C/lib" "$C/bin/drape_tests" --gtest_brief=1 --gtest_filter="$3" \
    > "$O/$1.log" 2>&1
  echo "$1 rc=$?"; grep -E "ERROR SUMMARY|RACECHECK SUMMARY|FAILED" "$O/$1.log" | head -8
}

stage "device"
nvidia-smi --query-gpu=name,memory.total,driver_version,clocks.max.sm,clocks.max.mem --format=csv,noheader | tee $O/device.txt
run "$C/bin/drape" info --json > $O/info.json 2>&1; head -c 600 $O/info.json; echo

stage "cuda tests"
timeout "${T_TESTS:-240}" "$C/lib/ld-linux-x86-64.so.2" --library-path "$C/lib" "$C/bin/drape_tests" \
  --gtest_filter="${DRAPE_TEST_FILTER:-*cuda*}" > $O/cuda_tests.log 2>&1
echo "cuda tests rc=$?"; grep -E "^\[==========\]|^\[  PASSED|^\[  FAILED|tests? ran" $O/cuda_tests.log | tail -25; pack

if [ -d "${ANCHOR_DIR:-.anchor}" ] && [ "${T_ANCHOR:-200}" != 0 ]; then
  stage "anchor"
  OUT=$O/anchor timeout "${T_ANCHOR:-200}" bash tools/gpu/anchor_compare.sh | tee $O/anchor.md; pack
fi

stage "bench"
f='^copy/cuda_float32/|^(grid|grid_bounded)/(hash|sort|cells|reorder|collide|step|step_skin)/cuda_float32/(1000|1000000)/'
f="$f|^cloth/(gather|substep|cg_iteration|cg_loop|explicit_step)/cuda/float32/1000000/"
bench() {  # pack, log name: the same rows for each pack, one after the other on this card
  timeout "${T_BENCH:-120}" "$1/lib/ld-linux-x86-64.so.2" --library-path "$1/lib" "$1/bin/drape_bench" \
    --benchmark_filter="${DRAPE_BENCH_FILTER:-$f}" --benchmark_min_time="${DRAPE_BENCH_MIN_TIME:-0.1}" \
    --benchmark_out=$O/$2.json --benchmark_out_format=json > $O/$2.log 2>&1
  echo "$2 rc=$?"; grep -E "^(grid|copy|cloth)" $O/$2.log | awk '{printf "%-58s %12s %s\n", $1, $2, $3}'
}
bench "$C" bench; pack
# BASE_CARRY: a baseline build's pack, benchmarked after the current one in the same call.
if [ -n "${BASE_CARRY:-}" ]; then bench "$BASE_CARRY" bench_base; pack; fi

stage "memcheck"
sanitize memcheck "${T_MEMCHECK:-100}" "${MEMCHECK_FILTER:-*BackendContacts*cuda_float32*:*ClothContact*cuda_float32*:*InstabilityCheck*cuda_float32*:*FusedOps*cuda_float32*:*BackendOps*cuda_float32*:*Cloth.*cuda_float32*}"
pack
stage "racecheck"
sanitize racecheck "${T_RACECHECK:-60}" "${RACECHECK_FILTER:-*FusedOps*cuda_float32*:*BackendOps*cuda_float32*}"
pack
stage "done"
