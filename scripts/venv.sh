#!/usr/bin/env bash
# Create or update the Python venv at .venv from scripts/requirements.txt (pinned versions).
# Re-installs only when requirements.txt changed. Prints the venv's python on stdout.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=$PWD/.venv
REQ=$PWD/scripts/requirements.txt
if [ ! -x "$VENV/bin/python" ]; then
  python3 -m venv "$VENV" >&2
fi
STAMP=$VENV/.requirements.sha256
WANT=$(sha256sum "$REQ" | cut -d' ' -f1)
if [ ! -f "$STAMP" ] || [ "$(cat "$STAMP")" != "$WANT" ]; then
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r "$REQ" >&2
  echo "$WANT" > "$STAMP"
fi
echo "$VENV/bin/python"
