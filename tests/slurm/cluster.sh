#!/usr/bin/env bash
# Start and stop a real, throw-away, single-node SLURM cluster for tests.
#
#   tests/slurm/cluster.sh start DIR    # prints `export SLURM_CONF=...`
#   tests/slurm/cluster.sh stop DIR     # idempotent
#   tests/slurm/cluster.sh status DIR   # exit 0 iff all three daemons run
#   tests/slurm/cluster.sh packages     # Debian packages it needs
#
# Typical use:
#   dir=$(mktemp -d)
#   eval "$(tests/slurm/cluster.sh start "$dir")"
#   sbatch --wrap 'hostname'; ...
#   tests/slurm/cluster.sh stop "$dir"
#
# Everything (config, munge key and socket, state, spool, pid files, logs)
# lives in DIR; nothing under /etc, /run or /var is read or written, so several
# clusters can coexist with each other and with a system-wide SLURM/munge.
# Only the export line goes to stdout, so `eval "$(... start DIR)"` is safe.
#
# Needs root: slurmd must be root to launch jobs, and SlurmUser=root spares us
# from creating a slurm user.
#
# Knobs (environment):
#   SLURM_TEST_MIN_JOB_AGE  seconds a finished job stays visible to
#                           squeue/scontrol (default 300, slurm's own default)
#   SLURM_TEST_TIMEOUT      seconds to wait for the node to become idle (60)
set -euo pipefail

# Daemons live in /usr/sbin, which a non-login root shell may lack.
export PATH="$PATH:/usr/sbin:/sbin"

# The SLURM ones have no Recommends; slurm-wlm would add nothing needed.
# iproute2 (ss) and procps (ps) are in every full Debian image but not in
# the slim container ones.
readonly PACKAGES=(slurmctld slurmd slurm-client munge iproute2 procps)
# command -> package, to say exactly what is missing.
readonly -A COMMAND_PACKAGE=(
    [slurmctld]=slurmctld
    [slurmd]=slurmd
    [sbatch]=slurm-client [sinfo]=slurm-client [squeue]=slurm-client
    [scontrol]=slurm-client [scancel]=slurm-client [sdiag]=slurm-client
    [munged]=munge [mungekey]=munge [munge]=munge [unmunge]=munge
    [ss]=iproute2 [ps]=procps
)

die() {
    printf 'cluster.sh: error: %s\n' "$*" >&2
    exit 1
}

log() {
    printf 'cluster.sh: %s\n' "$*" >&2
}

usage() {
    sed -n '2,8s/^# \{0,1\}//p' "$0" >&2
    exit 2
}

