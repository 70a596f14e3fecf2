#!/usr/bin/env bash
# Interleaved A/B of drape_bench rows: A=$1 build dir, B=$2 build dir, rounds=$3, out=$4
set -u
A=$1; B=$2; R=${3:-5}; OUT=$4
mkdir -p "$OUT"
F='^(grid/reorder/opencl_float32/(10000|100000)/|grid/step/opencl_float32/10000/|cloth/substep/opencl/float32/10000/|cloth/cg_loop/opencl/float32/10000/|step/opencl/float32/symplectic_euler/10000$|grid/reorder/cpu_float32/100000/|step/cpu/float32/symplectic_euler/10000$)'
export OMP_WAIT_POLICY=passive
for r in $(seq 1 $R); do
  for side in A B; do
    d=$A; [ $side = B ] && d=$B
    LD_LIBRARY_PATH=$d $d/bench/drape_bench --benchmark_repetitions=3 --benchmark_filter="$F" --benchmark_format=json > "$OUT/${side}_$r.json" 2>/dev/null
    echo "$side $r $(date +%T) $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/order_and_load.txt"
  done
done
