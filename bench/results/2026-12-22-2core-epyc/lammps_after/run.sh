#!/bin/bash
# The three runs of this folder, as run: drape after (hD-22 at 2d67154, cpu_reference as
# committed there) and drape before (main's d5083df) against Debian's LAMMPS, interleaved.
# /tmp/wtD_final/drape and /tmp/wtD_base/drape were Release builds of those two trees.
set -e
here=$(cd "$(dirname "$0")" && pwd)
for run in run1 run2; do
  mkdir -p "$here/$run" && cd "$here/$run"
  (uptime; date -u) > load_before.txt
  python3 "$here/../../../lammps/run_lattice.py" --drape /tmp/wtD_final/drape --drape-before /tmp/wtD_base/drape \
    --sides 22 47 --threads 1 2 --short 200 --long 1000 --rounds 3 --wait-policy passive \
    --work /tmp/wtD_lammps_work --out . > run.log 2> rounds.log
done
# run3: issue 22's 2000 steps.
mkdir -p "$here/run3" && cd "$here/run3"
(uptime; date -u) > load_before.txt
python3 "$here/../../../lammps/run_lattice.py" --drape /tmp/wtD_final/drape --drape-before /tmp/wtD_base/drape \
  --sides 22 47 --threads 1 2 --short 200 --long 2000 --rounds 3 --wait-policy passive \
  --work /tmp/wtD_lammps_work --out . > run.log 2> rounds.log
