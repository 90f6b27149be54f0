#!/usr/bin/env bash
# Build the FMU Manipulation Toolbox's container runtime (the C library that runs a container FMU)
# from its pinned source distribution, for the platforms of our FMUs, into target/container/:
#   linux64/container.so     zig cc -target x86_64-linux-gnu.2.17 (glibc 2.17 floor; with ZIG=0,
#                            or without the zig toolchain, the system cc against this glibc)
#   win64/container.dll      mingw-w64 gcc (WIN64=auto/1/0 as in build_fmus.sh)
#   darwin64/container.dylib zig cc for x86_64 (macOS 10.12) and arm64 (11.0), llvm-strip -x,
#                            scripts/cross/macho_sign.py, then one universal file (MACOS=auto/1/0)
# The toolbox's wheel ships prebuilt runtimes, but its linux64 one needs GLIBC_2.34 (dlopen and
# pthread_* moved into libc there), so ClosedLoop.fmu carries these instead (knuckle_cosim.system).
# The source is PyPI's sdist of the version pinned in scripts/requirements.txt (pip download,
# cached in target/container/src). Prints nothing on stdout; messages on stderr.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
out="$target/container"
WIN64=${WIN64:-auto}
MACOS=${MACOS:-auto}
ZIG=${ZIG:-auto}
CROSS_VENV=${KNUCKLE_CROSS_VENV:-$PWD/.venv-cross}
LLVM_STRIP=${LLVM_STRIP:-llvm-strip}
MINGW=${CROSS_LINKER:-x86_64-w64-mingw32-gcc}
version=$(sed -n 's/^fmu-manipulation-toolbox==//p' scripts/requirements.txt)
[ -n "$version" ] || { echo "build_container: no fmu-manipulation-toolbox pin in scripts/requirements.txt" >&2; exit 1; }
src="$out/src/fmu_manipulation_toolbox-$version"
if [ ! -f "$src/container/container.c" ]; then
  mkdir -p "$out/src"
  # pip of a venv of ours (the system python3 may have none)
  py=python3
  for p in "$PWD/.venv/bin/python" "$CROSS_VENV/bin/python"; do
    if [ -x "$p" ]; then py=$p; break; fi
  done
  "$py" -m pip download --quiet --disable-pip-version-check --no-deps --no-binary :all: \
    -d "$out/src" "fmu-manipulation-toolbox==$version" >&2
  tar -xzf "$out/src/fmu_manipulation_toolbox-$version.tar.gz" -C "$out/src"
fi
names=(config container convert datalog fmi2 fmi3 fmu hash library logger profile solver thread)
sources=()
for n in "${names[@]}"; do sources+=("$PWD/$src/container/$n.c"); done
gen="$out/include"
mkdir -p "$gen"
# version.h (made by the toolbox's CMake from git) and Windows.h (the sources include it with a
# capital W, mingw-w64 ships windows.h)
printf '#ifndef VERSION_H\n#define VERSION_H\n#define VERSION_TAG "%s"\n#endif\n' "$version" > "$gen/version.h"
echo '#include <windows.h>' > "$gen/Windows.h"
# the toolbox's release flags (cmake/fmutool.cmake); C23 with GNU extensions, as its CMake sets it
flags=(-std=gnu2x -O3 -fno-math-errno -fno-trapping-math -shared -I"$gen" -I"$PWD/$src/fmu_manipulation_toolbox/resources/fmi")
zig_ok() { [ -x "$CROSS_VENV/bin/python" ] && "$CROSS_VENV/bin/python" -m ziglang version >/dev/null 2>&1; }
zigcc=("$CROSS_VENV/bin/python" -m ziglang cc)

