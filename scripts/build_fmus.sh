#!/usr/bin/env bash
# Build the release binaries and write target/fmu/AdaptiveFeedforward.fmu and
# target/fmu/KnuckleCylinder.fmu (FMI 2.0), and their FMI 3.0 editions
# target/fmu/fmi3/AdaptiveFeedforward.fmu and target/fmu/fmi3/KnuckleCylinder.fmu (the same
# binaries). The same sources give the same bytes.
#
# Platforms (docs/src/platforms.md):
#   linux64 (x86_64-linux): the machine's cargo/rustc (rustup), linked by zig against glibc 2.17
#     (`cargo zigbuild --target x86_64-unknown-linux-gnu.2.17`; the pinned zig toolchain is
#     installed into .venv-cross by scripts/venv_cross.sh, pip only); only with ZIG=0, or when
#     that install fails, it is linked by the system linker against the machine's glibc instead,
#     with a message;
#   win64 (x86_64-windows): Debian's rustc-web with -Zbuild-std, linked by mingw-w64;
#   aarch64-linux: Debian's rustc-web with -Zbuild-std, linked by zig against glibc 2.17;
#   x86_64-darwin and aarch64-darwin (FMI 3.0), and darwin64 (FMI 2.0: the universal file of
#     both): Debian's rustc-web with -Zbuild-std, linked and ad-hoc signed by zig (deployment
#     targets macOS 10.12 and 11.0), stripped by llvm-strip, then signed again (scripts/
#     cross/macho_sign.py) so that the signature covers the final bytes.
# The cross tools come from `bash scripts/install_cross.sh` (Debian packages, and the pinned zig
# toolchain of scripts/requirements-cross.txt in .venv-cross/). A platform whose tools are
# missing is skipped with a message saying what is missing and how to get it.
#   WIN64=auto (default)  build win64 if the cross tools are there, else skip it
#   WIN64=1               win64 is required: fail if the cross tools are missing (CI)
#   WIN64=0               no win64
#   AARCH64=auto/1/0      the same for aarch64-linux
#   MACOS=auto/1/0        the same for the macOS binaries
#   ZIG=auto/1/0          the same for the glibc 2.17 floor of linux64 (0: link with the
#                         system linker against the machine's glibc)
# The packer fmu_pack is built by the same linux64 build (zig, or the system linker with ZIG=0),
# so the workspace is compiled once for this machine. Last, scripts/build_container.sh builds the
# container runtime of ClosedLoop.fmu (target/container/).
# The cross builds go to $CARGO_TARGET_DIR/cross (default target/cross) so that they never
# invalidate the host build; their cargo configurations are scripts/cross/*.toml. The aarch64
# binaries are in target/cross/aarch64-unknown-linux-gnu/release/lib<crate>.so ($arm_dir
# below); FMI 2.0 has no platform name for them, so only the FMI 3.0 FMUs pack them.
set -euo pipefail
cd "$(dirname "$0")/.."
target="${CARGO_TARGET_DIR:-target}"
WIN64=${WIN64:-auto}
AARCH64=${AARCH64:-auto}
MACOS=${MACOS:-auto}
ZIG=${ZIG:-auto}
SECONDS=0
# The zig toolchain (PyPI ziglang and cargo-zigbuild, pinned in scripts/requirements-cross.txt).
CROSS_VENV=${KNUCKLE_CROSS_VENV:-$PWD/.venv-cross}
ZIGBUILD="$CROSS_VENV/bin/cargo-zigbuild"
zig_missing() {
  if [ -x "$ZIGBUILD" ] && "$CROSS_VENV/bin/python" -m ziglang version >/dev/null 2>&1; then
    return
  fi
  echo "zig and cargo-zigbuild in $CROSS_VENV (scripts/requirements-cross.txt)"
}
# cargo-zigbuild runs zig as `python3 -m ziglang` of the venv, first on PATH.
zig_env=(env "PATH=$CROSS_VENV/bin:$PATH")

# linux64 / x86_64-linux: the machine's toolchain; zig links against glibc 2.17. The zig
# toolchain needs only pip, so it is installed here when it is missing (scripts/venv_cross.sh).
linux_dir="$target/release"
# (KNUCKLE_CROSS_VENV names a zig venv made elsewhere, which is used as it is.)
if [ "$ZIG" != 0 ] && [ -z "${KNUCKLE_CROSS_VENV:-}" ]; then
  bash scripts/venv_cross.sh || echo "build_fmus: scripts/venv_cross.sh failed (pip from PyPI)" >&2
fi
missing=$(zig_missing)
if [ "$ZIG" != 0 ] && [ -z "$missing" ]; then
  "${zig_env[@]}" "$ZIGBUILD" zigbuild --release --locked \
    --target x86_64-unknown-linux-gnu.2.17 -p adaptive-feedforward-fmu -p knuckle-cylinder-fmu
  # the packer from the same build (the same triple and flags: only its own crate compiles), so
  # the workspace is compiled once for this machine, not once more for the host triple
  "${zig_env[@]}" "$ZIGBUILD" zigbuild --release --locked \
    --target x86_64-unknown-linux-gnu.2.17 -p knuckle --bin fmu_pack
  linux_dir="$target/x86_64-unknown-linux-gnu/release"
  echo "build_fmus: linux64 built against glibc 2.17 (zig) in ${SECONDS} s" >&2
