#!/usr/bin/env bash
# slurm-single-node.sh — a private single-node Slurm cluster in one folder, for tests.
#
# Usage:
#   scripts/slurm-single-node.sh start DIR   start munged, slurmctld and slurmd; wait until
#                                            the node is idle
#   scripts/slurm-single-node.sh env DIR     print the `export SLURM_CONF=...` line that
#                                            sbatch, sinfo, squeue and scancel need
#   scripts/slurm-single-node.sh stop DIR    stop the daemons that `start DIR` started
#
# Example:
#   scripts/slurm-single-node.sh start /tmp/cluster
#   eval "$(scripts/slurm-single-node.sh env /tmp/cluster)"
#   sbatch --wait runs/sweep/sweep.slurm
#   scripts/slurm-single-node.sh stop /tmp/cluster
#
# Installs nothing (scripts/install-slurm.sh installs Debian's slurm-wlm and munge) and
# touches no system configuration: the munge key, slurm.conf, the state, spool, log, pid and
# socket files all live under DIR, so the cluster runs beside (and never talks to) any
# system munged or Slurm. One node named after `hostname -s`, with the CPUs and memory
# `slurmd -C` reports, in one default partition `debug`; no accounting (no sacct). The
# daemons bind to 127.0.0.1 only (CommunicationParameters=NoCtldInAddrAny,NoInAddrAny; the
# node's and the controller's address is 127.0.0.1) on two ports found free on loopback.
# Needs root (SlurmUser and SlurmdUser are root; slurmd starts each job as the user who
# submitted it, root here, in the folder it was submitted from or its --chdir).
#
# `start` records the PID of every daemon it starts in DIR/pids/<daemon>; `stop` signals
# exactly those PIDs (SIGTERM, then SIGKILL after 20 s), after checking each still is the
# daemon it started, and waits until they are gone. Jobs still queued or running are
# cancelled first. If `start` fails (a daemon exits, or the node is not idle within
# SLURM_SINGLE_NODE_TIMEOUT seconds, default 60) it prints the last lines of every log,
# stops what it started and exits non-zero (also when interrupted). DIR is a folder that
# does not exist yet or is empty (start makes it mode 755), with no white space in its
# path, at most 90 characters long (the munge socket's path must fit a Unix socket).
set -euo pipefail

usage() {
    sed -n '3,9p' "$0" | sed 's/^# \{0,1\}//' >&2
    exit 2
}

log() { printf 'slurm-single-node: %s\n' "$*" >&2; }

DAEMONS=(munged slurmctld slurmd)

# The PID recorded for daemon $1 in DIR, or nothing.
recorded_pid() {
    local f="$DIR/pids/$1"
    [ -f "$f" ] && cat "$f"
    return 0
}

# True while PID $1 is alive (not a zombie) and is the program $2.
is_running() {
    local pid="$1" name="$2" state comm
    [ -n "$pid" ] && [ -r "/proc/$pid/stat" ] || return 1
    state="$(sed -E 's/^[0-9]+ \(.*\) ([A-Z]).*/\1/' "/proc/$pid/stat" 2>/dev/null)" || return 1
    [ "$state" != Z ] && [ "$state" != X ] || return 1
    comm="$(cat "/proc/$pid/comm" 2>/dev/null)" || return 1
    # /proc/PID/comm is cut at 15 characters.
    [ "$comm" = "${name:0:15}" ]
}

