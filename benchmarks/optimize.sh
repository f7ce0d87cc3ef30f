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
for noise in 0.02 0.005; do
  "$build/bin/designer" bench optimize --trials "$trials" --noise "$noise"
  echo
done