else
  if [ "$ZIG" = 1 ]; then
    echo "build_fmus: ZIG=1 but the zig toolchain is missing: $missing" >&2
    echo "build_fmus: install it with: bash scripts/venv_cross.sh" >&2
    exit 1
  fi
  [ "$ZIG" = 0 ] || cat >&2 <<MSG
build_fmus: *** glibc 2.17 floor SKIPPED: missing $missing.
build_fmus: *** linux64 is linked against this machine's glibc instead and will not load on
build_fmus: *** older systems (RHEL 8, Ubuntu 20.04, Debian 11). To get the floor, run
build_fmus: ***   bash scripts/venv_cross.sh   (pip from PyPI; no root needed)
build_fmus: *** and then this script again.
MSG
  cargo build --release --locked -p adaptive-feedforward-fmu -p knuckle-cylinder-fmu
  cargo build --release --locked -p knuckle --bin fmu_pack
  echo "build_fmus: linux64 built in ${SECONDS} s (glibc of this machine)" >&2
fi

# The Debian toolchain of the cross builds (never the rustup proxies in ~/.cargo/bin).
CROSS_RUSTC=${CROSS_RUSTC:-/usr/bin/rustc}
CROSS_CARGO=${CROSS_CARGO:-/usr/bin/cargo}
CROSS_LINKER=${CROSS_LINKER:-x86_64-w64-mingw32-gcc}
LLVM_STRIP=${LLVM_STRIP:-llvm-strip}
WIN_TRIPLE=x86_64-pc-windows-gnu
ARM_TRIPLE=aarch64-unknown-linux-gnu
MAC_TRIPLES=(x86_64-apple-darwin aarch64-apple-darwin)
cross_target="$target/cross"

# Prints what is missing for a cross build that needs the tools $@ ("zig" for the zig
# toolchain, else "command (Debian package)"); nothing when it can run.
cross_missing() {
  local miss=()
  [ -x "$CROSS_RUSTC" ] || miss+=("$CROSS_RUSTC (rustc-web)")
  [ -x "$CROSS_CARGO" ] || miss+=("$CROSS_CARGO (cargo-web)")
  if [ -x "$CROSS_RUSTC" ]; then
    local src
    src="$("$CROSS_RUSTC" --print sysroot)/lib/rustlib/src/rust/library/Cargo.lock"
    [ -f "$src" ] || miss+=("the std sources $src (rust-web-src)")
  fi
  local t
  for t in "$@"; do
    if [ "$t" = zig ]; then
      t=$(zig_missing)
      [ -z "$t" ] || miss+=("$t")
    else
      command -v "${t%% *}" >/dev/null || miss+=("$t")
    fi
  done
  echo "${miss[*]:-}"
}

# cross_wanted LABEL VAR TOOLS...: 0 (true) when the cross build LABEL is to run, by the
# setting $VAR (auto/1/0); exits when it is 1 and tools are missing; prints the skip message
# when it is auto.
cross_wanted() {
  local label=$1 var=$2 setting=${!2} missing
  shift 2
  [ "$setting" != 0 ] || { echo "build_fmus: $label skipped ($var=0)" >&2; return 1; }
  missing=$(cross_missing "$@")
  [ -n "$missing" ] || return 0
  if [ "$setting" = 1 ]; then
    echo "build_fmus: $var=1 but the $label cross tools are missing: $missing" >&2
    echo "build_fmus: install them with: bash scripts/install_cross.sh" >&2
    exit 1
  fi
  cat >&2 <<MSG
build_fmus: *** $label SKIPPED: the cross tools are not installed (missing: $missing).
build_fmus: *** The FMUs will not hold the $label binaries. To add them, run
build_fmus: ***   bash scripts/install_cross.sh   (apt-get and pip, Debian 12; needs root or sudo)
build_fmus: *** and then this script again.
MSG
  return 1
}

