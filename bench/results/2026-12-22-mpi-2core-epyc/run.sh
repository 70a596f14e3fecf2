#!/usr/bin/env bash
# 1 vs 2 ranks on the 1e5-sphere DEM pile (pile_1e5.json: 200 steps, symplectic Euler,
# contacts.skin 2 mm), interleaved rounds; each run's wall time (whole command, MPI start
# included), stats.json's wall_seconds (from the scene load on), the summary line (halo
# rebuilds, bytes exchanged) and the load average go to results.txt.
# usage: run.sh DRAPE ROUNDS
set -euo pipefail
drape=$1; rounds=${2:-3}
here=$(cd "$(dirname "$0")" && pwd)
out=$(mktemp -d)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_btl=self,vader OMP_WAIT_POLICY=passive
one() {  # label, command...
  local label=$1; shift
  local t0 t1 load
  load=$(cut -d' ' -f1 /proc/loadavg)
  t0=$(date +%s.%N)
  local line
  line=$("$@" 2>&1 | tail -1)
  t1=$(date +%s.%N)
  local ws
  ws=$(python3 -c "import json,sys; print(json.load(open('$out/o/stats.json'))['wall_seconds'])")
  printf '%s\twall %.2f s\tstats wall_seconds %.2f\tload %s\t%s\n' "$label" "$(echo "$t1 - $t0" | bc)" "$ws" "$load" "$line"
}
for r in $(seq 1 "$rounds"); do
  one "r$r 1 rank x 1 thread " env OMP_NUM_THREADS=1 "$drape" run "$here/pile_1e5.json" --out "$out/o" --overwrite --format none
  one "r$r 2 ranks x 1 thread" mpirun -np 2 --oversubscribe -x OMP_NUM_THREADS=1 "$drape" run "$here/pile_1e5.json" --out "$out/o" --overwrite --format none
  one "r$r 1 rank x 2 threads" env OMP_NUM_THREADS=2 "$drape" run "$here/pile_1e5.json" --out "$out/o" --overwrite --format none
done
rm -rf "$out"