# Built again only when this script, the signing scripts, the version or what the settings
# resolve to change: WIN64=auto with mingw-w64 present builds what WIN64=1 builds, so a CI build
# (WIN64=1 MACOS=1) serves the main job's (auto) as it is. A setting of 1 whose tools are
# missing resolves to "missing", which no written stamp holds: the build then says why.
resolve() { # setting, tools-present (0/1)
  if [ "$1" = 0 ]; then echo 0; elif [ "$2" = 1 ]; then echo 1; elif [ "$1" = 1 ]; then echo missing; else echo 0; fi
}
have_win=0; command -v "$MINGW" >/dev/null && have_win=1
have_mac=0; zig_ok && command -v "$LLVM_STRIP" >/dev/null && have_mac=1
have_zig=0; zig_ok && have_zig=1
stamp_want=$(cat "$0" scripts/cross/macho_sign.py scripts/cross/macho_fat.py | sha256sum | cut -c1-16)
stamp_want="$stamp_want $version zig=$(resolve "$ZIG" $have_zig) win64=$(resolve "$WIN64" $have_win) darwin64=$(resolve "$MACOS" $have_mac)"
if [ "$(cat "$out/.stamp" 2>/dev/null)" = "$stamp_want" ] && [ -f "$out/linux64/container.so" ]; then
  echo "build_container: target/container up to date ($(ls -d "$out"/{linux64,win64,darwin64} 2>/dev/null | xargs -n1 basename | xargs))" >&2
  exit 0
fi
rm -f "$out/.stamp"

build_linux() {
  mkdir -p "$out/linux64"
  if [ "$ZIG" != 0 ] && zig_ok; then
    "${zigcc[@]}" -target x86_64-linux-gnu.2.17 "${flags[@]}" -fPIC -fvisibility=hidden -s "${sources[@]}" \
      -lpthread -ldl -lm -o "$out/linux64/container.so"
    echo "build_container: linux64 against glibc 2.17 (zig)" >&2
  else
    [ "$ZIG" != 1 ] || { echo "build_container: ZIG=1 but the zig toolchain is missing" >&2; return 1; }
    cc "${flags[@]}" -fPIC -fvisibility=hidden -s "${sources[@]}" -lpthread -ldl -lm -o "$out/linux64/container.so"
    echo "build_container: linux64 against this machine's glibc (no zig toolchain or ZIG=0)" >&2
  fi
}

build_win() {
  rm -rf "$out/win64"
  if [ "$WIN64" != 0 ] && command -v "$MINGW" >/dev/null; then
    mkdir -p "$out/win64"
    # config.h defines __attribute__(x) away on _WIN32 (for MSVC): windows.h first, before it
    "$MINGW" "${flags[@]}" -s -static-libgcc -include windows.h "${sources[@]}" -limagehlp \
      -o "$out/win64/container.dll"
    echo "build_container: win64 (mingw-w64)" >&2
  elif [ "$WIN64" = 1 ]; then
    echo "build_container: WIN64=1 but $MINGW is missing (bash scripts/install_cross.sh)" >&2
    return 1
  else
    echo "build_container: win64 SKIPPED ($MINGW missing or WIN64=0)" >&2
  fi
}

build_mac() {
  rm -rf "$out/darwin64" "$out/mac"
  if [ "$MACOS" != 0 ] && zig_ok && command -v "$LLVM_STRIP" >/dev/null; then
    mkdir -p "$out/mac" "$out/darwin64"
    for t in x86_64-macos.10.12 aarch64-macos.11.0; do
      f="$out/mac/container-${t%%-*}.dylib"
      "${zigcc[@]}" -target "$t" "${flags[@]}" -fPIC -fvisibility=hidden "${sources[@]}" \
        -Wl,-install_name,@rpath/container.dylib -o "$f"
      "$LLVM_STRIP" -x "$f"
      "$CROSS_VENV/bin/python" scripts/cross/macho_sign.py "$f"
    done
    python3 scripts/cross/macho_fat.py "$out/darwin64/container.dylib" \
      "$out/mac/container-x86_64.dylib" "$out/mac/container-aarch64.dylib"
    echo "build_container: darwin64 (universal x86_64 + arm64, zig)" >&2
  elif [ "$MACOS" = 1 ]; then
    echo "build_container: MACOS=1 but zig or $LLVM_STRIP is missing (bash scripts/install_cross.sh)" >&2
    return 1
  else
    echo "build_container: darwin64 SKIPPED (zig or $LLVM_STRIP missing, or MACOS=0)" >&2
  fi
}

# the three platforms at once (each compiler runs its files one after the other)
build_linux & p_linux=$!
build_win & p_win=$!
build_mac & p_mac=$!
wait "$p_linux"
wait "$p_win"
wait "$p_mac"
echo "$stamp_want" > "$out/.stamp"
