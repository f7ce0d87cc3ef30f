#!/usr/bin/env bash
# designer estimate and designer optimize with the real engine at smoke fidelity: bad input
# exits 2 and writes nothing; the analytic estimate prints m_rev and R; a one-parameter
# optimisation (phi_Z on the 38 mm feed zone) finishes with replicates, the standard feed
# zone and its report (STEP/STL/GLB, 3D view); killed with -9 after its first design and run
# again, it replays the journal and completes; run once more, it repeats no simulation; run
# with --speeds, it adds the process window without repeating the search; designer report
# rebuilds the optimum report from the results tree; with --screen analytic the DEM search
# starts where the analytic estimate put it.
# Usage: optimize_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"
study=$source_dir/sweeps/default.toml

# --- the analytic estimate -------------------------------------------------------------------
"$designer" estimate --study "$study" > "$work/estimate.txt" 2>&1 &&
  grep -q "^  pe-hd-virgin " "$work/estimate.txt" && grep -q "^R (pe-hd) = " "$work/estimate.txt" &&
  pass "designer estimate: m_rev per material and R" || { fail "estimate"; cat "$work/estimate.txt"; }
r10=$("$designer" estimate --study "$study" --phi 10 | sed -n 's/^R (pe-hd) = \([0-9.]*\).*/\1/p')
r15=$("$designer" estimate --study "$study" --phi 15 | sed -n 's/^R (pe-hd) = \([0-9.]*\).*/\1/p')
python3 -c "import sys; sys.exit(0 if float('$r15') > float('$r10') else 1)" &&
  pass "estimate: a steeper cone raises R ($r10 at 10°, $r15 at 15°)" || fail "estimate trend ($r10, $r15)"
"$designer" estimate --study "$study" --thrust-mpa -1 > "$work/bad-estimate.txt" 2>&1
[[ $? -eq 2 ]] && grep -q -- "--thrust-mpa" "$work/bad-estimate.txt" && pass "estimate: bad --thrust-mpa exits 2" ||
  { fail "estimate bad input"; cat "$work/bad-estimate.txt"; }

# --- bad input: exit 2, the parameter named, nothing written ---------------------------------------
args=(optimize --study "$study" --set barrel.d_z_max_mm=38 --fidelity smoke --jobs 2 --ranks 1)
bad "nothing varied" "--vary"
bad "no bounds" "--phi" --phi 10
bad "unknown algorithm" "--algorithm" --phi 5:15 --algorithm newton
bad "budget" "--max-evals" --phi 5:15 --max-evals 1
bad "one material" "--materials" --phi 5:15 --materials pe-hd-virgin
bad "unknown parameter" "--vary" --vary no_such_key=1:2
bad "bound out of range" "barrel.phi_z_deg" --vary phi_z_deg=5:95
bad "screw speeds" "--speeds" --phi 5:15 --speeds 50,500

# --- a smoke optimisation of phi_Z, killed after its first design and run again --------------------
out=$work/opt
run=("${args[@]}" --vary phi_z_deg=8:12 --max-evals 4 --replicates 2 --r-tol 0.001 --out "$out")
"$designer" "${run[@]}" > "$work/first.txt" 2>&1 &
pid=$!
for _ in $(seq 1 900); do
  grep -q "^  R = " "$work/first.txt" && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 1
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
# Its children (CAD workers, designer simulate and the engine) die with it: the study lock is
# free again within seconds.
for _ in $(seq 1 30); do
  flock -n "$out/.lock" true 2>/dev/null && break
  sleep 1
done
flock -n "$out/.lock" true && pass "kill -9: the study lock is free again" || fail "the study lock is still held"
journal=$(ls "$out"/optimize/*/journal.jsonl 2>/dev/null | head -1)
[[ -n $journal && $(wc -l < "$journal") -ge 1 && -z $(ls "$out"/optimize/*/result.json 2>/dev/null) ]] &&
  pass "killed after its first design, before the end: the journal has it" ||
  { fail "journal after kill"; cat "$work/first.txt"; }

"$designer" "${run[@]}" > "$work/resumed.txt" 2>&1
status=$?
python3 - "$out" <<'PY' && pass "resumed: 4 designs, 2 replicates, R with a CI, the trace in bounds" || { fail "optimize result (exit $status)"; cat "$work/resumed.txt"; }
import json, glob, math, sys
folder = json.load(open(sys.argv[1] + "/optimize/latest.json"))["folder"]
r = json.load(open(f"{sys.argv[1]}/optimize/{folder}/result.json"))
assert len(r["trace"]) == 4, len(r["trace"])
assert len(r["replicates"]) == 2
assert r["r"] is not None and r["r"] > 0 and r["r_ci"] is not None and r["r_ci"] > 0
for t in r["trace"]:
    assert 8 <= t["x"][0] <= 12, t
    assert t["result"]["ok"] or t["objective"] == 1.0
# The optimum is the best evaluated design of the trace.
best = min((t for t in r["trace"] if t["result"]["ok"]), key=lambda t: t["objective"])
assert best["x"] == r["x_best"], (best["x"], r["x_best"])
PY
[[ $status -eq 0 ]] && grep -Eq "search: 4 evaluations \(([1-9]) replayed from the journal\)" "$work/resumed.txt" &&
  pass "the resumed run replayed the journal ($(grep -o '[0-9] replayed' "$work/resumed.txt"))" ||
  { fail "replay after kill"; cat "$work/resumed.txt"; }
