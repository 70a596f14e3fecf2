#!/usr/bin/env bash
# Runs on the GPU machine: NVIDIA's particles sample against drape on the same start and
# the same card, one row per N (tools/gpu/anchor_pack.sh builds both inputs). drape's
# per-step time is whole-process wall time at two step counts, differenced, so start-up,
# the scene build and the first and last frames cancel and the planes, the collider
# sphere and the instability check stay in. Prints a markdown table; logs to $OUT.
set -uo pipefail
carry="${DRAPE_CARRY:-.device-carry}"
anchor="${ANCHOR_DIR:-.anchor}"
out="${OUT:-/tmp/drape-anchor}"; mkdir -p "$out"
drape() { "$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$carry/bin/drape" "$@"; }
now() { date +%s.%N; }
# wall seconds of one run of SCENE for STEPS steps
wall() {
  local t0 t1; t0=$(now)
  drape run "$1" --backend cuda --steps "$2" --format none --quiet --overwrite --out "$out/run" >>"$out/drape.log" 2>&1 || echo "drape failed: $1 $2" >&2
  t1=$(now); awk -v a="$t0" -v b="$t1" 'BEGIN{print b - a}'
}
# µs per step: the smaller of two (long - short) differences
per_step() {
  local s=$2 l=$3 best=""
  for rep in 1 2; do
    local a b d
    a=$(wall "$1" "$s"); b=$(wall "$1" "$l")
    d=$(awk -v a="$a" -v b="$b" -v s="$s" -v l="$l" 'BEGIN{print (b - a) * 1e6 / (l - s)}')
    best=$(awk -v d="$d" -v b="${best:-1e300}" 'BEGIN{print (d < b) ? d : b}')
  done
  printf "%.1f" "$best"
}
# The skin scene without the neighbour list (contacts.neighbour_list false): the cell scan
# in every step, for the list's share of the difference.
scan_scene() {
  local f="$out/$(basename "$1" .json)_scan.json"
  sed 's/"skin"/"neighbour_list": false, "skin"/' "$1" >"$f"
  echo "$f"
}
echo "| N | sample µs/step | drape grid | drape hashed_grid | drape grid + skin | drape grid + skin, no list | best ratio (sample / drape) |"
echo "|---|---|---|---|---|---|---|"
for side in 10 22 47 64 100; do
  n=$((side * side * side))
  case $side in 10|22) s=1000 l=6000;; 47) s=500 l=3000;; *) s=200 l=1200;; esac
  sample=$("$carry/lib/ld-linux-x86-64.so.2" --library-path "$carry/lib" "$anchor/cuda_particles" "$n" 200 | tee -a "$out/sample.log" | sed -n 's/.*us_per_step_min=\([0-9.]*\).*/\1/p')
  g=$(per_step "$anchor/scenes/s${side}_grid.json" $s $l)
  h=$(per_step "$anchor/scenes/s${side}_hashed_grid.json" $s $l)
  k=$(per_step "$anchor/scenes/s${side}_grid_skin.json" $s $l)
  c=$(per_step "$(scan_scene "$anchor/scenes/s${side}_grid_skin.json")" $s $l)
  best=$(printf "%s\n%s\n%s\n%s\n" "$g" "$h" "$k" "$c" | sort -g | head -1)
  awk -v n="$n" -v sm="$sample" -v g="$g" -v h="$h" -v k="$k" -v c="$c" -v b="$best" \
    'BEGIN{printf "| %d | %s | %s | %s | %s | %s | %.2f× |\n", n, sm, g, h, k, c, sm / b}'
done
