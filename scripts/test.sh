#!/usr/bin/env bash
# All tests: build the FMUs, Rust unit and integration tests (release), fmpy tests (pytest) of the
# FMUs and of the package knuckle_cosim.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=$(bash scripts/venv.sh)
bash scripts/build_fmus.sh
cargo test --release --locked --workspace
MPLBACKEND=Agg "$PY" -m pytest -q tests/python
