#!/usr/bin/env bash
# Main job: venv, FMU build, validation, standalone runs, all scenarios, robustness, tables, figures.
#   bash scripts/run_all.sh            # full 1000 s runs (about 1-2 minutes per run and core)
#   T_END=200 bash scripts/run_all.sh  # shorter runs (metrics window = last 20 %)
# Results go to results/ (tables metrics.md/.csv/.json, robustness.*, runs/, figures/).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
VENV=$ROOT/.venv
REQ=$ROOT/scripts/requirements.txt
T_END=${T_END:-1000}

# 1. venv (re-installed when requirements.txt changes)
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV"
fi
STAMP=$VENV/.requirements.sha256
WANT=$(sha256sum "$REQ" | cut -d' ' -f1)
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$WANT" ]; then
  "$VENV/bin/python" -m pip install --quiet --upgrade pip
  "$VENV/bin/python" -m pip install --quiet -r "$REQ"
  echo "$WANT" > "$STAMP"
fi
PY=$VENV/bin/python
export MPLBACKEND=Agg

# 2. FMUs
bash scripts/build_fmus.sh
for f in target/fmu/AdaptiveFeedforward.fmu target/fmu/KnuckleCylinder.fmu; do
  [ -f "$f" ] || { echo "missing $f after build" >&2; exit 1; }
done

mkdir -p results
# 3. validation (non-zero exit on any problem) and the standalone fmpy runs
"$PY" scripts/standalone.py --out results

# 4. all scenarios and the robustness comparison (2 worker processes), tables
"$PY" scripts/scenarios.py --t-end "$T_END" --out results

# 5. figures
"$PY" scripts/figures.py --results results

echo "run_all: done; tables in results/metrics.md and results/robustness.md, figures in results/figures/"
