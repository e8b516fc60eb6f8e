#!/usr/bin/env bash
# Refuse, with the way out, a Rust toolchain older than the crate's rust-version
# (Cargo.toml). Debian 12's own cargo is 1.63; the crate needs the version below.
set -euo pipefail
cd "$(dirname "$0")/.."
need=$(sed -n 's/^rust-version *= *"\([0-9.]*\)".*/\1/p' Cargo.toml)
if ! command -v cargo >/dev/null 2>&1; then
  echo "error: no cargo on PATH; yadefoam needs Rust >= $need." >&2
  echo "  Install a current toolchain with rustup (https://rustup.rs), then: source ~/.cargo/env" >&2
  exit 1
fi
have=$(cargo --version | sed -n 's/^cargo \([0-9][0-9.]*\).*/\1/p')
if [ "$(printf '%s\n%s\n' "$need" "$have" | sort -V | head -n1)" != "$need" ]; then
  echo "error: cargo $have is older than the Rust $need yadefoam needs ($(command -v cargo))." >&2
  echo "  Debian 12's packaged cargo is 1.63. Install a current toolchain with rustup" >&2
  echo "  (https://rustup.rs; 'rustup update' for an existing one), then: source ~/.cargo/env" >&2
  exit 1
fi
