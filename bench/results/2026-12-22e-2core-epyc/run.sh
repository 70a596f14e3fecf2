#!/bin/sh
# The driver as run (bench/results/2026-12-22e-2core-epyc/README.md). A: the tree before
# this work (main b4104c1's cpu backend, this branch's drape_bullet_compare), B: hA-25.
# Both binaries print Bullet's btSoftBody beside their own cases, in the same process.
# The reference is main's float64 cg_tolerance 1e-10 cold run, written once by A.
set -u
A=${A:-/tmp/wtA_base/drape_bullet_compare}
B=${B:-/tmp/wtA_runs/new_bench}
REF=${REF:-/tmp/wtA_runs/ref_old.txt}
OUT=${OUT:-.}
export OMP_NUM_THREADS=1 OMP_WAIT_POLICY=passive
A_CASES=f32:1e-1:warm,f32:1e-2:warm,f32:1e-4:warm
B_CASES=f32:3e-1:warm,f32:1e-1:warm,f32:3e-2:warm,f32:1e-2:warm,f32:1e-3:warm,f32:1e-4:warm,f32:1e-4:cold,f64:1e-1:warm,f64:1e-4:warm
stamp() { echo "$1 $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)" >> "$OUT/order_and_load.txt"; }
for round in 1 2 3; do
  if [ $((round % 2)) -eq 1 ]; then order="A B"; else order="B A"; fi
  for who in $order; do
    stamp "round $round $who start"
    if [ "$who" = A ]; then
      "$A" 1 --reference "$REF" --cases "$A_CASES" > "$OUT/A_round$round.txt" 2>&1
    else
      "$B" 1 --reference "$REF" --cases "$B_CASES" > "$OUT/B_round$round.txt" 2>&1
    fi
    stamp "round $round $who end"
  done
done
# Where the time goes: each binary's phases on its final states (one process each).
stamp "phases A start"
"$A" 1 --reference "$REF" --cases f32:1e-1:warm,f32:1e-4:warm --phases --no-bullet > "$OUT/A_phases.txt" 2>&1
stamp "phases B start"
"$B" 1 --reference "$REF" --cases f32:1e-1:warm,f32:1e-2:warm,f32:1e-4:warm --phases --no-bullet > "$OUT/B_phases.txt" 2>&1
# Two threads (B only; the results are bitwise the one-thread ones).
stamp "B 2 threads start"
OMP_NUM_THREADS=2 "$B" 1 --reference "$REF" --cases f32:1e-1:warm,f32:1e-2:warm > "$OUT/B_2threads.txt" 2>&1
stamp "end"
