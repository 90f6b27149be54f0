"""Audit of every binary packed in the four FMUs (target/fmu/*.fmu, target/fmu/fmi3/*.fmu) and of
the container runtime in ClosedLoop.fmu (the same policy, no exception), read from the bytes as an
importer gets them (tests/platforms/binaries.py, no platform tools):

* ELF (linux64, x86_64-linux, aarch64-linux): the glibc 2.17 policy of manylinux2014, as
  auditwheel applies it: NEEDED only libc, libm, libdl, libpthread, librt, ld-linux, libgcc_s;
  no symbol version newer than GLIBC_2.17 (GCC_4.8.0); the exports exactly the fmi2*/fmi3*
  functions; no .symtab; no path of this clone, the cargo home or the std sources.
* Mach-O (darwin64: universal x86_64 + arm64; x86_64-darwin; aarch64-darwin): per slice the
  CPU, the deployment target (x86_64 10.12, arm64 11.0), the linked dylibs (system ones only),
  the exports (exactly the fmi2*/fmi3* functions), no local or debugging symbols, and an ad-hoc
  code signature whose every page hash matches the final bytes.

Each audit is also run once on a copy with a planted defect, which it must report.
A platform whose binaries the build skipped (no cross tools) is skipped here with a message;
MACOS=1 (CI) makes the macOS binaries required. The glibc floor is always required (build_fmus.sh
installs the zig toolchain with pip), except with ZIG=0, which builds without it.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys
import tempfile
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "tests" / "platforms"))
import binaries as B  # noqa: E402

_spec = importlib.util.spec_from_file_location("platforms_run", REPO / "tests/platforms/run.py")
_run = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_run)
FMI_FUNCTIONS = _run.FMI2_FUNCTIONS | _run.FMI3_FUNCTIONS

MODELS = ("AdaptiveFeedforward", "KnuckleCylinder")
ELF_FOLDERS = {"linux64": B.EM_X86_64, "x86_64-linux": B.EM_X86_64,
               "aarch64-linux": B.EM_AARCH64}
MACHO_FOLDERS = {"darwin64": [(B.CPU_X86_64, "10.12"), (B.CPU_ARM64, "11.0")],
                 "x86_64-darwin": [(B.CPU_X86_64, "10.12")],
                 "aarch64-darwin": [(B.CPU_ARM64, "11.0")]}


@functools.lru_cache(maxsize=1)
def loop_fmu() -> Path:
    """ClosedLoop.fmu as the main job writes it (knuckle_cosim.system.write_container_fmu, with
    the container runtime of scripts/build_container.sh), written afresh for this audit."""
    from knuckle_cosim import system

    if not (system.RUNTIME_DIR / "linux64" / "container.so").is_file():
        pytest.skip("no container runtime: run bash scripts/build_fmus.sh (it runs scripts/build_container.sh)")
    return system.write_container_fmu(Path(tempfile.mkdtemp(prefix="audit_")) / "ClosedLoop.fmu")


def packed() -> list[tuple[str, str, bytes]]:
    """(FMU name, folder, bytes) of every binary in the four FMUs, and of the container runtime
    in ClosedLoop.fmu (its nested FMUs are the two FMI 2.0 FMUs, audited as such)."""
    out = []
    for sub, ed in (("", "2.0"), ("fmi3", "3.0")):
        for mid in MODELS:
            fmu = REPO / "target" / "fmu" / sub / f"{mid}.fmu"
            if not fmu.is_file():
                pytest.skip(f"{fmu} is missing: run bash scripts/build_fmus.sh")
            with zipfile.ZipFile(fmu) as z:
                for n in z.namelist():
                    parts = n.split("/")
                    if parts[0] == "binaries" and len(parts) == 3:
                        out.append((f"{mid} {ed}", parts[1], z.read(n)))
    with zipfile.ZipFile(loop_fmu()) as z:
        for n in z.namelist():
            parts = n.split("/")
            if parts[0] == "binaries" and len(parts) == 3:
                out.append(("ClosedLoop 2.0", parts[1], z.read(n)))
    return out


def leaks(data: bytes) -> list[str]:
    home = Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))
    return [str(d) for d in (REPO, home, Path("/usr/lib/rustlib/src"))
            if str(d).encode() in data]


def elf_problems(data: bytes, machine: int) -> list[str]:
    elf = B.read_elf(data)
    probs = B.audit_elf(elf, machine)
    if elf.exports != FMI_FUNCTIONS:
        probs.append(f"exports: extra {sorted(elf.exports - FMI_FUNCTIONS)[:5]}, missing "
                     f"{sorted(FMI_FUNCTIONS - elf.exports)[:5]}")
    if elf.has_symtab:
        probs.append("not stripped (.symtab)")
    probs += [f"records {p}" for p in leaks(data)]
    return probs


def macho_problems(data: bytes, want: list[tuple[int, str]]) -> list[str]:
    slices = B.macho_slices(data)
    if [c for c, _ in slices] != [c for c, _ in want]:
        return [f"architectures {[B.CPU_NAMES.get(c, hex(c)) for c, _ in slices]}"]
    exports = {"_" + f for f in FMI_FUNCTIONS}
    probs = []
    for (cpu, s), (_, minos) in zip(slices, want):
        probs += [f"{B.CPU_NAMES[cpu]}: {p}"
                  for p in B.audit_macho(B.read_macho(s), cpu, minos, exports)]
    return probs + [f"records {p}" for p in leaks(data)]


def test_every_elf_meets_the_glibc_2_17_policy():
    elves = [(f, d, b) for f, d, b in packed() if d in ELF_FOLDERS]
    assert {d for _, d, _ in elves} >= {"linux64", "x86_64-linux"}
    report, bad = [], []
    for fmu, folder, data in elves:
        probs = elf_problems(data, ELF_FOLDERS[folder])
        floor = B.glibc_floor(B.read_elf(data))
        report.append(f"{fmu} {folder}: glibc >= {floor}, NEEDED "
                      f"{', '.join(B.read_elf(data).needed)}")
        if probs:
            bad.append(f"{fmu} binaries/{folder}: " + "; ".join(probs))
    print("\n".join(report))
    if bad and os.environ.get("ZIG") == "0":
        pytest.skip("built with ZIG=0 (no glibc 2.17 floor):\n" + "\n".join(bad))
    assert not bad, "\n".join(bad)


def test_every_macho_is_checked_as_shipped():
    machos = [(f, d, b) for f, d, b in packed() if d in MACHO_FOLDERS]
    if not machos:
        msg = "no macOS binaries in the FMUs (bash scripts/install_cross.sh, then build_fmus.sh)"
        if os.environ.get("MACOS") == "1":
            pytest.fail(msg + " but MACOS=1")
        pytest.skip(msg)
    assert {d for _, d, _ in machos} == set(MACHO_FOLDERS)
    bad = []
    for fmu, folder, data in machos:
        for cpu, s in B.macho_slices(data):
            m = B.read_macho(s)
            print(f"{fmu} {folder} {B.CPU_NAMES[cpu]}: minos {m.minos}, {len(data)} bytes, "
                  f"dylibs {m.dylibs}, signature {m.signature}")
        probs = macho_problems(data, MACHO_FOLDERS[folder])
        if probs:
            bad.append(f"{fmu} binaries/{folder}: " + "; ".join(probs))
    assert not bad, "\n".join(bad)


def _first(folders: dict) -> tuple[str, bytes]:
    for _, folder, data in packed():
        if folder in folders:
            return folder, data
    pytest.skip(f"no binary of {sorted(folders)}")


def _patch(data: bytes, old: bytes, new: bytes) -> bytes:
    assert len(old) == len(new) and old in data, old
    return data.replace(old, new, 1)


def test_the_elf_audit_reports_a_planted_defect():
    folder, data = _first({"x86_64-linux": 0})
    # a symbol version newer than the floor: the newest one renamed in .dynstr (same length)
    floor = B.glibc_floor(B.read_elf(data))
    newer = "2." + "9" * len(floor.split(".")[1])
    probs = B.audit_elf(B.read_elf(_patch(data, f"GLIBC_{floor}\0".encode(),
                                          f"GLIBC_{newer}\0".encode())), B.EM_X86_64)
    assert any(f"requires GLIBC_{newer} of" in p and "newer than GLIBC_2.17" in p
               for p in probs), probs
    # a library that is not part of the policy
    probs = B.audit_elf(B.read_elf(_patch(data, b"libm.so.6", b"libz.so.1")), B.EM_X86_64)
    assert any(p.startswith("NEEDED libz.so.1: not one of") for p in probs), probs
    # the wrong machine
    probs = B.audit_elf(B.read_elf(data), B.EM_AARCH64)
    assert any("ELF machine 0x3e, not 0xb7" in p for p in probs), probs


def test_the_macho_audit_reports_a_planted_defect():
    folder, data = _first({"aarch64-darwin": 0})
    exports = {"_" + f for f in FMI_FUNCTIONS}
    m = B.read_macho(data)
    assert B.audit_macho(m, B.CPU_ARM64, "11.0", exports) == []
    # one byte of code changed after signing: the page hash no longer matches
    text = data.index(b"__text") + 0x1000
    bad = bytearray(data)
    bad[text] ^= 0xFF
    probs = B.audit_macho(B.read_macho(bytes(bad)), B.CPU_ARM64, "11.0", exports)
    assert any("page hashes do not match" in p for p in probs), probs
    # another deployment target, another CPU, one export fewer expected
    probs = B.audit_macho(m, B.CPU_X86_64, "10.12", exports - {"_fmi2DoStep"})
    assert any("deployment target (minos) 11.0, not 10.12" in p for p in probs), probs
    assert any("CPU arm64, not x86_64" in p for p in probs), probs
    assert any("extra ['_fmi2DoStep']" in p for p in probs), probs
    # the signature cut off at the end
    probs = B.read_macho(data[:-64]).problems
    assert probs, "a truncated file must not pass"


def test_the_documentation_page_states_what_each_binary_needs():
    """Each FMU's documentation/index.html has a Platforms row per binary, whose description
    (written by the packager from the bytes) names the glibc floor or deployment target that
    this audit reads from the same bytes."""
    import re
    n = 0
    for sub in ("", "fmi3"):
        for mid in MODELS:
            fmu = REPO / "target" / "fmu" / sub / f"{mid}.fmu"
            if not fmu.is_file():
                pytest.skip(f"{fmu} is missing: run bash scripts/build_fmus.sh")
            with zipfile.ZipFile(fmu) as z:
                html = z.read("documentation/index.html").decode()
                bins = {n.split("/")[1]: z.read(n) for n in z.namelist()
                        if n.startswith("binaries/") and n.count("/") == 2}
            rows = dict(re.findall(r"<tr><td><code>binaries/([\w-]+)</code></td><td>([^<]*)</td>",
                                   html))
            assert set(rows) == set(bins), (fmu, sorted(rows), sorted(bins))
            for folder, data in bins.items():
                if folder in ELF_FOLDERS:
                    want = [f"needs glibc {B.glibc_floor(B.read_elf(data))} or newer"]
                elif folder in MACHO_FOLDERS:
                    want = [f"{B.CPU_NAMES[c]} (macOS {B.read_macho(s).minos} or newer)"
                            for c, s in B.macho_slices(data)]
                else:
                    want = ["PE DLL"]
                for w in want:
                    assert w in rows[folder], (fmu, folder, rows[folder], w)
                n += 1
    assert n >= 4
