#!/usr/bin/env bash
# Engine benchmark (issue 3): particle-timesteps per second for ~5500 spheres being sheared,
# on 1 and 2 MPI ranks, with (a) our two_stage/hysteresis, (b) LIGGGHTS' hooke/hysteresis,
# (c) hertz in our build and in Debian's stock liggghts (if installed: apt-get install
# liggghts), and superquadrics (blockiness 2 2, i.e. sphere-shaped) against spheres.
# Usage: benchmarks/engine.sh [build dir, default build/release] [steps, default 5000] [rounds, default 5]
# This VM's speed drifts by 20 % within minutes, more than the differences measured here, so
# each round runs every sphere case once, in a new random order, and the ratios are taken
# within a round (neighbours in time) and summarised by their median over the rounds.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
steps=${2:-5000}
rounds=${3:-5}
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
     "${vars[@]}" -log log.liggghts < /dev/null > screen.txt 2>&1) || { echo "$label ($ranks ranks): FAILED, see below"; tail -3 "$dir/screen.txt"; return; }
  # The last "Loop time of T on P procs for N steps with M atoms" is the timed shear run.
  local loop
  loop=$(grep "^Loop time" "$dir/log.liggghts" | tail -1)
  awk -v label="$label" -v ranks="$ranks" -v round="${round:-1}" \
    '{ t = $4; n = $9; m = $12; printf "%-34s %5d %5d %8d %9.2f %12.3g\n", label, ranks, round, m, t, m * n / t }' <<<"$loop" \
    | tee -a "$work/rows.txt"
}

printf "%-34s %5s %5s %8s %9s %12s\n" "case" "ranks" "round" "atoms" "loop s" "part-steps/s"
cases=("ours: two_stage/hysteresis|$ours|two_stage/hysteresis" "ours: hooke/hysteresis|$ours|hooke/hysteresis"
       "ours: hertz|$ours|hertz")
[[ -n "$stock" ]] && cases+=("stock Debian: hertz|$stock|hertz")
for ranks in 1 2; do
  for round in $(seq 1 "$rounds"); do
    while IFS='|' read -r label engine model; do
      run "$label" "$engine" "$ranks" "$model" sphere
    done < <(printf '%s\n' "${cases[@]}" | shuf)
  done
done
round=1
run "ours: hertz, superquadric 2/2" "$ours" 1 hertz superquadric
run "ours: two_stage, superquadric 2/2" "$ours" 1 two_stage/hysteresis superquadric
[[ -n "$stock" ]] || echo "(Debian's stock liggghts is not installed: apt-get install liggghts for the comparison)"

# Summary: median particle-steps/s per case, and the targets' ratios within each round.
python3 - "$work/rows.txt" <<'PY'
import statistics, sys
rows = {}
for line in open(sys.argv[1]):
    label, rest = line[:34].strip(), line[34:].split()
    ranks, rnd, rate = int(rest[0]), int(rest[1]), float(rest[4])
    rows.setdefault((label, ranks), {})[rnd] = rate
print("\nmedian over rounds")
for (label, ranks), by_round in rows.items():
    print(f"{label:34s} {ranks:5d} {statistics.median(by_round.values()):12.3g}  ({len(by_round)} rounds)")
def ratio(name, top, bottom, target):
    for ranks in (1, 2):
        a, b = rows.get((top, ranks)), rows.get((bottom, ranks))
        r = sorted(a[k] / b[k] for k in a if k in b) if a and b else []
        if not r: continue
        met = "met" if statistics.median(r) >= target else "NOT met"
        print(f"{name} {ranks} rank(s): median {statistics.median(r):.3f} (min {r[0]:.3f}, max {r[-1]:.3f}, "
              f"{sum(x >= target for x in r)}/{len(r)} rounds >= {target}), target {target}: {met}")
print()
ratio("(a) two_stage / hooke/hysteresis", "ours: two_stage/hysteresis", "ours: hooke/hysteresis", 0.9)
ratio("(c) ours / stock, hertz      ", "ours: hertz", "stock Debian: hertz", 1.0)
sq, sp = rows.get(("ours: hertz, superquadric 2/2", 1)), rows.get(("ours: hertz", 1))
if sq and sp:
    print(f"superquadrics cost {statistics.median(sp.values()) / sq[1]:.1f} x the time of spheres (hertz, 1 rank)")
PY
