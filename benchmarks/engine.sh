#!/usr/bin/env bash
# Engine benchmark (issue 3): particle-timesteps per second for ~5500 spheres being sheared,
# on 1 and 2 MPI ranks, with (a) our two_stage/hysteresis, (b) LIGGGHTS' hooke/hysteresis,
# (c) hertz in our build and in Debian's stock liggghts (if installed: apt-get install
# liggghts), and superquadrics (blockiness 2 2, i.e. sphere-shaped) against spheres.
# Usage: benchmarks/engine.sh [build dir, default build/release] [steps, default 5000]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
steps=${2:-5000}
ours=$(cd "$build/bin" && pwd)/liggghts-designer
stock=$(command -v liggghts || true)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
input=$(pwd)/benchmarks/shear.in

run() {  # run <label> <engine> <ranks> <model> <shape>
  local label=$1 engine=$2 ranks=$3 model=$4 shape=$5
  local dir="$work/${label// /_}-$ranks"
  mkdir -p "$dir"
  local vars=(-var model "$model" -var steps "$steps")
  if [[ $shape == sphere ]]; then
    vars+=(-var style granular -var surface "" -var template particletemplate/sphere -var size "radius constant 0.002"
           -var integrator nve/sphere)
  else
    vars+=(-var style superquadric -var surface "surface superquadric" -var template particletemplate/superquadric
           -var size "shape constant 0.002 0.002 0.002 blockiness constant 2 2" -var integrator "nve/superquadric")
  fi
  (cd "$dir" && mpirun --allow-run-as-root --oversubscribe --bind-to none -np "$ranks" "$engine" -in "$input" \
     "${vars[@]}" -log log.liggghts > screen.txt 2>&1) || { echo "$label ($ranks ranks): FAILED, see below"; tail -3 "$dir/screen.txt"; return; }
  # The last "Loop time of T on P procs for N steps with M atoms" is the timed shear run.
  local loop
  loop=$(grep "^Loop time" "$dir/log.liggghts" | tail -1)
  awk -v label="$label" -v ranks="$ranks" '{ t = $4; n = $9; m = $12; printf "%-34s %5d %8d %9.2f %12.3g\n", label, ranks, m, t, m * n / t }' <<<"$loop"
}

printf "%-34s %5s %8s %9s %12s\n" "case" "ranks" "atoms" "loop s" "part-steps/s"
for ranks in 1 2; do
  run "ours: two_stage/hysteresis" "$ours" "$ranks" two_stage/hysteresis sphere
  run "ours: hooke/hysteresis" "$ours" "$ranks" hooke/hysteresis sphere
  run "ours: hertz" "$ours" "$ranks" hertz sphere
  if [[ -n "$stock" ]]; then run "stock Debian: hertz" "$stock" "$ranks" hertz sphere; fi
done
run "ours: hertz, superquadric 2/2" "$ours" 1 hertz superquadric
run "ours: two_stage, superquadric 2/2" "$ours" 1 two_stage/hysteresis superquadric
[[ -n "$stock" ]] || echo "(Debian's stock liggghts is not installed: apt-get install liggghts for the comparison)"