# cross_build TOML TRIPLE [cargo --config ...]: both FMU crates for TRIPLE in one cargo run,
# into $cross_target (default target/cross) so that it never invalidates the host build. A
# triple that ends in .2.17 (the glibc floor) or is an Apple one is built by cargo-zigbuild: zig
# links (and reads MACOSX_DEPLOYMENT_TARGET, as rustc does).
cross_build() {
  local toml=$1 triple=$2
  shift 2
  local sysroot version cargo_home remap driver=("$CROSS_CARGO") sub=build
  sysroot=$("$CROSS_RUSTC" --print sysroot)
  version=$("$CROSS_RUSTC" --version | cut -d' ' -f2)
  cargo_home=${CARGO_HOME:-$HOME/.cargo}
  # Path remapping: the binaries must not record where this clone, the std sources or the crate
  # registry are (panic locations carry source paths), so that two clones give the same bytes.
  remap="target.${triple%.2.17}.rustflags=[\
'--remap-path-prefix=$PWD=.',\
'--remap-path-prefix=$sysroot/lib/rustlib/src/rust=/rustc/$version',\
'--remap-path-prefix=$cargo_home/registry/src=/cargo/registry/src']"
  case "$triple" in
    *.2.17 | *-apple-darwin)
      driver=("${zig_env[@]}" "CARGO=$CROSS_CARGO" "$ZIGBUILD")
      sub=zigbuild ;;
  esac
  # RUSTFLAGS would replace the target's rustflags (static linking, stripping): keep them out.
  # RUSTC_BOOTSTRAP=1 allows -Zbuild-std (std is built from rust-web-src for the target, with
  # panic_unwind: the cdylibs use panic=unwind, as the linux64 build, to contain panics).
  env -u RUSTFLAGS -u CARGO_ENCODED_RUSTFLAGS -u RUSTUP_TOOLCHAIN -u RUSTC_WRAPPER \
    RUSTC_BOOTSTRAP=1 RUSTC="$CROSS_RUSTC" KNUCKLE_CROSS_CC="$CROSS_LINKER" \
    "${driver[@]}" --config "$toml" --config "$remap" "$@" \
    "$sub" --release --locked -Zbuild-std=std,panic_unwind --target "$triple" \
    --target-dir "$cross_target" -p adaptive-feedforward-fmu -p knuckle-cylinder-fmu
}

# win64 (x86_64-windows): config scripts/cross/win64.toml. The linker is CROSS_LINKER behind
# scripts/cross/linker.sh (relative archive paths, so that the import table does not depend on
# where the clone is; see there).
win_dir=""
t0=$SECONDS
if cross_wanted win64 WIN64 "$CROSS_LINKER (gcc-mingw-w64-x86-64)"; then
  cross_build scripts/cross/win64.toml "$WIN_TRIPLE" \
    --config "target.$WIN_TRIPLE.linker='$PWD/scripts/cross/linker.sh'"
  win_dir="$cross_target/$WIN_TRIPLE/release"
  echo "build_fmus: win64 built in $((SECONDS - t0)) s" >&2
fi

# aarch64-linux: config scripts/cross/aarch64.toml, linked by zig against glibc 2.17. Output:
# $cross_target/aarch64-unknown-linux-gnu/release/lib<crate>.so; arm_dir names that directory
# (empty when skipped).
arm_dir=""
t0=$SECONDS
if cross_wanted aarch64-linux AARCH64 zig; then
  cross_build scripts/cross/aarch64.toml "$ARM_TRIPLE.2.17"
  arm_dir="$cross_target/$ARM_TRIPLE/release"
  echo "build_fmus: aarch64-linux built against glibc 2.17 (zig) in $((SECONDS - t0)) s" >&2
fi

# macOS: config scripts/cross/macos.toml, linked and ad-hoc signed by zig, one cargo run per
# architecture (each its own deployment target: MAC_MIN). Then llvm-strip removes the local
# symbols and scripts/cross/macho_sign.py signs again (a signature holds only for the bytes it
# was made of). Outputs: $cross_target/<triple>/release/lib<crate>.dylib (mac_dirs).
MAC_MIN=(10.12 11.0)
mac_dirs=()
t0=$SECONDS
if cross_wanted macOS MACOS zig "$LLVM_STRIP (llvm)"; then
  for i in 0 1; do
    tr=${MAC_TRIPLES[$i]}
    MACOSX_DEPLOYMENT_TARGET=${MAC_MIN[$i]} cross_build scripts/cross/macos.toml "$tr"
    d="$cross_target/$tr/release"
    for f in "$d"/libadaptive_feedforward.dylib "$d"/libknuckle_cylinder.dylib; do
      "$LLVM_STRIP" -x "$f"
      "$CROSS_VENV/bin/python" scripts/cross/macho_sign.py "$f"
    done
    mac_dirs+=("$d")
  done
  echo "build_fmus: macOS (${MAC_TRIPLES[*]}) built in $((SECONDS - t0)) s" >&2
fi
# Pack both editions: target/fmu/<id>.fmu (FMI 2.0: linux64, win64, darwin64) and
# target/fmu/fmi3/<id>.fmu (FMI 3.0: x86_64-linux, x86_64-windows, aarch64-linux,
# x86_64-darwin, aarch64-darwin), from the same binaries. A platform whose build was skipped
# is left out of both.
pack=(--linux "$linux_dir" --out target/fmu)
if [ -n "$win_dir" ]; then pack+=(--windows "$win_dir"); fi
if [ -n "$arm_dir" ]; then pack+=(--aarch64 "$arm_dir"); fi
if [ ${#mac_dirs[@]} -eq 2 ]; then pack+=(--macos-x86_64 "${mac_dirs[0]}" --macos-aarch64 "${mac_dirs[1]}"); fi
"$linux_dir/fmu_pack" "${pack[@]}"
# The container runtime of target/fmu/ClosedLoop.fmu (python -m knuckle_cosim system): the FMU
# Manipulation Toolbox's C sources, for the same platforms (scripts/build_container.sh).
t0=$SECONDS
bash scripts/build_container.sh
echo "build_fmus: container runtime built in $((SECONDS - t0)) s" >&2
