#!/usr/bin/env bash
# Calibration benchmark (issue 4): wall time of one compression simulation and one
# bulk-density simulation at the default fidelity (fast), on 1 and 2 MPI ranks, for the
# shapes given (spheres by default; superquadrics take about 5x longer). Runs in a scratch
# folder, so nothing is re-used from earlier runs.
# Usage: benchmarks/calibration.sh [build dir] [material] [shapes]
#   e.g. benchmarks/calibration.sh build/release pe-hd-virgin "sphere superquadric"
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
material=${2:-pe-hd-virgin}
shapes=${3:-sphere}
designer=$build/bin/designer
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

printf "%-14s %-13s %5s %9s %10s  %s\n" "test" "shape" "ranks" "wall s" "particles" "result"
for shape in $shapes; do
  for ranks in 1 2; do
    out=$work/$shape-$ranks
    start=$(date +%s.%N)
    line=$("$designer" calibrate compression --material "$material" --shape "$shape" --ranks "$ranks" --out "$out" 2>/dev/null |
      grep "^compression of" || echo "FAILED")
    end=$(date +%s.%N)
    atoms=$(grep -h "Loop time" "$out"/*/compression-*/*/log.liggghts 2>/dev/null | tail -1 | awk '{print $12}')
    printf "%-14s %-13s %5d %9.1f %10s  %s\n" compression "$shape" "$ranks" "$(echo "$end - $start" | bc)" "${atoms:-?}" \
      "$(sed 's/.*: \(.* g in the cup\).*\(error vs.*\)/\1, \2/' <<<"$line")"
    # One seed (the command runs three at fast): its own line gives wall time and particles.
    seed_line=""
    while IFS= read -r line; do
      if [[ $line == *"g/cm3 ("* ]]; then seed_line=$line; break; fi
    done < <("$designer" calibrate bulk-density --material "$material" --shape "$shape" --ranks "$ranks" \
               --out "$work/bulk-$shape-$ranks" 2>/dev/null)
    pkill -INT -f "designer calibrate bulk-density --material $material --shape $shape --ranks $ranks" || true
    # "  0.5414 g/cm3 (2541 particles, 43.6 s)"
    read -r rho particles wall <<<"$(sed 's/^ *\([0-9.]*\) g\/cm3 (\([0-9]*\) particles, \([0-9.]*\) s.*/\1 \2 \3/' <<<"$seed_line")"
    printf "%-14s %-13s %5d %9s %10s  %s\n" bulk-density "$shape" "$ranks" "${wall:-FAILED}" "${particles:-?}" \
      "${rho:+one seed: $rho g/cm3}"
  done
done
