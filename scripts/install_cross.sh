#!/usr/bin/env bash
# Install the win64 cross tools from Debian packages (Debian 12 "bookworm"; apt-get, root or
# sudo). Idempotent: does nothing when everything is installed already.
#   bash scripts/install_cross.sh          # cross build: rustc-web cargo-web rust-web-src
#                                          #   gcc-mingw-w64-x86-64
#   bash scripts/install_cross.sh --wine   # and Wine, for the tests under Wine (wine64 wine)
# Then `bash scripts/build_fmus.sh` puts binaries/win64 into both FMUs.
# The Debian rustc (/usr/bin/rustc, 1.96 in bookworm-security) is used only by the win64 build in
# scripts/build_fmus.sh; rustup's toolchain in ~/.cargo/bin stays first on PATH for everything
# else.
set -euo pipefail
pkgs=(rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64)
for a in "$@"; do
  case "$a" in
    --wine) pkgs+=(wine64 wine) ;;
    *) echo "usage: $0 [--wine]" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_cross: already installed: ${pkgs[*]}" >&2
  exit 0
fi
SUDO=""
if [ "$(id -u)" != 0 ]; then
  command -v sudo >/dev/null || { echo "install_cross: need root (or sudo) for apt-get" >&2; exit 1; }
  SUDO=sudo
fi
echo "install_cross: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
# Wait for the dpkg lock rather than fail when another apt-get runs on the machine.
$SUDO apt-get -o DPkg::Lock::Timeout=600 update -q >&2
$SUDO apt-get -o DPkg::Lock::Timeout=600 install -y -q --no-install-recommends "${missing[@]}" >&2
echo "install_cross: installed ${missing[*]}" >&2
