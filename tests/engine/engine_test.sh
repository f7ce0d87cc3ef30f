#!/usr/bin/env bash
# The real engine: designer doctor sees superquadrics, and a small granular run (300
# spheres settling in a box) completes with no lost atoms and decaying kinetic energy.
# Usage: engine_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"

doctor=$("$designer" doctor 2>&1) && grep -q "superquadrics: yes" <<<"$doctor" && grep -q "LIGGGHTS-PUBLIC 3.8.0" <<<"$doctor" &&
  grep -q "our model:     yes" <<<"$doctor" &&
  pass doctor || { fail doctor; echo "$doctor"; }
if command -v liggghts > /dev/null; then  # Debian's stock binary, if installed, lacks both
  DESIGNER_LIGGGHTS=$(command -v liggghts) "$designer" doctor > "$work/stock.txt" 2>&1
  [[ $? -eq 1 ]] && grep -q "our model:     NO" "$work/stock.txt" && pass doctor_stock_engine || fail doctor_stock_engine
fi
DESIGNER_LIGGGHTS=/nonexistent "$designer" doctor > "$work/missing.txt" 2>&1
[[ $? -eq 1 ]] && grep -q "NOT USABLE" "$work/missing.txt" && pass doctor_missing_engine || fail doctor_missing_engine

engine=$(cd "$(dirname "$designer")" && pwd)/liggghts-designer
for model in hertz two_stage/hysteresis; do
  name=settle_${model//\//_}
  mkdir -p "$work/$name"
  (cd "$work/$name" && "$engine" -in "$source_dir/tests/engine/settle.in" -var model "$model" -log log.liggghts > screen.txt 2>&1)
  status=$?
  [[ $status -eq 0 ]] && pass "$name runs" || { fail "$name runs (exit $status)"; tail -5 "$work/$name/screen.txt"; }
  # Thermo rows: step atoms kinetic-energy.
  awk '$1 ~ /^[0-9]+$/ && NF == 3 {print}' "$work/$name/log.liggghts" > "$work/$name/thermo.txt"
  last_atoms=$(tail -1 "$work/$name/thermo.txt" | awk '{print $2}')
  [[ "$last_atoms" == 300 ]] && pass "$name no lost atoms" || fail "$name no lost atoms (last row: $(tail -1 "$work/$name/thermo.txt"))"
  # Settling: the final kinetic energy is below a tenth of the peak, and no row is NaN.
  awk '{ if ($3 > peak) peak = $3; last = $3; if ($3 != $3 + 0) bad = 1 } END { exit !(peak > 0 && last < 0.1 * peak && !bad) }' \
    "$work/$name/thermo.txt" && pass "$name energy decays" || { fail "$name energy decays"; cat "$work/$name/thermo.txt"; }
done

finish
