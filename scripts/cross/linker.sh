#!/usr/bin/env bash
# Linker of the win64 cross build (scripts/build_fmus.sh sets it; the real linker is
# $KNUCKLE_CROSS_CC, default x86_64-w64-mingw32-gcc).
#
# Why a wrapper: GNU ld for PE sorts the import-table sections (.idata$*) by the path of the
# archive they come from. Rust's std bundles its raw-dylib imports (bcryptprimitives.dll,
# api-ms-win-core-synch-l1-2-0.dll) into libstd-*.rlib in the target directory, whose absolute
# path then sorts before or after /usr/x86_64-w64-mingw32/lib/lib*.a depending on where the
# clone is (/tmp/... vs /work/...), and the DLL bytes differ. So the link runs in the directory
# of the output (target/cross/<triple>/release/deps, where the rlibs are) with those paths made
# relative: the same order, and the same bytes, wherever the clone is.
set -euo pipefail
cc=${KNUCKLE_CROSS_CC:-x86_64-w64-mingw32-gcc}
out=""
prev=""
for a in "$@"; do
  [ "$prev" = "-o" ] && out=$a
  prev=$a
done
if [ -z "$out" ] || [ "${out#/}" = "$out" ]; then
  exec "$cc" "$@"
fi
dir=$(dirname "$out")
args=()
for a in "$@"; do
  args+=("${a//"$dir"\//}")
done
cd "$dir"
exec "$cc" "${args[@]}"
