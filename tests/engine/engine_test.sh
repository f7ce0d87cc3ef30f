#!/usr/bin/env bash
# The real engine: designer doctor sees superquadrics, and a small granular run (300
# spheres settling in a box) completes with no lost atoms and decaying kinetic energy.
# Usage: engine_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0
failed=0
pass() { echo "ok   $1"; passed=$((passed + 1)); }
fail() { echo "FAIL $1"; failed=$((failed + 1)); }

doctor=$("$designer" doctor 2>&1) && grep -q "superquadrics: yes" <<<"$doctor" && grep -q "LIGGGHTS-PUBLIC 3.8.0" <<<"$doctor" &&
  pass doctor || { fail doctor; echo "$doctor"; }
DESIGNER_LIGGGHTS=/nonexistent "$designer" doctor > "$work/missing.txt" 2>&1
[[ $? -eq 1 ]] && grep -q "NOT USABLE" "$work/missing.txt" && pass doctor_missing_engine || fail doctor_missing_engine

engine=$(dirname "$designer")/liggghts-designer
(cd "$work" && "$engine" -in "$source_dir/tests/engine/settle.in" -log log.liggghts > screen.txt 2>&1)
status=$?
[[ $status -eq 0 ]] && pass settle_runs || { fail "settle_runs (exit $status)"; tail -5 "$work/screen.txt"; }
# Thermo rows: step atoms kinetic-energy.
awk '$1 ~ /^[0-9]+$/ && NF == 3 {print}' "$work/log.liggghts" > "$work/thermo.txt"
last_atoms=$(tail -1 "$work/thermo.txt" | awk '{print $2}')
[[ "$last_atoms" == 300 ]] && pass no_lost_atoms || fail "no_lost_atoms (last row: $(tail -1 "$work/thermo.txt"))"
# Settling: the final kinetic energy is below a tenth of the peak.
awk '{ if ($3 > peak) peak = $3; last = $3 } END { exit !(peak > 0 && last < 0.1 * peak) }' "$work/thermo.txt" &&
  pass energy_decays || { fail energy_decays; cat "$work/thermo.txt"; }

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
