#!/usr/bin/env bash
# install-slurm.sh — install Debian's Slurm (slurm-wlm) and MUNGE for the real-Slurm test.
#
# tests/sweep.rs (a_sweep_runs_as_a_real_slurm_array) submits a `yadefoam sweep --slurm`
# array to a private single-node cluster that scripts/slurm-single-node.sh starts from
# these packages. This script only installs them; it starts nothing and configures
# nothing.
#
# What it does:
#   1. when slurm-wlm and munge are installed already: nothing (no root needed, instant);
#   2. otherwise, as root: apt-get update and apt-get install -y slurm-wlm munge, with a
#      /usr/sbin/policy-rc.d that answers 101 ("action forbidden") for the duration of the
#      install, so that the packages' maintainer scripts start no system munged, slurmctld
#      or slurmd (with Debian's default configuration they would clash with the private
#      cluster). An existing policy-rc.d is kept as it is and left in place.
#   3. reports any munged, slurmctld or slurmd that is running anyway (it stops none: they
#      are not this script's processes).
#
# Not root and the packages missing: under CI=true an error (CI must run the real-Slurm
# test); otherwise a note, exit 0, and the test falls back to running the tasks locally.
set -euo pipefail

APT_PACKAGES=(slurm-wlm munge)
POLICY_RC=/usr/sbin/policy-rc.d

export DEBIAN_FRONTEND=noninteractive

log() { printf 'install-slurm: %s\n' "$*"; }

pkg_installed() {
    dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q '^install ok installed$'
}

missing=()
for p in "${APT_PACKAGES[@]}"; do
    pkg_installed "$p" || missing+=("$p")
done
if [ "${#missing[@]}" = 0 ]; then
    log "${APT_PACKAGES[*]} present, skipping apt-get"
    exit 0
fi

if [ "$(id -u)" != 0 ]; then
    if [ "${CI:-}" = "true" ]; then
        log "missing ${missing[*]}; installing them needs root (CI=true: the real-Slurm test must run)" >&2
        exit 1
    fi
    log "NOTE: missing ${missing[*]} and not root: the real-Slurm test will run the array's tasks locally" >&2
    exit 0
fi

# A policy-rc.d of our own only when there is none; removed again however the install ends.
own_policy=0
remove_policy() {
    if [ "$own_policy" = 1 ]; then
        rm -f "$POLICY_RC"
        own_policy=0
    fi
}
trap remove_policy EXIT
if [ -e "$POLICY_RC" ]; then
    log "keeping the existing $POLICY_RC"
else
    printf '#!/bin/sh\n# Temporary (yadefoam scripts/install-slurm.sh): no service starts during apt-get install.\nexit 101\n' >"$POLICY_RC"
    chmod 755 "$POLICY_RC"
    own_policy=1
    log "wrote a temporary $POLICY_RC (exit 101: no service starts during the install)"
fi

log "missing: ${missing[*]}; running apt-get update and apt-get install"
apt-get update
apt-get install -y "${missing[@]}"
remove_policy

for d in munged slurmctld slurmd; do
    for pid in $(pgrep -x "$d" || true); do
        log "NOTE: a $d is running (pid $pid, not started by this script); it is left alone" >&2
    done
done
log "installed: $(dpkg-query -W -f='${Package} ${Version}\n' "${APT_PACKAGES[@]}" | tr '\n' ' ')"