check_packages() {
    local cmd missing=()
    for cmd in "${!COMMAND_PACKAGE[@]}"; do
        command -v "$cmd" >/dev/null 2>&1 || missing+=("${COMMAND_PACKAGE[$cmd]}")
    done
    if ((${#missing[@]})); then
        mapfile -t missing < <(printf '%s\n' "${missing[@]}" | sort -u)
        die "missing Debian packages: ${missing[*]} (install: apt-get install -y ${PACKAGES[*]})"
    fi
}

# Resolve DIR to an absolute path (slurm.conf needs them) and set the global
# paths derived from it.
set_paths() {
    [[ -n "${1:-}" ]] || usage
    # slurm.conf has no quoting, so a path with blanks or '#' would be cut.
    [[ "$1" != *[[:space:]#]* ]] || die "DIR must not contain blanks or '#': $1"
    DIR=$(realpath -m -- "$1")
    CONF="$DIR/slurm.conf"
    MUNGE_DIR="$DIR/munge"
    MUNGE_SOCKET="$MUNGE_DIR/munge.socket"
    MUNGE_PID="$MUNGE_DIR/munged.pid"
    CTLD_PID="$DIR/run/slurmctld.pid"
    SLURMD_PID="$DIR/run/slurmd.pid"
    SPOOL="$DIR/spool"
    NODE=$(hostname -s)
    # How our daemons' command lines name this DIR (see start_munge and
    # cmd_start); the trailing blank keeps /a from matching /a2.
    CONF_MARK="-f $CONF "
    MUNGE_MARK="--socket=$MUNGE_SOCKET "
}

# Whether PID is one of our daemons: its name is slurmctld, slurmd or munged
# and its command line names a file of this DIR (MARK). A recycled pid or a
# shell whose command line happens to mention DIR must never get a signal.
is_ours() {
    local pid=$1 mark=$2 comm args
    # Builtins only: this runs for every process on the machine.
    { read -r comm <"/proc/$pid/comm" && mapfile -d '' args <"/proc/$pid/cmdline"; } 2>/dev/null || return 1
    [[ "$comm" =~ ^(slurmctld|slurmd|munged)$ ]] || return 1
    [[ "${args[*]} " == *"$mark"* ]]
}

# The pid recorded in FILE, if that process is alive and ours.
live_pid() {
    local file=$1 mark=$2 pid
    [[ -r "$file" ]] || return 1
    pid=$(<"$file")
    [[ "$pid" =~ ^[0-9]+$ ]] && is_ours "$pid" "$mark" || return 1
    printf '%s\n' "$pid"
}

# All our daemons that match MARK: a safety net for those whose pid file is
# gone (crash during start-up, or a pid file removed by hand).
pids_mentioning() {
    local mark=$1 entry pid
    for entry in /proc/[0-9]*; do
        pid=${entry#/proc/}
        if is_ours "$pid" "$mark"; then printf '%s\n' "$pid"; fi
    done
}

# Whether PID still runs. A zombie does not: PID 1 in some containers reaps
# orphans only after a second or two, and kill -0 succeeds on zombies.
running() {
    local stat
    { read -r stat <"/proc/$1/stat"; } 2>/dev/null || return 1
    stat=${stat##*) }
    [[ "${stat:0:1}" != Z ]]
}

# SIGTERM the given pids, wait up to GRACE seconds (default 20), then SIGKILL
# the survivors.
terminate() {
    local pid alive i
    (($#)) || return 0
    kill -TERM "$@" 2>/dev/null || true
    for ((i = 0; i < ${GRACE:-20} * 5; i++)); do
        alive=()
        for pid in "$@"; do
            if running "$pid"; then alive+=("$pid"); fi
        done
        ((${#alive[@]})) || return 0
        sleep 0.2
    done
    log "still alive after SIGTERM, sending SIGKILL: ${alive[*]}"
    kill -KILL "${alive[@]}" 2>/dev/null || true
}

# The given pids and all their descendants.
with_descendants() {
    local -A children=()
    local pid ppid queue=("$@")
    while read -r pid ppid; do
        children[$ppid]+=" $pid"
    done < <(ps -e -o pid= -o ppid=)
    while ((${#queue[@]})); do
        pid=${queue[0]}
        queue=("${queue[@]:1}")
        printf '%s\n' "$pid"
        # Word splitting of the space-separated child list is intended.
        # shellcheck disable=SC2206
        queue+=(${children[$pid]:-})
    done
}

# slurmstepd processes serving this cluster's jobs: they outlive slurmd by
# design, have no pid file and no DIR in their command line, but each listens
# on a unix socket in our SlurmdSpoolDir.
stepd_pids() {
    ss -xlpH 2>/dev/null | grep -F -- " $SPOOL/" | grep -o 'pid=[0-9]*' | cut -d= -f2 | sort -u
}

# A TCP port nobody listens on, below the kernel's ephemeral range so that
# outgoing connections cannot take it either. Not race-free, but two random
# picks from 20k ports collide rarely enough for tests.
free_port() {
    local used port
    used=$(ss -Htan | awk '{n = split($4, a, ":"); print a[n]}')
    while :; do
        port=$((10000 + RANDOM % 20000))
        [[ " ${EXCLUDE_PORTS:-} " == *" $port "* ]] && continue
        grep -qx -- "$port" <<<"$used" || break
    done
    printf '%s\n' "$port"
}

tail_logs() {
    local f
    for f in "$DIR"/log/*.log "$DIR/log/daemons.out" "$MUNGE_DIR"/munged.log; do
        [[ -s "$f" ]] || continue
        printf '==> %s <==\n' "$f" >&2
        tail -n 20 "$f" >&2
    done
}

write_conf() {
    local ctld_port slurmd_port
    ctld_port=$(free_port)
    slurmd_port=$(EXCLUDE_PORTS=$ctld_port free_port)
    cat >"$CONF" <<EOF
# Generated by tests/slurm/cluster.sh: a single-node test cluster, all state
# under $DIR.
ClusterName=designer-test
# The controller is this machine under its own short name (slurmctld checks
# that it matches gethostname), reached over loopback.
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root

# Private munge daemon; clients and daemons find its socket through here.
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$MUNGE_SOCKET

StateSaveLocation=$DIR/state
SlurmdSpoolDir=$SPOOL
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log

# No cgroups: containers often have none or a read-only hierarchy.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none

# No slurmdbd. Finished jobs are appended to a text file instead, which
# 'sacct -c' (completion data) reads; plain sacct reports storage disabled.
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt

# Schedule CPUs, not whole nodes or memory, so 1-CPU jobs run side by side
# and jobs without --mem are not each given the node's whole memory.
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# Start jobs on the next 1 s scheduler tick instead of batching for 3 s.
SchedulerParameters=batch_sched_delay=0
# How long finished jobs stay in squeue -t all / scontrol show job.
MinJobAge=${SLURM_TEST_MIN_JOB_AGE:-300}
# Cancelled jobs get SIGKILL this soon after SIGTERM; keeps stop quick.
KillWait=5

# A node that was down (slurmd restarted) comes back by itself.
ReturnToService=2
# Trust the CPU count below even if the hardware looks different (nproc can
# be less than what hwloc sees in a container) instead of draining the node.
SlurmdParameters=config_overrides
MailProg=/bin/true

NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=1000 State=UNKNOWN
PartitionName=debug Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    # munged refuses a key readable by others or a key dir writable by them.
    install -d -m 0755 "$MUNGE_DIR"
    if [[ ! -s "$MUNGE_DIR/munge.key" ]]; then
        mungekey --create --keyfile="$MUNGE_DIR/munge.key"
    fi
    chmod 0600 "$MUNGE_DIR/munge.key"
    # --force: munged insists that every directory above its socket be
    # searchable by everyone, which a mktemp -d (0700) DIR is not. Only root
    # talks to this munged, so that check buys nothing here.
    munged --force \
        --socket="$MUNGE_SOCKET" \
        --key-file="$MUNGE_DIR/munge.key" \
        --pid-file="$MUNGE_PID" \
        --log-file="$MUNGE_DIR/munged.log" \
        --seed-file="$MUNGE_DIR/munged.seed" \
        </dev/null >>"$DIR/log/daemons.out" 2>&1 ||
        { tail_logs; die "munged failed to start"; }
    # munged forks only once its socket is up, so one round trip proves it.
    munge -n -S "$MUNGE_SOCKET" 2>>"$DIR/log/daemons.out" |
        unmunge -S "$MUNGE_SOCKET" >/dev/null 2>>"$DIR/log/daemons.out" ||
        { tail_logs; die "munged does not answer on $MUNGE_SOCKET"; }
}

node_state() {
    SLURM_CONF=$CONF sinfo -h -n "$NODE" -o %T 2>/dev/null || true
}

# Whether slurmctld's main scheduler has run at least once. It first runs about
# 3 s after slurmctld starts, and until then submitted jobs just wait, so a
# cluster is not really ready before. An sdiag without that counter (another
# SLURM version) counts as ready rather than blocking.
scheduler_ready() {
    local cycles
    cycles=$(SLURM_CONF=$CONF sdiag 2>/dev/null |
        awk '/^Main schedule statistics/ {m = 1} m && /Total cycles:/ {print $3; exit}') || true
    [[ ! "$cycles" =~ ^[0-9]+$ || "$cycles" -gt 0 ]]
}

cmd_start() {
    set_paths "$@"
    [[ $EUID -eq 0 ]] || die "must run as root (slurmd launches jobs as their users)"
    check_packages

    # unix socket paths are limited to 108 bytes; slurmstepd puts
    # <node>_<jobid>.<stepid> sockets in the spool dir.
    local longest="$SPOOL/${NODE}_4294967294.4294967294"
    ((${#longest} < 108)) ||
        die "DIR is too long for unix socket paths (${#longest} >= 108 bytes): use a shorter one, e.g. mktemp -d"

    if live_pid "$MUNGE_PID" "$MUNGE_MARK" >/dev/null ||
        live_pid "$CTLD_PID" "$CONF_MARK" >/dev/null ||
        live_pid "$SLURMD_PID" "$CONF_MARK" >/dev/null; then
        die "a cluster is already running in $DIR (run: $0 stop $DIR)"
    fi

    local t0=$SECONDS timeout=${SLURM_TEST_TIMEOUT:-60}
    umask 022
    mkdir -p "$DIR"/{state,log,run} "$SPOOL"
    # From here on, a failure must not leave half a cluster running.
    trap 'rc=$?; if ((rc)); then cmd_stop "$DIR" >/dev/null 2>&1; fi' EXIT

    write_conf
    start_munge

    # Both daemons fork into the background once their config is read; their
    # stdout must not stay attached to ours, or `$(cluster.sh start)` would
    # wait for them forever.
    slurmctld -f "$CONF" </dev/null >>"$DIR/log/daemons.out" 2>&1 ||
        { tail_logs; die "slurmctld failed to start"; }
    slurmd -f "$CONF" </dev/null >>"$DIR/log/daemons.out" 2>&1 ||
        { tail_logs; die "slurmd failed to start"; }

    local state=""
    until [[ "$state" == idle ]] && scheduler_ready; do
        if ((SECONDS - t0 > timeout)); then
            tail_logs
            die "node $NODE not idle and scheduling after ${timeout}s (state: '${state:-none}'); logs in $DIR/log"
        fi
        # The daemons may still be writing their pid files; give them a moment
        # before concluding that one died.
        if ((SECONDS - t0 > 5)) &&
            { ! live_pid "$CTLD_PID" "$CONF_MARK" >/dev/null || ! live_pid "$SLURMD_PID" "$CONF_MARK" >/dev/null; }; then
            tail_logs
            die "slurmctld or slurmd exited during start-up; logs in $DIR/log"
        fi
        sleep 0.5
        state=$(node_state)
    done

    log "cluster up in $((SECONDS - t0))s: node $NODE, $(nproc) CPUs, partition debug, state in $DIR"
    printf 'export SLURM_CONF=%q\n' "$CONF"
}

cmd_stop() {
    set_paths "$@"
    local pid pids

    # Jobs first: their slurmstepd would otherwise outlive slurmd.
    if [[ -f "$CONF" ]] && live_pid "$CTLD_PID" "$CONF_MARK" >/dev/null; then
        mapfile -t pids < <(SLURM_CONF=$CONF squeue -h -o %i 2>/dev/null || true)
        if ((${#pids[@]})); then
            SLURM_CONF=$CONF scancel "${pids[@]}" 2>/dev/null || true
            local i
            for ((i = 0; i < 50; i++)); do
                [[ -z "$(SLURM_CONF=$CONF squeue -h -o %i 2>/dev/null)" ]] && break
                sleep 0.2
            done
        fi
    fi

    # The daemons need nothing from each other to shut down, and each can take
    # a second or two, so stop them together rather than in turn.
    pids=()
    if pid=$(live_pid "$SLURMD_PID" "$CONF_MARK"); then pids+=("$pid"); fi
    if pid=$(live_pid "$CTLD_PID" "$CONF_MARK"); then pids+=("$pid"); fi
    if pid=$(live_pid "$MUNGE_PID" "$MUNGE_MARK"); then pids+=("$pid"); fi
    terminate "${pids[@]}"
    # Normally no slurmstepd is left by now. One is when slurmctld had died and
    # the jobs could not be cancelled: then kill each job's process tree, since
    # slurmstepd ignores SIGTERM and a SIGKILLed one leaves its tasks behind.
    mapfile -t pids < <(stepd_pids)
    if ((${#pids[@]})); then
        mapfile -t pids < <(with_descendants "${pids[@]}")
        GRACE=2 terminate "${pids[@]}"
    fi

    # Anything of ours that lost its pid file, or whose DIR was deleted while
    # it ran.
    mapfile -t pids < <(pids_mentioning "$CONF_MARK"; pids_mentioning "$MUNGE_MARK")
    terminate "${pids[@]}"
    rm -f "$SLURMD_PID" "$CTLD_PID" "$MUNGE_PID"
}

cmd_status() {
    set_paths "$@"
    live_pid "$MUNGE_PID" "$MUNGE_MARK" >/dev/null &&
        live_pid "$CTLD_PID" "$CONF_MARK" >/dev/null &&
        live_pid "$SLURMD_PID" "$CONF_MARK" >/dev/null &&
        [[ "$(node_state)" =~ ^(idle|mixed|allocated)$ ]]
}

case "${1:-}" in
start) shift; cmd_start "$@" ;;
stop) shift; cmd_stop "$@" ;;
status) shift; cmd_status "$@" ;;
packages) printf '%s\n' "${PACKAGES[@]}" ;;
*) usage ;;
esac
