#!/bin/sh
# Rebalancing and per-rank checkpoints on 2 ranks (README.md here): three runs of the
# drifting pile, run from the repository root after building build/drape.
set -e
here=$(dirname "$0")
out=${TMPDIR:-/tmp}/drape-rebalance-bench
rm -rf "$out"
export OMP_NUM_THREADS=1 OMPI_MCA_btl=self,vader
for args in "--rebalance-threshold 1.1" "--rebalance-threshold 0" "--checkpoint-every 100"; do
  name=$(echo "$args" | tr -c 'a-z0-9.\n' '_')
  echo "== $args (load $(cut -d' ' -f1 /proc/loadavg))"
  /usr/bin/time -f "wall %e s" mpirun -np 2 --oversubscribe build/drape run "$here/drift_33k.json" \
    --format none --out "$out/$name" $args
  ls -l "$out/$name" | grep checkpoint || true
done
