#!/bin/bash
# The three runs of this folder, as run: drape after (hD-22 at 2d67154) and drape before
# (main at d5083df), Release builds of those two trees given as the two arguments, against
# Debian's LAMMPS (lmp on the PATH), interleaved. run1 and run2: 1000 steps; run3: 2000.
#   run.sh AFTER/drape BEFORE/drape
set -e
after=$(realpath "$1") before=$(realpath "$2")
here=$(cd "$(dirname "$0")" && pwd)
for run in run1:1000 run2:1000 run3:2000; do
  dir=${run%%:*} steps=${run##*:}
  mkdir -p "$here/$dir" && cd "$here/$dir"
  (uptime; date -u) > load_before.txt
  python3 "$here/../../../lammps/run_lattice.py" --drape "$after" --drape-before "$before" \
    --sides 22 47 --threads 1 2 --short 200 --long "$steps" --rounds 3 --wait-policy passive \
    --work "${TMPDIR:-/tmp}/drape_lammps_work" --out . > run.log 2> rounds.log
done
