#!/usr/bin/env bash
# One GPU call, most important first, for a short lease: the CUDA tests of one pack, then
# the same benchmarks of that pack and of every other pack (baselines) side by side (same
# card, same call), then compute-sanitizer memcheck over a subset. Logs under /tmp/o, packed into
# $OUT/all.tgz after every stage, so a call cut at its limit still brings back what ran
# ($OUT returns at most 8 files).
#   here:  tools/gpu/pack.sh build-new && mkdir -p .device-carry.all && mv .device-carry .device-carry.all/new
#          (the same for each baseline build, under any other name), then run with carry
#          [".device-carry.all"]:  DRAPE_PACKS=.device-carry.all bash tools/gpu/compare.sh
set -uo pipefail
packs="${DRAPE_PACKS:-.device-carry.all}"
O=/tmp/o; mkdir -p $O
pack() { tar czf "$OUT/all.tgz" -C /tmp o; }
export DRAPE_BENCH_MIN_TIME="${DRAPE_BENCH_MIN_TIME:-0.1}" DRAPE_BENCH_TAIL="${DRAPE_BENCH_TAIL:-16}"
export DRAPE_BENCH_FILTER="${DRAPE_BENCH_FILTER:-^(grid|grid_bounded)/step/cuda_float32/(1000|1000000)/|^grid/collide/cuda_float32/1000000/|^copy/|^cloth/(gather|substep|substep_composed|cg_iteration|cg_iteration_composed|explicit_step|implicit_step)/cuda/float32/1000000/}"
echo "=== new: cuda tests"
DRAPE_CARRY=$packs/new OUT=$O/new DRAPE_TEST_FILTER='*cuda*' DRAPE_TEST_TIMEOUT="${DRAPE_TEST_TIMEOUT:-120}" DRAPE_SANITIZE=0 DRAPE_BENCH=0 \
  bash tools/gpu/device_run.sh
grep -E "^\[  FAILED|Failure$" $O/new/cuda_tests.log | head -12; pack
for p in new $(cd "$packs" && ls -d */ | tr -d / | grep -vx new); do  # new, then every other pack
  [ -d "$packs/$p" ] || continue
  echo "=== $p: benchmarks"
  DRAPE_CARRY=$packs/$p OUT=$O/${p}_bench DRAPE_TEST_FILTER='-*' DRAPE_SANITIZE=0 DRAPE_BENCH_TIMEOUT="${DRAPE_BENCH_TIMEOUT:-60}" \
    bash tools/gpu/device_run.sh 2>&1 | grep -E "^(grid|copy|cloth)"
  pack
done
echo "=== new: memcheck"
C=$packs/new
timeout "${DRAPE_SANITIZE_TIMEOUT:-90}" compute-sanitizer --tool memcheck --error-exitcode 99 --print-limit 20 \
  "$C/lib/ld-linux-x86-64.so.2" --library-path "$C/lib" "$C/bin/drape_tests" \
  --gtest_filter="${DRAPE_SANITIZE_FILTER:-*BackendContacts*cuda_float32*:*ClothSelfCollision.SweepsAgree*cuda_float32*:*ClothContact*cuda_float32*:*InstabilityCheck*cuda_float32*:*StageTiming*cuda_float32*:*FusedOps*cuda_float32*}" \
  > $O/memcheck.log 2>&1
echo "memcheck rc=$?"; tail -4 $O/memcheck.log; pack
