#!/usr/bin/env bash
# A conveying simulation with the real engine at smoke fidelity (about 40 s on 2 cores):
# mass is conveyed, m_rev has a finite confidence interval, every result file is written
# and nothing is left half-written; a repeated command re-uses the run; a run killed after a
# checkpoint goes on from it; bad input exits 2 naming the parameter and writes nothing.
# Usage: conveying_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"
out=$work/sim
# The standard feed zone (38 mm) holds the fewest particles: the quickest real run.
args=(simulate --study "$source_dir/sweeps/default.toml" --dz-max 38 --material pe-hd-virgin --fidelity smoke
      --ranks 2 --out "$out")

"$designer" "${args[@]}" > "$work/run.txt" 2>&1
status=$?
metrics=$(ls "$out"/runs/*/metrics.json 2>/dev/null | head -1)
folder=$(dirname "${metrics:-x}")
[[ $status -eq 0 && -s "$metrics" ]] && pass "simulate finishes and writes metrics.json" ||
  { fail "simulate (exit $status)"; cat "$work/run.txt"; }
field() { python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$metrics" "$1"; }
m_rev=$(field m_rev_g 2>/dev/null)
ci=$(field m_rev_ci95_g 2>/dev/null)
awk -v m="$m_rev" -v c="$ci" 'BEGIN { exit !(m > 0.5 && c > 0 && c < m) }' &&
  pass "mass is conveyed: m_rev $m_rev g/rev, 95 % interval ±$ci (finite, narrower than m_rev)" ||
  { fail "m_rev '$m_rev' ± '$ci'"; cat "$work/run.txt"; }
# m_rev comes from the section flux; the outlet's count over the same window measures the
# same flow (at smoke's few particles the two agree within their intervals plus 15 %).
outlet=$(field m_rev_outlet_g 2>/dev/null)
outlet_ci=$(field m_rev_outlet_ci95_g 2>/dev/null)
[[ $(field m_rev_source 2>/dev/null) == "section flux" ]] &&
  awk -v m="$m_rev" -v c="$ci" -v o="$outlet" -v oc="$outlet_ci" \
    'BEGIN { d = m - o; if (d < 0) d = -d; exit !(o > 0 && d <= c + oc + 0.15 * m) }' &&
  grep -q "from the section flux; through the outlet" "$work/run.txt" &&
  pass "m_rev from the section flux ($m_rev), the outlet beside it ($outlet ± $outlet_ci g/rev)" ||
  fail "section flux $m_rev ± $ci against the outlet '$outlet' ± '$outlet_ci'"
[[ $(field status 2>/dev/null) == ok ]] && grep -q "^m_rev .* g/rev (95 % interval" "$work/run.txt" &&
  grep -q "^mass flow .* kg/h" "$work/run.txt" && grep -q "^eta " "$work/run.txt" &&
  pass "status ok; prints m_rev, mass flow and eta" || { fail "printed result"; cat "$work/run.txt"; }
for f in throughput.csv throughput.svg provenance.json log.liggghts conveying.in vars.in materials.in STATUS.json; do
  [[ -s "$folder/$f" ]] || { fail "$f missing in the run folder"; continue; }
done
[[ -s "$folder/throughput.csv" && -s "$folder/provenance.json" ]] && pass "series, plot, provenance and log are in the run folder"
grep -q "steady window" "$folder/throughput.svg" && pass "the plot marks the steady window" || fail "the plot marks the steady window"
python3 - "$folder/provenance.json" <<'PY' && pass "provenance names engine, command, seeds, fidelity and hashes" || fail "provenance"
import json, sys
p = json.load(open(sys.argv[1]))
assert "LIGGGHTS" in p["engine"]["version"], p["engine"]
assert "simulate" in p["command"]
assert p["seeds"]["insertion"] > 10000
assert p["fidelity"]["fidelity"] == "smoke"
assert len(p["hashes"]["case"]) == 16
PY
# The bed at the end of the run: particles, overlaps and the knee per zone, from the engine's dumps.
python3 - "$metrics" <<'PY' && grep -q "^bed         at the end: " "$work/run.txt" &&
import json, sys
d = json.load(open(sys.argv[1]))["diagnostics"]
zones = d["zones"]
assert set(zones) == {"hopper", "filling zone", "cone", "grooved bore"}, zones
assert sum(z["particles"] for z in zones.values()) == d["particles"] > 100, d
assert all(z["contacts"] > 0 and 0 < z["mean_overlap_per_diameter"] <= z["p99_overlap_per_diameter"] for z in zones.values()), zones
assert d["filling_zone_bulk_density_kg_m3"] > 100 and 0 <= d["past_knee_share"] <= 1, d
PY
  pass "metrics.json and the output describe the bed at the end: particles, overlaps and the knee per zone" ||
  { fail "diagnostics"; grep -A3 diagnostics "$metrics" | head; }
# Atomic results: no staging folders or temporary files are left behind.
leftovers=$(find "$out" -name '*.partial-*' -o -name '*.tmp*' | head -3)
[[ -z "$leftovers" ]] && pass "nothing half-written is left" || fail "left behind: $leftovers"
# The stop rule ended the run before the preset's maximum (8 revolutions) or at it.
revs=$(field revolutions)
awk -v r="$revs" 'BEGIN { exit !(r >= 4 && r <= 8.001) }' && pass "ran $revs revolutions (stop rule between 4 and 8)" ||
  fail "revolutions $revs"

# --- the same command again re-uses the finished run --------------------------------------
start=$(date +%s)
"$designer" "${args[@]}" > "$work/again.txt" 2>&1
status=$?
[[ $status -eq 0 ]] && grep -q "re-used" "$work/again.txt" && [[ $(( $(date +%s) - start )) -lt 10 ]] &&
  grep -q "^m_rev  *$(printf '%.3f' "$m_rev")" "$work/again.txt" &&
  pass "a repeated command re-uses the run and prints the same m_rev" || { fail "re-use (exit $status)"; cat "$work/again.txt"; }

# --- Ctrl-C: the engine stops, exit 130, nothing finished is claimed ----------------------
"$designer" "${args[@]}" --seed 2 > "$work/int.txt" 2>&1 &
pid=$!
sleep 6
kill -INT $pid
wait $pid
status=$?
sleep 1
engines_here() { for p in $(pgrep -f liggghts-designer); do readlink "/proc/$p/cwd"; done | grep -c "^$out" ; }
[[ $status -eq 130 && $(engines_here) -eq 0 ]] && [[ $(ls "$out"/runs/*/metrics.json | wc -l) -eq 1 ]] &&
  grep -q '"interrupted"' "$out"/runs/*.failed/STATUS.json &&
  pass "Ctrl-C stops the engine, exits 130 and leaves only the finished evaluation" ||
  { fail "Ctrl-C (exit $status)"; cat "$work/int.txt"; }

# --- checkpoints: kill -9 at a random moment after the first one, then go on from it ------
# The same case as the first run, in another folder: the resumed run must finish, lose at most
# one checkpoint interval of engine time, and give m_rev within the combined interval of the
# uninterrupted run (a restart is not bit-identical: the trajectory differs from there on).
every=3
resumed_out=$work/resumed
wait_for_checkpoint() {  # <folder> <number>: until a run folder of it holds checkpoint.<number>
  for _ in $(seq 1 600); do
    compgen -G "$1/runs/.*.partial-*/checkpoint.$2" > /dev/null && return 0
    sleep 0.2
  done
  return 1
}
setsid "$designer" "${args[@]/$out/$resumed_out}" --checkpoint-every $every > "$work/killed.txt" 2>&1 &
group=$!
wait_for_checkpoint "$resumed_out" 1 && sleep "$(awk -v s=$RANDOM 'BEGIN { printf "%.1f", (s % 60) / 10 }')"
kill -9 -- -$group
wait $group 2> /dev/null
"$designer" "${args[@]/$out/$resumed_out}" --checkpoint-every $every > "$work/resume.txt" 2>&1
status=$?
resumed_metrics=$(ls "$resumed_out"/runs/*/metrics.json 2>/dev/null | head -1)
[[ $status -eq 0 && -s "$resumed_metrics" ]] && grep -q "^resuming from checkpoint [0-9]" "$work/resume.txt" &&
  grep -q "^resumed     1 time from a checkpoint" "$work/resume.txt" &&
  pass "killed with kill -9 after a checkpoint, the same command resumes from it and finishes" ||
  { fail "resume after kill -9 (exit $status)"; cat "$work/killed.txt" "$work/resume.txt"; }
python3 - "$metrics" "$resumed_metrics" "$(dirname "${resumed_metrics:-x}")/provenance.json" $every <<'PY' &&
import json, sys
plain, resumed, provenance, every = json.load(open(sys.argv[1])), json.load(open(sys.argv[2])), json.load(open(sys.argv[3])), float(sys.argv[4])
segments = provenance["segments"]
assert len(segments) == 2 and segments[0]["ended"] == "killed" and segments[1]["from_checkpoint"] >= 1, segments
lost = segments[0]["lost_wall_s"]
# At most one interval, plus the runner's one-second tick and the kill's own delay.
assert 0 <= lost <= every + 2, f"lost {lost} s of engine time, the interval is {every} s"
d = abs(plain["m_rev_g"] - resumed["m_rev_g"])
combined = (plain["m_rev_ci95_g"] ** 2 + resumed["m_rev_ci95_g"] ** 2) ** 0.5
assert d <= combined, f"m_rev {resumed['m_rev_g']} resumed against {plain['m_rev_g']}: {d} > {combined}"
print(f"lost {lost:.1f} s; m_rev {resumed['m_rev_g']:.3f} resumed, {plain['m_rev_g']:.3f} uninterrupted, "
      f"difference {d:.3f} within {combined:.3f}")
PY
  pass "the resumed run lost at most one interval ($every s) and agrees with the uninterrupted one" ||
  fail "resumed run against the uninterrupted one"
[[ -z $(find "$resumed_out" -name 'checkpoint.*' -type d) ]] && pass "a finished run keeps no checkpoints" ||
  fail "checkpoints left in a finished run"

# SIGTERM (what a cluster sends at its time limit): a last checkpoint, exit 130, and the folder
# stays for the next run. A checkpoint that names another case is refused, never re-used.
term_out=$work/term
setsid "$designer" "${args[@]/$out/$term_out}" --seed 3 --checkpoint-every $every > "$work/term.txt" 2>&1 &
group=$!
wait_for_checkpoint "$term_out" 1
kill -TERM $group
wait $group
status=$?
[[ $status -eq 130 ]] && grep -q "checkpoint [0-9]* is kept" "$term_out"/runs/.*.partial-*/STATUS.json &&
  pass "SIGTERM: exit 130, the engine stopped, the run folder and its last checkpoint kept" ||
  { fail "SIGTERM (exit $status)"; cat "$work/term.txt"; }
for state in "$term_out"/runs/.*.partial-*/checkpoint.*/state.in; do
  sed -i '1s/of case [0-9a-f]*/of case 0123456789abcdef/' "$state"
done
"$designer" "${args[@]/$out/$term_out}" --seed 3 --checkpoint-every $every > "$work/foreign.txt" 2>&1
status=$?
[[ $status -eq 0 ]] && grep -q "^checkpoint refused, not re-used: .* is not a checkpoint of case" "$work/foreign.txt" &&
  ! grep -q "^resuming" "$work/foreign.txt" &&
  pass "checkpoints of another case are refused by name and the run starts over" ||
  { fail "foreign checkpoint (exit $status)"; cat "$work/foreign.txt"; }

# --- continuation in stiffness ------------------------------------------------------------
# 4 x the smoke stiffness, started from the first run's state after its spin-up (the donor,
# re-used from $out): it relaxes, measures, names its donor, and keeps no copy of its state.
"$designer" "${args[@]}" --setting stiffness_scale=4e-5 --setting continue_from=1e-5 > "$work/continued.txt" 2>&1
status=$?
continued=$(grep -o "^run [^ ]*" "$work/continued.txt" | tail -1 | cut -c5-)
donor=$(basename "$folder")
if [[ $status -eq 0 && -s "$continued/metrics.json" && "$continued" != "$folder" ]] &&
  grep -q "relaxing after the step up from stiffness x1e-05" "$work/continued.txt" &&
  ! grep -q "running that evaluation first" "$work/continued.txt" &&
  grep -q "^variable donor_case       string $donor " "$continued/vars.in" &&
  python3 -c "import json,sys; c=json.load(open(sys.argv[1]))['continued_from']; sys.exit(not (c['case'] == sys.argv[2] and c['stiffness_scale'] == 1e-5 and c['relax_steps'] > 0))" \
    "$continued/provenance.json" "$donor" &&
  [[ ! -e "$continued/donor.restart" && -s "$folder/spunup.restart" ]]; then
  pass "a continued run starts from its donor's spun-up state, names it in its case and provenance, and finishes"
else
  fail "continued run (exit $status)"; cat "$work/continued.txt"
fi
"$designer" "${args[@]/$out/$work/bad}" --setting continue_from=1e-5 > "$work/bad6.txt" 2>&1
[[ $? -eq 2 ]] && grep -q -- "continue_from = 1e-05: must be below the run's stiffness_scale 1e-05" "$work/bad6.txt" &&
  [[ ! -e "$work/bad" ]] && pass "a donor no softer than the run exits 2, named" ||
  { fail "continue_from at the run's own stiffness"; cat "$work/bad6.txt"; }

# --- bad input: exit 2, parameter named, nothing written ---------------------------------
"$designer" simulate --material pe-hd-virgin --rpm 1000 --fidelity quick --out "$work/bad" > "$work/bad.txt" 2>&1
[[ $? -eq 2 ]] && grep -q -- "--rpm = 1000: must be in 10..300 1/min" "$work/bad.txt" &&
  grep -q -- "--fidelity = quick: unknown fidelity (allowed: smoke, fast, paper)" "$work/bad.txt" && [[ ! -e "$work/bad" ]] &&
  pass "bad --rpm and --fidelity exit 2, named with their allowed values, nothing written" ||
  { fail "bad input"; cat "$work/bad.txt"; }
"$designer" simulate --material pe-hd-virgin --phi 95 --out "$work/bad" > "$work/bad3.txt" 2>&1
[[ $? -eq 2 ]] && grep -q "phi_z_deg" "$work/bad3.txt" && grep -q "95" "$work/bad3.txt" && [[ ! -e "$work/bad" ]] &&
  pass "a design out of range (--phi 95) exits 2 and names the parameter" || { fail "design range"; cat "$work/bad3.txt"; }
"$designer" simulate --material pe-hd-virgin --setting stiffness_scale=3 --out "$work/bad" > "$work/bad4.txt" 2>&1
[[ $? -eq 2 ]] && grep -q -- "--setting = stiffness_scale=3: stiffness_scale must be a number in 1e-06..1, or paper" \
  "$work/bad4.txt" && [[ ! -e "$work/bad" ]] &&
  pass "a changed preset setting out of range exits 2, named with its range" || { fail "bad --setting"; cat "$work/bad4.txt"; }
"$designer" simulate --material pe-hd-virgin --checkpoint-every 0.5 --out "$work/bad" > "$work/bad5.txt" 2>&1
[[ $? -eq 2 ]] && grep -q -- "--checkpoint-every = 0.5: must be 0 (none) or in 1..86400 s" "$work/bad5.txt" &&
  [[ ! -e "$work/bad" ]] && pass "a checkpoint interval out of range exits 2, named with its range" ||
  { fail "bad --checkpoint-every"; cat "$work/bad5.txt"; }
"$designer" simulate --material pe-hd-nothing --out "$work/bad" > "$work/bad2.txt" 2>&1
[[ $? -eq 2 ]] && grep -q "pe-hd-nothing" "$work/bad2.txt" && [[ ! -e "$work/bad" ]] &&
  pass "an unknown material exits 2 and names it" || { fail "unknown material"; cat "$work/bad2.txt"; }
finish
