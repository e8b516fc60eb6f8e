#!/usr/bin/env bash
# The whole test suite, on a fresh Debian 12 machine: installs YADE, OpenFOAM and the
# project's porousIcoFoam (scripts/install-externals.sh, idempotent), then runs every
# test, including those that drive the real YADE and OpenFOAM.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/check-toolchain.sh
if [ -x scripts/install-externals.sh ]; then
  bash scripts/install-externals.sh
fi
if [ -f .externals/env.sh ]; then
  # shellcheck disable=SC1091
  source .externals/env.sh
fi
cargo test --all-targets --no-fail-fast "$@"
