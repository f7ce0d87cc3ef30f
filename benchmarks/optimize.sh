#!/usr/bin/env bash
# Optimiser efficiency benchmark (issue 7): how many evaluations `designer optimize` needs to
# locate R = 1 for phi_Z in 5..15° compared with a 1° grid sweep (11 points), on the analytic
# estimate with added noise: the DEM's size at `fast` (sd 0.02 in R) and a quarter of it (what
# about 16 replicates or a 4 x tighter interval would give). Milliseconds per evaluation, so
# many noise realisations are cheap. The DEM version of the same count (hours at `fast`) is
# `designer optimize --vary phi_z_deg=5:15` on a study whose R crosses 1.
# Usage: benchmarks/optimize.sh [build dir] [trials]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
trials=${2:-200}
# Two ways to run the search: the defaults (stop once |R - 1| is within the noise) and a fixed
# budget of 4 designs (36 % of the grid's 11; no early stop), whose answer is the local
# line's R = 1.
for noise in 0.02 0.005; do
  echo "== noise $noise, default settings"
  "$build/bin/designer" bench optimize --trials "$trials" --noise "$noise"
  echo
  echo "== noise $noise, a budget of 4 designs (--max-evals 4 --r-tol 0.001)"
  "$build/bin/designer" bench optimize --trials "$trials" --noise "$noise" --max-evals 4 --r-tol 0.001
  echo
done
