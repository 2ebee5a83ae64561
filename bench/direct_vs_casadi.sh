#!/usr/bin/env bash
# Direct-method benchmark (issue 6): pontryagin's transcription + IPOPT (FFI) against
# CasADi + IPOPT on the same transcription, mesh, guess and IPOPT options.
# Needs: coinor-libipopt-dev (Debian) and bench/setup.sh (the Python venv with casadi).
# Usage: bench/direct_vs_casadi.sh [N]
set -euo pipefail
cd "$(dirname "$0")/.."
N="${1:-150}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-target}"
cargo bench --features ipopt --bench direct_one_link -- "$N" 2>/dev/null | grep '^pontryagin'
bench/.venv/bin/python bench/direct_vs_casadi.py --n "$N"
echo "load average: $(cut -d' ' -f1-3 /proc/loadavg)"
