#!/usr/bin/env bash
# designer sweep with the real engine at smoke fidelity on the standard feed zone (38 mm):
# bad input exits 2 and writes nothing; a sweep of 2 design points x 2 materials fills
# evaluations.csv and the report; a sweep killed (kill -9) at a random moment and run again
# ends with the same evaluations.csv; a second sweep of the same folder is locked out; a
# failed evaluation is recorded and the sweep goes on; status and report read the tree; the
# report renders in headless Chromium.
# Usage: sweep_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"
# Two axes (the groove count with one value) so that the report draws its |R - 1| map too.
args=(sweep --study "$source_dir/sweeps/default.toml" --set barrel.d_z_max_mm=38 --phi 8,12 --grooves 8
      --fidelity smoke --jobs 2 --ranks 1)

# --- bad input: exit 2, the parameter named, nothing written ---------------------------------
bad "range syntax" "--phi" --phi 5:x
bad "range order" "the end must be >= the start" --phi 15:5
bad "value out of range" "barrel.phi_z_deg" --phi 5,95
bad "too many jobs" "--jobs" --jobs $(($(nproc) + 1))
bad "a value twice" "listed twice" --phi 8,8
bad "partition without SLURM" "--partition" --partition debug
bad "unknown material" "--materials" --materials pe-hd-virgin,nylon
bad "unknown backend" "--backend" --backend pbs
bad "a setting out of range" "stiffness_scale must be a number in" --setting stiffness_scale=3

# --- the reference sweep ------------------------------------------------------------------------
ref=$work/ref
"$designer" "${args[@]}" --out "$ref" > "$work/ref.txt" 2>&1
status=$?
rows=$(tail -n +2 "$ref/evaluations.csv" 2>/dev/null | grep -c ',ok,')
[[ $status -eq 0 && $rows -eq 4 ]] && pass "sweep: 4 evaluations ok in evaluations.csv" ||
  { fail "sweep (exit $status, $rows ok rows)"; cat "$work/ref.txt"; }
python3 - "$ref/evaluations.csv" <<'PY' && pass "evaluations.csv: m_rev > 0 with a CI, R = regrind/virgin per point" || fail "evaluations.csv content"
import csv, sys, math
rows = list(csv.DictReader(open(sys.argv[1])))
by = {}
for r in rows:
    m, c = float(r["m_rev_g"]), float(r["m_rev_ci95_g"])
    assert m > 0.5 and 0 < c < m, r
    by.setdefault(r["point"], {})[r["form"]] = r
for point, pair in by.items():
    R = float(pair["regrind"]["R"])
    assert math.isclose(R, float(pair["regrind"]["m_rev_g"]) / float(pair["virgin"]["m_rev_g"]), rel_tol=1e-4), point
    assert pair["virgin"]["R"] == pair["regrind"]["R"]
PY
grep -q "finished, .* running, .* failed, .* waiting; ETA" "$work/ref.txt" && grep -q "report: " "$work/ref.txt" &&
  pass "progress lines with ETA, and where the report is" || fail "progress display"
for f in study.toml sweep.json report/index.html report/figures/m_rev.svg report/figures/R.svg report/figures/deviation_pe-hd.svg \
         report/best/cad/barrel.step report/best/meshes/screw.stl; do
  [[ -s "$ref/$f" ]] || { fail "missing $f"; missing=1; }
done
[[ -z ${missing:-} ]] && pass "study.toml, sweep.json, report with figures and the best design's STEP/STL"
# Smoke's soft contacts bias R toward 1: the output and the report say so beside R.
grep -q "read R with care: contacts 1e-05 x the calibrated stiffness" "$work/ref.txt" &&
  grep -q "Read R with care:</b> contacts 1e-05 x" "$ref/report/index.html" &&
  pass "the soft contacts' bias of R is named in the output and the report" || fail "R caveat"
[[ -z $(find "$ref" -name '*.partial*' -o -name '*.tmp*') ]] && pass "nothing half-written left" ||
  fail "half-written files: $(find "$ref" -name '*.partial*' -o -name '*.tmp*')"

# Run again: everything is re-used.
start=$(date +%s)
"$designer" "${args[@]}" --out "$ref" --no-report > "$work/again.txt" 2>&1
grep -q "4 finished before, 0 to run" "$work/again.txt" && (( $(date +%s) - start < 20 )) &&
  pass "the same sweep again re-uses all 4 evaluations" || { fail "re-use"; cat "$work/again.txt"; }

