#!/usr/bin/env bash
# Benchmark of issue 5: pontryagin solve vs the paper's method in scipy vs CasADi + IPOPT,
# the one-link problem from a zero guess. Needs bench/.venv (bench/setup.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin pontryagin
exec bench/.venv/bin/python bench/solve_one_link.py "$@"
