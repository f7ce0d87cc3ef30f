#!/usr/bin/env bash
# designer sweep --backend slurm through a real single-node SLURM (slurmctld, slurmd and
# munge from Debian's packages, started and stopped here, loopback only): each evaluation
# is a batch job running `designer simulate`; the sweep is killed (kill -9) while its jobs
# run, the jobs go on, and the sweep run again adopts them (no second submission) and
# collects their results into the same tree; a job signalled before its time limit requeues
# and goes on from its checkpoint.
# Usage: slurm_test.sh <designer> <source dir>
set -uo pipefail
designer=$1
source_dir=$2
source "$(dirname "$0")/../lib.sh"
cluster_sh=$(dirname "$0")/cluster.sh
# Socket paths are limited to 108 bytes: a short folder of its own.
cluster=$(mktemp -d /tmp/slurm.XXXXXX)
trap '"$cluster_sh" stop "$cluster" >/dev/null 2>&1; rm -rf "$cluster" "$work"' EXIT
if ! eval "$("$cluster_sh" start "$cluster" 2>"$work/cluster.txt")"; then
  fail "start a single-node SLURM"
  cat "$work/cluster.txt"
  finish
  exit 1
fi
pass "single-node SLURM up ($(sinfo -h -o '%N %c CPUs %T'))"

out=$work/study
args=(sweep --study "$source_dir/sweeps/default.toml" --set barrel.d_z_max_mm=38 --phi 10 --fidelity smoke
      --backend slurm --ranks 1 --no-report)
"$designer" "${args[@]}" --out "$out" > "$work/first.txt" 2>&1 &
pid=$!
for _ in $(seq 60); do
  [[ $(ls "$out"/slurm/*.jobid 2>/dev/null | wc -l) -eq 2 ]] && break
  sleep 1
done
ids_before=$(cat "$out"/slurm/*.jobid 2>/dev/null | sort | tr '\n' ' ')
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
queued=$(squeue -h -o '%i' | sort | tr '\n' ' ')
[[ -n $ids_before && $queued == "$ids_before" ]] &&
  pass "2 evaluations submitted as SLURM jobs ($ids_before); they run on after the sweep is killed" ||
  { fail "submission (job ids '$ids_before', queue '$queued')"; cat "$work/first.txt"; }

"$designer" "${args[@]}" --out "$out" > "$work/second.txt" 2>&1
status=$?
ids_after=$(cat "$out"/slurm/*.jobid 2>/dev/null | sort | tr '\n' ' ')
# Smoke checks mechanics, not physics: since the leak fix and the lid this seed's smoke regrind is
# not always steady within 6 (now 8) revolutions, so an evaluation has ended well with a value (ok) or a
# physics status (not_steady, jammed); the sweep's exit code says which (0 all values, 3 not).
ok_rows=$(grep -c ',ok,' "$out/evaluations.csv" 2>/dev/null)
ended_rows=$(grep -Ec ',(ok|not_steady|jammed),' "$out/evaluations.csv" 2>/dev/null)
expected_status=$([[ $ok_rows -eq 2 ]] && echo 0 || echo 3)
[[ $status -eq $expected_status && $ended_rows -eq 2 ]] &&
  pass "the sweep run again collects both results (evaluations.csv: $ok_rows ok, $ended_rows ended; exit $status)" ||
  { fail "collect (exit $status, $ok_rows ok, $ended_rows ended)"; cat "$work/second.txt"; tail -n 5 "$out"/logs/*.log; }
[[ $ids_after == "$ids_before" ]] && pass "the restarted sweep adopted the running jobs instead of submitting again" ||
  fail "jobs submitted again: before '$ids_before', after '$ids_after'"
grep -q "m_rev .* g/rev" "$out"/logs/*.log && [[ -s $(ls "$out"/runs/*/metrics.json | head -1) ]] &&
  pass "each job ran designer simulate on the node and wrote its run folder" || fail "job logs / run folders"
"$designer" status "$out" > "$work/status.txt" 2>&1 &&
  grep -q "$ok_rows finished with a value, $((2 - ok_rows)) without, 0 running, 0 waiting" "$work/status.txt" &&
  [[ $(grep -Ec 'pe-hd-(virgin|regrind) +(ok|not_steady|jammed) ' "$work/status.txt") -eq 2 ]] &&
  pass "designer status reads the collected results" || { fail "status"; cat "$work/status.txt"; }

# A cancelled job is a failed evaluation with the scheduler's word for it; the sweep goes on.
"$designer" "${args[@]}" --seed 2 --out "$work/cancelled" > "$work/cancel.txt" 2>&1 &
pid=$!
for _ in $(seq 60); do
  [[ $(ls "$work"/cancelled/slurm/*.jobid 2>/dev/null | wc -l) -eq 2 ]] && break
  sleep 1
done
scancel "$(cat "$work"/cancelled/slurm/*.jobid | head -1)"
wait "$pid"
status=$?
# The other evaluation runs to its end: a value, or a physics status (at smoke the regrind of
# this seed is not always steady within 6 (now 8) revolutions), never a failure of its own.
grep -q ',failed,.*SLURM job [0-9]* ended without an exit record' "$work/cancelled/evaluations.csv" &&
  [[ $(grep -c ',failed,' "$work/cancelled/evaluations.csv") -eq 1 ]] &&
  grep -Eq ',(ok|not_steady|jammed),' "$work/cancelled/evaluations.csv" && [[ $status -eq 3 ]] &&
  pass "a cancelled job is recorded as failed (exit 3), the other evaluation finishes" ||
  { fail "cancelled job (exit $status)"; cat "$work/cancel.txt"; cat "$work/cancelled/evaluations.csv"
    # For the flake of 2026-12-18 (the cancelled evaluation later listed as ok): what ran.
    ls -la "$work"/cancelled/slurm/; tail -n 5 "$work"/cancelled/slurm/*.jobid "$work"/cancelled/logs/*.log; }

# A job near its time limit: SLURM signals the batch shell (USR1, as --signal=B:USR1@300 does);
# designer simulate writes a last checkpoint and stops, the job goes back into the queue, and
# its next start goes on from the checkpoint. The sweep collects the result as usual.
requeue_out=$work/requeued
"$designer" "${args[@]}" --seed 3 --materials pe-hd-virgin --checkpoint-every 3 --out "$requeue_out" \
  > "$work/requeue.txt" 2>&1 &
pid=$!
for _ in $(seq 300); do
  compgen -G "$requeue_out/runs/.*.partial-*/checkpoint.1" > /dev/null && break
  sleep 0.5
done
job=$(cat "$requeue_out"/slurm/*.jobid 2>/dev/null | head -1)
scancel --batch --signal=USR1 "$job"
wait "$pid"
status=$?
log=$(ls "$requeue_out"/logs/*.log 2>/dev/null | head -1)
[[ $status -eq 0 || $status -eq 3 ]] && grep -q "^resuming from checkpoint [0-9]" "${log:-/dev/null}" &&
  grep -Eq ',(ok|not_steady|jammed),' "$requeue_out/evaluations.csv" &&
  [[ $(cat "$requeue_out"/slurm/*.jobid) == "$job" ]] &&
  pass "a job signalled before its time limit checkpoints, requeues as job $job and goes on from the checkpoint" ||
  { fail "requeue (exit $status)"; cat "$work/requeue.txt"; tail -n 20 "${log:-/dev/null}"; }
finish
