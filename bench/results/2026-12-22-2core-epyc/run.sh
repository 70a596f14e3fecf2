#!/bin/bash
# Interleaved A/B: A = wtD HEAD (list + fix), B = same tree without the list.
A=/work/wtD/build/bench/drape_bench
B=/work/wtD/build/abB/build/bench/drape_bench
log=order_and_load.txt
: > $log
run() { # prog tag side threads round
  echo "$(date +%T) start $2 side=$3 threads=$4 round=$5 load: $(cut -d' ' -f1-3 /proc/loadavg)" >> $log
  OMP_WAIT_POLICY=passive OMP_NUM_THREADS=$4 $1 --benchmark_filter="dem_lattice/cpu_float64/$3/" \
    --benchmark_out=${2}_${3}_t${4}_r${5}.json --benchmark_out_format=json > /dev/null 2>>$log
  echo "$(date +%T) end   $2 load: $(cut -d' ' -f1-3 /proc/loadavg)" >> $log
}
for r in 1 2 3; do
  for t in 1 2; do
    if [ $((r % 2)) = 1 ]; then run $A list 22 $t $r; run $B nolist 22 $t $r; else run $B nolist 22 $t $r; run $A list 22 $t $r; fi
  done
done
for r in 1 2; do
  for t in 1 2; do
    if [ $((r % 2)) = 1 ]; then run $A list 47 $t $r; run $B nolist 47 $t $r; else run $B nolist 47 $t $r; run $A list 47 $t $r; fi
  done
done
echo done >> $log