"$designer" status "$ref" > "$work/status.txt" 2>&1 && grep -q "4 finished with a value, 0 without" "$work/status.txt" &&
  pass "designer status: 4 finished" || { fail "status"; cat "$work/status.txt"; }
rm -rf "$ref/report"
"$designer" report "$ref" --no-pdf > "$work/report.txt" 2>&1 && [[ -s "$ref/report/index.html" ]] &&
  pass "designer report rebuilds the report from the tree" || { fail "report"; cat "$work/report.txt"; }

# --- kill -9 at a random moment, run again: the same table ----------------------------------
killed=$work/killed
"$designer" "${args[@]}" --out "$killed" --no-report > "$work/killed.txt" 2>&1 &
pid=$!
sleep 3
"$designer" "${args[@]}" --out "$killed" --no-report > "$work/locked.txt" 2>&1
status=$?
[[ $status -eq 2 ]] && grep -q "being written by pid $pid" "$work/locked.txt" &&
  pass "a second sweep of the same folder is locked out (exit 2, names the holder)" ||
  { fail "lock (exit $status)"; cat "$work/locked.txt"; }
# At a random moment after the first evaluation has finished (so that there is something
# to re-use) and, most likely, while others run.
for _ in $(seq 300); do
  [[ -n $(ls "$killed"/runs/*/metrics.json 2>/dev/null) ]] && break
  sleep 1
done
first=$(ls "$killed"/runs/*/metrics.json 2>/dev/null | head -1)
first_stamp=$(stat -c %Y "$first" 2>/dev/null)
delay=$((RANDOM % 20))
sleep "$delay"
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
sleep 1
orphans=$(pgrep -fc "simulate .*--out $killed" || true)
for p in $(pgrep -f liggghts-designer); do
  [[ $(readlink "/proc/$p/cwd" 2>/dev/null) == "$killed"* ]] && orphans=$((orphans + 1))
done
[[ $orphans -eq 0 ]] && pass "kill -9 of the sweep leaves no designer simulate and no engine running" ||
  fail "$orphans processes outlive the sweep"
"$designer" "${args[@]}" --out "$killed" --no-report > "$work/resumed.txt" 2>&1
status=$?
before=$(grep -m1 -o '[0-9]* finished before' "$work/resumed.txt" | cut -d' ' -f1)
cmp -s "$ref/evaluations.csv" "$killed/evaluations.csv" && [[ $status -eq 0 ]] && ((before >= 1)) &&
  [[ $(stat -c %Y "$first") == "$first_stamp" ]] &&
  pass "killed ${delay} s after the first result and run again: the same evaluations.csv ($before re-used, not re-run)" ||
  { fail "resume after kill (exit $status, $before re-used)"; diff "$ref/evaluations.csv" "$killed/evaluations.csv"; cat "$work/resumed.txt"; }

# --- a changed preset: its own evaluations, named as such ---------------------------------------
# In a copy of the reference tree, which holds the preset's run of this evaluation.
cp -a "$ref" "$work/changed" && rm -f "$work/changed/.lock"*
"$designer" "${args[@]}" --phi 8 --materials pe-hd-virgin --jobs 1 --setting spinup_revolutions=0 \
  --out "$work/changed" --no-report > "$work/changed.txt" 2>&1
status=$?
python3 - "$work/changed" <<'PY' && [[ $status -eq 0 ]] &&
import csv, json, sys
out = sys.argv[1]
rows = list(csv.DictReader(open(out + "/evaluations.csv")))
assert len(rows) == 1 and rows[0]["status"] == "ok", rows
assert rows[0]["fidelity"] == "smoke (spinup_revolutions=0)", rows[0]["fidelity"]
metrics = json.load(open(out + "/" + rows[0]["run"] + "/metrics.json"))
assert metrics["fidelity_changed"] == ["spinup_revolutions=0"], metrics.get("fidelity_changed")
PY
  grep -q "0 finished before, 1 to run" "$work/changed.txt" &&
  pass "--setting spinup_revolutions=0: a new evaluation (not the preset's), named so in evaluations.csv and metrics.json" ||
  { fail "sweep with a changed setting (exit $status)"; cat "$work/changed.txt"; cat "$work/changed/evaluations.csv"; }

# --- a failed evaluation is recorded and the sweep goes on ---------------------------------
# Fault injection: an engine wrapper that fails the regrind case and runs the real engine for
# everything else (the evaluation after the failure is a real run).
engine=$(realpath "${DESIGNER_LIGGGHTS:-$(dirname "$designer")/liggghts-designer}")
cat > "$work/flaky-engine" <<SH
#!/bin/sh
if grep -q regrind materials.in 2>/dev/null; then echo "ERROR: injected failure for the test (x.cpp:1)"; exit 1; fi
exec "$engine" "\$@"
SH
chmod +x "$work/flaky-engine"
DESIGNER_LIGGGHTS=$work/flaky-engine "$designer" "${args[@]}" --phi 8 --materials pe-hd-regrind,pe-hd-virgin --jobs 1 \
  --out "$work/flaky" > "$work/flaky.txt" 2>&1
status=$?
python3 - "$work/flaky/evaluations.csv" <<'PY' && [[ $status -eq 3 ]] && grep -q "injected failure" "$work/flaky/report/index.html" &&
import csv, sys
rows = {r["material"]: r for r in csv.DictReader(open(sys.argv[1]))}
assert rows["pe-hd-regrind"]["status"] == "failed" and "injected failure" in rows["pe-hd-regrind"]["reason"], rows
assert rows["pe-hd-virgin"]["status"] == "ok", rows
PY
  pass "a failed evaluation is recorded with its reason, the next one runs, the report lists it (exit 3)" ||
  { fail "failure handling (exit $status)"; cat "$work/flaky.txt"; cat "$work/flaky/evaluations.csv"; }
# Run again with the real engine: only the failed evaluation runs, and its record goes.
"$designer" "${args[@]}" --phi 8 --materials pe-hd-regrind,pe-hd-virgin --jobs 1 --out "$work/flaky" --no-report \
  > "$work/retry.txt" 2>&1
status=$?
[[ $status -eq 0 ]] && grep -q "1 finished before, 1 to run" "$work/retry.txt" &&
  [[ -z $(ls "$work/flaky/failures" 2>/dev/null) ]] && [[ $(grep -c ',ok,' "$work/flaky/evaluations.csv") -eq 2 ]] &&
  pass "run again, the failed evaluation (only) is tried again and its failure record is cleared" ||
  { fail "retry of a failed evaluation (exit $status)"; cat "$work/retry.txt"; }

# --- the report in a real browser -----------------------------------------------------------
browser=$(command -v chromium || command -v chromium-browser || true)
if [[ -n $browser ]]; then
  # A copy of the page with a probe that measures every figure after layout.
  sed 's|</body>|<script>const s=[...document.querySelectorAll("svg")];document.title="figures "+s.length+" drawn "+s.filter(e=>e.getBoundingClientRect().width>200\&\&e.querySelectorAll("polyline,rect").length>=4).length;</script></body>|' \
    "$ref/report/index.html" > "$ref/report/probe.html"
  flags=(--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking
         --disable-component-update --disable-sync --user-data-dir="$work/chromium")
  "$browser" "${flags[@]}" --dump-dom "file://$ref/report/probe.html" > "$work/dom.html" 2>/dev/null
  title=$(grep -o '<title>[^<]*</title>' "$work/dom.html")
  [[ $title =~ figures\ ([0-9]+)\ drawn\ ([0-9]+) ]] && (( BASH_REMATCH[1] >= 5 && BASH_REMATCH[1] == BASH_REMATCH[2] )) &&
    pass "headless Chromium renders the report: $title" || fail "report in Chromium: '$title'"
  "$browser" "${flags[@]}" --screenshot="$work/report.png" --window-size=1200,2400 "file://$ref/report/index.html" \
    > /dev/null 2>&1
  [[ $(stat -c %s "$work/report.png" 2>/dev/null || echo 0) -gt 50000 ]] &&
    pass "screenshot of the report ($(stat -c %s "$work/report.png") bytes)" || fail "report screenshot"
  [[ -n ${DESIGNER_KEEP_SCREENSHOT:-} ]] && cp "$work/report.png" "$DESIGNER_KEEP_SCREENSHOT"
else
  fail "chromium not installed (scripts/setup test installs it): the report was not checked in a browser"
fi
finish
