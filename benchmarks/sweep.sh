#!/usr/bin/env bash
# Sweep parallelism benchmark (issue 6): the same four evaluations (pe-hd-virgin at four cone
# angles of the standard 38 mm feed zone) run by `designer sweep` once with --jobs 1 and once
# with --jobs 2 (one rank each), each in a fresh folder. Prints both wall times and the
# speed-up in evaluations per hour; the target on 2 cores is >= 1.8. Each evaluation's own
# time is printed too: on a noisy VM it varies more than the speed-up does. The wall-time
# ratio includes the end of the --jobs 2 sweep, when one slot has nothing left to run; the
# ratio of the summed evaluation times is the throughput while both slots are busy (what a
# long sweep sees). The default fidelity is fast (about 17 min): smoke evaluations (about
# 6 min in all) are short enough that start-up and timing noise dominate.
# Usage: benchmarks/sweep.sh [build dir] [fidelity]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
fidelity=${2:-fast}
designer=$build/bin/designer
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
args=(sweep --study sweeps/default.toml --set barrel.d_z_max_mm=38 --phi 8,10,12,14 --materials pe-hd-virgin
      --fidelity "$fidelity" --ranks 1 --no-report)

declare -A wall summed
for jobs in 1 2; do
  start=$(date +%s.%N)
  "$designer" "${args[@]}" --jobs "$jobs" --out "$work/j$jobs" > "$work/log$jobs.txt" 2>&1 ||
    { echo "sweep --jobs $jobs failed:"; tail -5 "$work/log$jobs.txt"; exit 1; }
  wall[$jobs]=$(echo "$(date +%s.%N) - $start" | bc)
  evaluation_s=$(python3 -c "
import json, glob
print(' '.join(f\"{json.load(open(f))['total_wall_s']:.1f}\" for f in sorted(glob.glob('$work/j$jobs/runs/*/metrics.json'))))")
  summed[$jobs]=$(echo "$evaluation_s" | tr ' ' '+' | bc)
  printf "jobs %d: wall %6.1f s for 4 evaluations (each: %s s; summed %.1f s)\n" "$jobs" "${wall[$jobs]}" \
    "$evaluation_s" "${summed[$jobs]}"
done
cmp -s "$work/j1/evaluations.csv" "$work/j2/evaluations.csv" && echo "same evaluations.csv with 1 and 2 jobs" ||
  echo "evaluations.csv differs between 1 and 2 jobs"
speedup=$(echo "scale=3; ${wall[1]} / ${wall[2]}" | bc)
busy=$(echo "scale=3; 2 * ${summed[1]} / ${summed[2]}" | bc)
echo "speed-up of 2 concurrent single-rank evaluations over 1: ${speedup}x by wall time, ${busy}x while both" \
  "slots are busy (target >= 1.8 on 2 cores; $(nproc) cores here)"
