#!/usr/bin/env bash
# The whole test suite, on a fresh Debian 12 machine: installs YADE, OpenFOAM and the
# project's porousIcoFoam (scripts/install-externals.sh, idempotent) and Slurm
# (scripts/install-slurm.sh, idempotent), then runs every test, including those that drive
# the real YADE, OpenFOAM and Slurm, and ends with the number of tests that ran with YADE or
# OpenFOAM (counted from the externals ledger; none under CI=true fails).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/check-toolchain.sh
if [ -x scripts/install-externals.sh ]; then
  bash scripts/install-externals.sh
fi
# Debian's slurm-wlm and munge for the real-Slurm array test (tests/sweep.rs); quick when
# present, a note without root outside CI.
if [ -x scripts/install-slurm.sh ]; then
  bash scripts/install-slurm.sh
fi
if [ -f .externals/env.sh ]; then
  # shellcheck disable=SC1091
  source .externals/env.sh
fi
# The externals ledger: every test that finds YADE or OpenFOAM and runs with them appends
# `<test binary> <test name> <what>` to this file (tests/common/ledger.rs).
target_dir="${CARGO_TARGET_DIR:-target}"
case "$target_dir" in /*) ;; *) target_dir="$PWD/$target_dir" ;; esac
ledger="$target_dir/externals-ledger.txt"
mkdir -p "$target_dir"
rm -f "$ledger"
: >"$ledger"
export YADEFOAM_EXTERNALS_LEDGER="$ledger"
status=0
# cargo-nextest (on the project's machines with the toolchain) runs the tests of all
# binaries side by side, one process per test (.config/nextest.toml: which tests run alone
# or one at a time); without it, `cargo test` runs one binary after another.
if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --all-targets --no-fail-fast "$@" || status=$?
else
  echo "test.sh: cargo-nextest not found; running cargo test (binaries one after another)" >&2
  cargo test --all-targets --no-fail-fast "$@" || status=$?
fi
# Unique tests (binary and test name), by the program that starts the `what` field.
counts=$(awk '
  { key = $1 " " $2 }
  $3 ~ /^YADE/ && !(key in y) { y[key]; ny++ }
  $3 ~ /^OpenFOAM/ && !(key in f) { f[key]; nf++ }
  $3 ~ /^(YADE|OpenFOAM)/ && !(key in a) { a[key]; n++ }
  END { print n + 0, ny + 0, nf + 0 }
' "$ledger" || echo "0 0 0")
read -r total yade foam <<<"$counts"
echo "externals: $total tests ran with YADE or OpenFOAM (YADE $yade, OpenFOAM $foam); ledger: $ledger"
if [ "${CI:-}" = "true" ] && [ "$total" -eq 0 ]; then
  echo "error: CI=true but no test ran with YADE or OpenFOAM (empty ledger $ledger):" \
    "the tests that need them skipped or did not run" >&2
  [ "$status" -ne 0 ] || status=1
fi
exit "$status"
