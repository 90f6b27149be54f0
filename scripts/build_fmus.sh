#!/usr/bin/env bash
# Build the release binaries and write target/fmu/AdaptiveFeedforward.fmu and
# target/fmu/KnuckleCylinder.fmu. The same sources give the same bytes.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
cargo build --release --locked -p adaptive-feedforward-fmu -p knuckle-cylinder-fmu
cargo build --release --locked -p knuckle --bin fmu_pack
"$target/release/fmu_pack" "$target/release" target/fmu