# The last lines of every log in DIR, for a failed start.
show_logs() {
    local f
    for f in "$DIR"/log/*; do
        [ -f "$f" ] || continue
        printf -- '----- last lines of %s -----\n' "$f" >&2
        tail -n 25 "$f" >&2 || true
    done
}

# A TCP port nothing listens on at 127.0.0.1, not in the list $@ (ports already chosen).
free_port() {
    local p tries=0
    while [ "$tries" -lt 200 ]; do
        tries=$((tries + 1))
        p=$((20000 + RANDOM % 30000))
        case " $* " in *" $p "*) continue ;; esac
        if command -v ss >/dev/null 2>&1; then
            if [ -n "$(ss -Htan "( sport = :$p )" 2>/dev/null)" ]; then continue; fi
        fi
        # Nothing accepts a connection there either.
        if (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; then continue; fi
        echo "$p"
        return 0
    done
    log "no free loopback port found"
    return 1
}

# Start daemon $1 in the foreground (its own flags tell it to stay there) as a background
# job of this shell, its output in DIR/log/<daemon>.out; record its PID.
launch() {
    local name="$1"
    shift
    "$@" </dev/null >>"$DIR/log/$name.out" 2>&1 &
    echo "$!" >"$DIR/pids/$name"
    log "started $name (pid $!)"
}

stop_cluster() {
    local name pid deadline any
    if [ -f "$DIR/slurm.conf" ] && is_running "$(recorded_pid slurmctld)" slurmctld &&
        command -v scancel >/dev/null 2>&1; then
        # Jobs of this cluster still queued or running: cancel them so that no job step
        # outlives slurmd.
        local jobs
        jobs="$(SLURM_CONF="$DIR/slurm.conf" timeout 10 squeue -h -o %A 2>/dev/null || true)"
        if [ -n "$jobs" ]; then
            log "cancelling the jobs still in the queue: $(tr '\n' ' ' <<<"$jobs")"
            # shellcheck disable=SC2086 # one word per job id
            SLURM_CONF="$DIR/slurm.conf" timeout 10 scancel --full $jobs 2>/dev/null || true
            deadline=$((SECONDS + 15))
            while [ "$SECONDS" -lt "$deadline" ] &&
                [ -n "$(SLURM_CONF="$DIR/slurm.conf" timeout 5 squeue -h -o %i 2>/dev/null || true)" ]; do
                sleep 0.5
            done
        fi
    fi
    # slurmd first, munged last (the others authenticate through it while shutting down).
    for name in slurmd slurmctld munged; do
        pid="$(recorded_pid "$name")"
        if is_running "$pid" "$name"; then
            log "stopping $name (pid $pid)"
            kill -TERM "$pid" 2>/dev/null || true
        fi
    done
    deadline=$((SECONDS + 20))
    while :; do
        any=0
        for name in "${DAEMONS[@]}"; do
            pid="$(recorded_pid "$name")"
            if is_running "$pid" "$name"; then any=1; fi
        done
        [ "$any" = 1 ] || break
        if [ "$SECONDS" -ge "$deadline" ]; then
            for name in "${DAEMONS[@]}"; do
                pid="$(recorded_pid "$name")"
                if is_running "$pid" "$name"; then
                    log "$name (pid $pid) still running after SIGTERM: SIGKILL"
                    kill -KILL "$pid" 2>/dev/null || true
                fi
            done
            deadline=$((SECONDS + 10))
        fi
        sleep 0.2
    done
    for name in "${DAEMONS[@]}"; do
        rm -f "$DIR/pids/$name"
    done
    log "stopped"
}

start_fail() {
    log "FAILED: $*"
    show_logs
    stop_cluster
    exit 1
}

start_cluster() {
    local tool host cpus mem hw ctld_port slurmd_port deadline state name
    for tool in munged mungekey slurmctld slurmd sinfo; do
        command -v "$tool" >/dev/null 2>&1 || {
            log "$tool not found (install slurm-wlm and munge: scripts/install-slurm.sh)"
            exit 1
        }
    done
    if [ "$(id -u)" != 0 ]; then
        log "must run as root (slurmd starts jobs as their user; SlurmUser is root)"
        exit 1
    fi
    mkdir -p "$DIR"
    DIR="$(cd "$DIR" && pwd -P)"
    if [ -n "$(ls -A "$DIR")" ]; then
        log "$DIR is not empty (a cluster of its own, or another folder); use an empty one"
        exit 1
    fi
    if [ "${#DIR}" -gt 90 ]; then
        log "$DIR is too long a path for the munge socket (${#DIR} > 90 characters)"
        exit 1
    fi
    case "$DIR" in *[[:space:]]*)
        log "'$DIR' has white space, which slurm.conf cannot hold"
        exit 1
        ;;
    esac
    # munged checks that no one else can write to its folders, that the key's is private
    # and that everyone can reach the socket's.
    chmod 755 "$DIR"
    mkdir -m 755 "$DIR/munge" "$DIR/state" "$DIR/spool" "$DIR/log" "$DIR/run" "$DIR/pids"
    mkdir -m 700 "$DIR/munge/key"

    host="$(hostname -s)"
    hw="$(slurmd -C | head -n 1)"
    cpus="$(sed -nE 's/.* CPUs=([0-9]+).*/\1/p' <<<"$hw")"
    mem="$(sed -nE 's/.* RealMemory=([0-9]+).*/\1/p' <<<"$hw")"
    if [ -z "$cpus" ] || [ -z "$mem" ]; then
        log "cannot read CPUs and RealMemory from slurmd -C: $hw"
        exit 1
    fi
    trap 'start_fail "interrupted"' INT TERM
    ctld_port="$(free_port)"
    slurmd_port="$(free_port "$ctld_port")"

    mungekey --create --keyfile="$DIR/munge/key/munge.key" --force >/dev/null
    chmod 600 "$DIR/munge/key/munge.key"

    cat >"$DIR/slurm.conf" <<EOF
# A private single-node cluster (yadefoam scripts/slurm-single-node.sh); everything under
# $DIR.
ClusterName=yadefoam-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$DIR/munge/munge.socket
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
PlugStackConfig=$DIR/plugstack.conf
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MailProg=/bin/true
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
KillWait=5
MinJobAge=300
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    : >"$DIR/plugstack.conf"
    export SLURM_CONF="$DIR/slurm.conf"
    log "$DIR/slurm.conf: node $host, $cpus CPUs, $mem MB; slurmctld on 127.0.0.1:$ctld_port, slurmd on 127.0.0.1:$slurmd_port"

    # munged refuses a socket whose folder, or any folder above it, not everyone may
    # search (a private temporary folder, say); --force makes that a warning, and every
    # client of this cluster runs as root.
    local force=() d="$DIR/munge"
    while [ "$d" != / ]; do
        if [ -z "$(find "$d" -maxdepth 0 -perm -o+x)" ]; then
            log "$d is not searchable by all: munged --force (its socket serves root only)"
            force=(--force)
            break
        fi
        d="$(dirname "$d")"
    done
    launch munged munged --foreground "${force[@]}" \
        --key-file="$DIR/munge/key/munge.key" \
        --socket="$DIR/munge/munge.socket" \
        --pid-file="$DIR/run/munged.pid" \
        --log-file="$DIR/log/munged.log" \
        --seed-file="$DIR/munge/munged.seed"
    deadline=$((SECONDS + 15))
    until [ -S "$DIR/munge/munge.socket" ]; do
        is_running "$(recorded_pid munged)" munged || start_fail "munged exited"
        [ "$SECONDS" -lt "$deadline" ] || start_fail "no munge socket after 15 s"
        sleep 0.1
    done
    if ! munge -n --socket="$DIR/munge/munge.socket" | unmunge --socket="$DIR/munge/munge.socket" >/dev/null; then
        start_fail "munge/unmunge through $DIR/munge/munge.socket failed"
    fi

    launch slurmctld slurmctld -D -f "$DIR/slurm.conf"
    launch slurmd slurmd -D -f "$DIR/slurm.conf"

    deadline=$((SECONDS + ${SLURM_SINGLE_NODE_TIMEOUT:-60}))
    while :; do
        for name in "${DAEMONS[@]}"; do
            is_running "$(recorded_pid "$name")" "$name" || start_fail "$name exited"
        done
        state="$(timeout 10 sinfo -h -N -n "$host" -o %T 2>/dev/null | head -n 1 || true)"
        case "$state" in
            idle) break ;;
        esac
        [ "$SECONDS" -lt "$deadline" ] ||
            start_fail "node $host not idle after ${SLURM_SINGLE_NODE_TIMEOUT:-60} s (state: ${state:-no answer from sinfo})"
        sleep 0.5
    done
    trap - INT TERM
    log "node $host idle; $(sinfo -h -o '%P %a %D %C' | head -n 1) (partition avail nodes CPUs A/I/O/T)"
    printf 'export SLURM_CONF=%q\n' "$DIR/slurm.conf"
}

[ "$#" = 2 ] || usage
CMD="$1"
DIR="$2"
case "$CMD" in
    start) start_cluster ;;
    stop)
        if [ ! -d "$DIR" ]; then
            log "no folder $DIR: nothing to stop"
            exit 0
        fi
        DIR="$(cd "$DIR" && pwd -P)"
        stop_cluster
        ;;
    env)
        DIR="$(cd "$DIR" && pwd -P)"
        [ -f "$DIR/slurm.conf" ] || {
            log "no $DIR/slurm.conf (run: $0 start $DIR)"
            exit 1
        }
        printf 'export SLURM_CONF=%q\n' "$DIR/slurm.conf"
        ;;
    *) usage ;;
esac
