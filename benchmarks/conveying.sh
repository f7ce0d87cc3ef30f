#!/usr/bin/env bash
# Conveying benchmark (issue 5): the default `fast` evaluation of the default study, on the
# ranks given (default "2", as the issue asks; "1 2" for both). Prints wall time, particles,
# particle-steps per second of the engine and the share of wall time spent outside LIGGGHTS
# (geometry, meshing, case writing, parsing, analysis). Runs in a scratch folder, so nothing
# is re-used from earlier runs (and the meshes are built each time).
# Usage: benchmarks/conveying.sh [build dir] [material] [ranks] [fidelity]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
material=${2:-pe-hd-virgin}
ranks_list=${3:-2}
fidelity=${4:-fast}
designer=$build/bin/designer
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

printf "%-14s %5s %8s %8s %9s %9s %10s %13s  %s\n" material ranks wall_s engine_s outside revs particles \
  particle-steps/s "m_rev g/rev"
for ranks in $ranks_list; do
  out=$work/r$ranks
  "$designer" simulate --study sweeps/default.toml --material "$material" --fidelity "$fidelity" --ranks "$ranks" \
    --out "$out" > "$work/log-$ranks.txt" 2>&1 || true
  metrics=$(ls "$out"/runs/*/metrics.json 2>/dev/null | head -1)
  if [[ -z "$metrics" ]]; then echo "FAILED (ranks $ranks):"; tail -5 "$work/log-$ranks.txt"; continue; fi
  python3 - "$metrics" "$material" "$ranks" <<'PY'
import json, sys
m = json.load(open(sys.argv[1]))
outside = (m["total_wall_s"] - m["engine_wall_s"]) / m["total_wall_s"]
rate = m["particle_steps"] / m["engine_wall_s"]
value = f'{m["m_rev_g"]:.3f} ± {m["m_rev_ci95_g"]:.3f}' if m["status"] == "ok" else m["status"] + ": " + m["reason"]
print(f'{sys.argv[2]:<14} {sys.argv[3]:>5} {m["total_wall_s"]:8.1f} {m["engine_wall_s"]:8.1f} {100*outside:8.2f}% '
      f'{m["revolutions"]:9.2f} {m["particles_in_domain"]:10.0f} {rate:13.3g}  {value}')
PY
done