grep -q "^standard feed zone" "$work/resumed.txt" && grep -q "^optimum: barrel.phi_z_deg = " "$work/resumed.txt" &&
  pass "prints the optimum and the standard feed zone" || fail "optimum lines"
for f in report/optimum/index.html report/optimum/figures/design_space.svg report/optimum/figures/trace_objective.svg \
         report/optimum/figures/view_3d.svg report/optimum/figures/half_section.svg report/optimum/cad/cad/barrel.step \
         report/optimum/cad/meshes/screw.stl report/optimum/cad/meshes/screw.glb report/optimum/optimum.toml; do
  [[ -s "$out/$f" ]] || { fail "missing $f"; missing=1; }
done
[[ -z ${missing:-} ]] && pass "optimum report: figures, 3D view, STEP/STL/GLB, the optimum's study file"
[[ -z $(find "$out" -name '*.partial*' -o -name '*.tmp*') ]] && pass "nothing half-written left" ||
  fail "half-written files: $(find "$out" -name '*.partial*' -o -name '*.tmp*')"
"$designer" export --study "$out/report/optimum/optimum.toml" --out "$work/again-geom" --format stl > /dev/null 2>&1 &&
  pass "the optimum's study file is a valid study (designer export reads it)" || fail "optimum.toml"

cp "$out"/optimize/*/trace.csv "$work/trace-1.csv"
runs_before=$(ls -d "$out"/runs/*/ | wc -l)
start=$(date +%s)
"$designer" "${run[@]}" --no-report > "$work/third.txt" 2>&1
elapsed=$(( $(date +%s) - start ))
grep -q "search: 4 evaluations (4 replayed" "$work/third.txt" && cmp -s "$work/trace-1.csv" "$out"/optimize/*/trace.csv &&
  [[ $(ls -d "$out"/runs/*/ | wc -l) -eq $runs_before ]] && (( elapsed < 120 )) &&
  pass "run again: every design replayed, no simulation, the same trace.csv (${elapsed} s)" ||
  { fail "third run (${elapsed} s)"; cat "$work/third.txt"; diff "$work/trace-1.csv" "$out"/optimize/*/trace.csv; }

# The process window, added by a re-run: the search is replayed, only the new speed runs
# (both materials of the optimum, which on this 38 mm study is also the standard feed zone),
# and the report shows it.
"$designer" "${run[@]}" --speeds 100,150 > "$work/window.txt" 2>&1
status=$?
new_runs=$(( $(ls -d "$out"/runs/*/ | wc -l) - runs_before ))
svg=$out/report/optimum/figures/process_window.svg
[[ $status -eq 0 && $new_runs -eq 2 ]] && grep -q "virgin, optimum" "$svg" && grep -q "regrind, optimum" "$svg" &&
  ! grep -q "standard (38 mm)" "$svg" && grep -q "The optimum is the standard feed zone" "$out/report/optimum/index.html" &&
  grep -q "<tr><td>150</td>" "$out/report/optimum/index.html" && grep -q "<tr><td>100</td>" "$out/report/optimum/index.html" &&
  pass "process window: 100 rpm from the cache, 150 rpm in 2 new runs, plot and table (the optimum drawn once)" ||
  { fail "process window (exit $status, $new_runs new runs)"; cat "$work/window.txt"; }

# designer report rebuilds the optimum report from the results tree alone: the same figures.
cp "$svg" "$work/window-1.svg"
cp "$out/report/optimum/figures/design_space.svg" "$work/space-1.svg"
rm -rf "$out/report"
"$designer" report "$out" --no-pdf > "$work/rebuild.txt" 2>&1
status=$?
[[ $status -eq 0 && -s "$out/report/optimum/index.html" ]] && cmp -s "$svg" "$work/window-1.svg" &&
  cmp -s "$out/report/optimum/figures/design_space.svg" "$work/space-1.svg" &&
  [[ -s "$out/report/optimum/cad/cad/barrel.step" ]] &&
  pass "designer report rebuilds the optimum report (same figures, CAD files)" ||
  { fail "designer report (exit $status)"; cat "$work/rebuild.txt"; }
"$designer" report "$work" > "$work/no-results.txt" 2>&1
[[ $? -eq 2 ]] && grep -q "is not a results folder" "$work/no-results.txt" &&
  pass "designer report on a folder without results exits 2" || { fail "report on no results"; cat "$work/no-results.txt"; }

# --- screening: the analytic model first, the DEM search starts at its answer ---------------------
screened=$work/screened
"$designer" "${args[@]}" --vary phi_z_deg=8:12 --screen analytic --max-evals 3 --replicates 1 --no-standard \
  --out "$screened" > "$work/screen.txt" 2>&1
status=$?
python3 - "$screened" <<'PY' && [[ $status -eq 0 ]] && grep -q "^screening with the analytic model: " "$work/screen.txt" && pass "--screen analytic: the DEM search starts at the analytic answer (start.json)" || { fail "--screen analytic (exit $status)"; cat "$work/screen.txt"; }
import json, sys
folder = json.load(open(sys.argv[1] + "/optimize/latest.json"))["folder"]
d = f"{sys.argv[1]}/optimize/{folder}"
start = json.load(open(d + "/start.json"))
r = json.load(open(d + "/result.json"))
assert len(start["screening"]) >= 10, len(start["screening"])
assert 8 <= start["x0"][0] <= 12, start["x0"]
assert r["trace"][0]["x"] == start["x0"], (r["trace"][0]["x"], start["x0"])
assert 1 <= len(r["trace"]) <= 3, len(r["trace"])
PY

finish
