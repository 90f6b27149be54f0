#!/usr/bin/env bash
# All tests: build the FMUs, Rust unit and integration tests (release), fmpy tests (pytest) of the FMUs
# and of the package knuckle_cosim, and
# the platform tests (tests/wine/run.py: the win64 DLLs under Wine against the linux64 .so).
# Without the cross tools or Wine the platform tests are skipped with a message; WIN64=1 makes
# that a failure (CI: .ci/run installs them with scripts/install_cross.sh --wine).
set -euo pipefail
cd "$(dirname "$0")/.."
PY=$(bash scripts/venv.sh)
bash scripts/build_fmus.sh
cargo test --release --locked --workspace
MPLBACKEND=Agg "$PY" -m pytest -q tests/python
"$PY" tests/wine/run.py
