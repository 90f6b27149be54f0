#!/usr/bin/env bash
# Create or update the Python venv at .venv: the pinned packages of scripts/requirements.txt, then
# the package knuckle_cosim (scripts/pyproject.toml) installed editable. Re-installs only when
# requirements.txt or pyproject.toml changed. Prints the venv's python on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$PWD/.venv
REQ=$PWD/scripts/requirements.txt
PROJ=$PWD/scripts/pyproject.toml
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV" >&2
fi
STAMP=$VENV/.requirements.sha256
WANT=$(cat "$REQ" "$PROJ" | sha256sum | cut -d' ' -f1)
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$WANT" ]; then
  PIP=("$VENV/bin/python" -m pip --disable-pip-version-check)
  "${PIP[@]}" install --quiet -r "$REQ" >&2
  "${PIP[@]}" install --quiet --no-build-isolation --no-deps -e "$PWD/scripts" >&2
  echo "$WANT" > "$STAMP"
fi
echo "$VENV/bin/python"
