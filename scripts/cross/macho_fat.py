#!/usr/bin/env python3
"""A universal (fat) Mach-O file of thin 64-bit dylibs, in the order given, each at a 16 KiB
boundary (what `lipo -create` writes; the same layout as fmi::package::universal_macho, which
the packager uses for our own FMUs). The slices are copied byte for byte, so each keeps its code
signature.

    python3 scripts/cross/macho_fat.py OUT.dylib THIN_X86_64.dylib THIN_ARM64.dylib

scripts/build_container.sh uses it for the container runtime of ClosedLoop.fmu. Standard library only.
"""

from __future__ import annotations

import struct
import sys
from pathlib import Path

FAT_MAGIC = 0xCAFEBABE
MH_MAGIC_64 = 0xFEEDFACF
ALIGN_LOG2 = 14


def universal(slices: list[bytes]) -> bytes:
    align = 1 << ALIGN_LOG2
    start = -(-(8 + 20 * len(slices)) // align) * align
    header = struct.pack(">II", FAT_MAGIC, len(slices))
    body = b""
    for s in slices:
        if len(s) < 12 or struct.unpack_from("<I", s, 0)[0] != MH_MAGIC_64:
            raise SystemExit("macho_fat: a slice of a universal file must be a thin 64-bit Mach-O file")
        body += b"\0" * (-len(body) % align)
        cpu, sub = struct.unpack_from("<II", s, 4)
        header += struct.pack(">IIIII", cpu, sub, start + len(body), len(s), ALIGN_LOG2)
        body += s
    return header + b"\0" * (start - len(header)) + body


def main() -> int:
    if len(sys.argv) < 4:
        print(__doc__, file=sys.stderr)
        return 2
    out = Path(sys.argv[1])
    out.write_bytes(universal([Path(p).read_bytes() for p in sys.argv[2:]]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
