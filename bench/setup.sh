#!/usr/bin/env bash
# Create (or update) the Python venv for bench/ scripts: bench/.venv (gitignored).
# Idempotent: re-running only installs what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x bench/.venv/bin/python ]; then
    python3 -m venv bench/.venv
fi
bench/.venv/bin/pip install --quiet -r bench/requirements.txt
bench/.venv/bin/python -c "import numpy, scipy, casadi; print('numpy', numpy.__version__, 'scipy', scipy.__version__, 'casadi', casadi.__version__)"
