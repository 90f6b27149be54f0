#!/usr/bin/env python3
"""The packaged Linux binaries loaded and run on an older glibc, for real: Debian 11 (bullseye,
glibc 2.31), the oldest glibc of the systems named in issue 21 that debootstrap can make here.

  * The roots: minimal bullseye trees made with `debootstrap --variant=minbase --foreign` from
    the machine's configured Debian archive (/etc/apt/sources.list*, or DEBIAN_MIRROR): amd64
    and arm64, cached in target/oldglibc/ (made once, 1-3 min each; `--foreign` unpacks the
    packages and runs none of their scripts, which is all that loading a library needs).
  * ClosedLoop.fmu: its container runtime (scripts/build_container.sh, glibc 2.17 floor) in the
    amd64 root, by tests/wine/master.c's mode one, bitwise against the host (``closed_loop``).
  * The masters: tests/wine/master.c (FMI 2.0) and tests/platforms/master3.c (FMI 3.0),
    compiled by zig cc (.venv-cross, scripts/requirements-cross.txt) for glibc 2.17, x86_64 and
    aarch64; they and the unpacked FMUs are copied into the roots.
  * The runs: inside each root with chroot (aarch64: qemu-aarch64-static copied into the arm64
    root), for each edition (linux64 of the FMI 2.0 FMUs; x86_64-linux and aarch64-linux of the
    FMI 3.0 FMUs): the master's lifecycle checks, and the nominal closed loop (200 s at 1 ms),
    whose trace (the bits of every Real/Float64 output of both FMUs every 0.1 s, and the final
    values) must be bitwise equal to the trace of the same binaries run natively on the host.

  python3 tests/platforms/oldglibc.py   # skipped with a message when a tool is missing (root,
                                        # debootstrap, zig, qemu-aarch64-static, the mirror);
                                        # OLDGLIBC=1 makes a skip a failure (CI)

Standard library only (ClosedLoop.fmu is written with the venv's knuckle_cosim); the model
descriptions, masters and trace handling are tests/platforms/run.py's.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
CACHE = REPO / "target" / "oldglibc"
SUITE, GLIBC = "bullseye", "2.31"
REQUIRED = os.environ.get("OLDGLIBC") == "1"

_spec = importlib.util.spec_from_file_location("platforms_run", REPO / "tests/platforms/run.py")
prun = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(prun)
check = prun.check

ARCHES = {"x86_64-linux": ("amd64", "x86_64"), "aarch64-linux": ("arm64", "aarch64")}


def skip(why: str) -> int:
    print(f"oldglibc: *** SKIPPED: {why}", flush=True)
    if REQUIRED:
        print("oldglibc: FAIL (required by OLDGLIBC=1)", file=sys.stderr)
        return 1
    return 0


def mirror() -> str | None:
    """The machine's Debian archive: the first URI of a deb source whose path ends in /debian."""
    if os.environ.get("DEBIAN_MIRROR"):
        return os.environ["DEBIAN_MIRROR"].rstrip("/")
    files = [Path("/etc/apt/sources.list"), *sorted(Path("/etc/apt/sources.list.d").glob("*"))]
    for f in files:
        if not f.is_file():
            continue
        text = f.read_text(errors="replace")
        uris = re.findall(r"^URIs:\s*(\S+)", text, re.M) + re.findall(
            r"^deb\s+(?:\[[^\]]*\]\s+)?(\S+)", text, re.M)
        for u in uris:
            if u.rstrip("/").endswith("/debian"):
                return u.rstrip("/")
    return None


def zig_cc() -> list[str] | None:
    venv = Path(os.environ.get("KNUCKLE_CROSS_VENV", REPO / ".venv-cross"))
    py = venv / "bin" / "python"
    if py.is_file() and subprocess.run([py, "-m", "ziglang", "version"],
                                       capture_output=True).returncode == 0:
        return [str(py), "-m", "ziglang", "cc"]
    return None


def make_root(deb_arch: str, url: str) -> Path:
    """target/oldglibc/<suite>-<arch>: made once by debootstrap, reused after."""
    root = CACHE / f"{SUITE}-{deb_arch}"
    if (root / "etc" / "debian_version").is_file() and (root / ".complete").is_file():
        return root
    tmp = root.with_name(root.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.rmtree(root, ignore_errors=True)
    tmp.parent.mkdir(parents=True, exist_ok=True)
    t0 = time.time()
    p = subprocess.run(["debootstrap", "--variant=minbase", "--foreign", f"--arch={deb_arch}",
                        SUITE, str(tmp), url], capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout[-3000:], p.stderr[-3000:], sep="\n", file=sys.stderr)
        raise SystemExit(f"oldglibc: debootstrap {SUITE} {deb_arch} failed ({p.returncode})")
    (tmp / ".complete").write_text(f"debootstrap --variant=minbase --foreign {SUITE} {url}\n")
    tmp.rename(root)
    print(f"  {root.relative_to(REPO)}: debootstrap {SUITE} ({deb_arch}) in "
          f"{time.time() - t0:.0f} s", flush=True)
    return root


def root_glibc(root: Path, triple: str) -> str:
    """The glibc version of the root, from its libc.so.6 file name's package (dpkg status is not
    written by --foreign): read from the library's own version string."""
    lib = root / "lib" / f"{triple}-linux-gnu" / "libc.so.6"
    if not lib.exists():
        lib = root / "usr" / "lib" / f"{triple}-linux-gnu" / "libc.so.6"
    m = re.search(rb"GNU C Library \(Debian GLIBC ([0-9.]+)-", lib.resolve().read_bytes())
    return m.group(1).decode() if m else "?"


class Chroot(prun.Platform):
    """A platform of run.py whose master runs with chroot inside an older Debian root. The work
    directory (unpacked FMUs, masters, traces) is bind-mounted at its own path inside the root,
    in a mount namespace of the command alone (unshare -m): nothing stays mounted afterwards."""

    def __init__(self, arch: str, root: Path, cc: list[str], qemu: str | None):
        super().__init__(f"{arch} (glibc {GLIBC}, chroot)")
        self.arch, self.root, self.zig = arch, root, cc
        self.triple = ARCHES[arch][1]
        self.tag = f"{arch}-chroot"
        work = str(prun.WORK.resolve())
        (root / work.lstrip("/")).mkdir(parents=True, exist_ok=True)
        inner = ["chroot", str(root)]
        if qemu:
            shutil.copy2(qemu, root / "usr" / "bin" / "qemu-aarch64-static")
            inner.append("/usr/bin/qemu-aarch64-static")
        self.prefix = ["unshare", "-m", "sh", "-c",
                       'mount --bind "$1" "$2$1" && shift 2 && exec "$@"', "sh", work, str(root),
                       *inner]
        self.env = {"PATH": "/usr/sbin:/usr/bin:/sbin:/bin", "LC_ALL": "C"}

    def build(self, src: Path, edition: str) -> Path:
        exe = prun.WORK / f"{self.triple}-master{edition}"
        prun.run([*self.zig, "-target", f"{self.triple}-linux-gnu.2.17", "-O2", "-std=c99",
                  "-Wall", "-Wextra", "-Werror", "-o", str(exe), str(src), "-ldl", "-lm"],
                 what=f"zig cc {src.name} ({self.triple}, glibc 2.17)")
        return exe


def closed_loop(root: Path, cc: list[str]) -> None:
    """target/fmu/ClosedLoop.fmu (written afresh by knuckle_cosim.system, the venv's package),
    whose container runtime is built for glibc 2.17, stepped alone by tests/wine/master.c (mode
    one) in the Debian 11 root and on the host: 20 s, a trace line every 0.1 s, bitwise equal."""
    import xml.etree.ElementTree as ET
    import zipfile

    try:
        from knuckle_cosim import system
    except ImportError:
        print("oldglibc: *** ClosedLoop.fmu skipped: knuckle_cosim is not importable (the venv's python)")
        check(not REQUIRED, "ClosedLoop.fmu in the Debian 11 root")
        return
    d = prun.WORK / "ClosedLoop"
    d.mkdir(parents=True, exist_ok=True)
    fmu = system.write_container_fmu(d / "ClosedLoop.fmu", REPO / "target/fmu/AdaptiveFeedforward.fmu",
                                     REPO / "target/fmu/KnuckleCylinder.fmu")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(d)
    md = ET.fromstring((d / "modelDescription.xml").read_text())
    vrs = {sv.get("name"): sv.get("valueReference") for sv in md.iter("ScalarVariable")}
    outs = ",".join(vrs[n] for n in ("plant.x", "controller.u", "controller.e", "controller.z_ff_pos"))
    chroot = Chroot("x86_64-linux", root, cc, None)
    exe = chroot.build(prun.WINE_DIR / "master.c", "2")
    host_exe = prun.WORK / "host-master2-one"
    prun.run([prun.tool("gcc", "cc"), "-O2", "-std=c99", "-o", str(host_exe), str(prun.WINE_DIR / "master.c"),
              "-ldl", "-lm"], what="cc master.c (host)")
    traces = {}
    for tag, cmd, env in (("chroot", [*chroot.prefix, str(exe)], chroot.env), ("host", [str(host_exe)], None)):
        trace = d / f"{tag}.trace"
        prun.run([*cmd, "one", "--one-lib", str(d / "binaries/linux64/ClosedLoop.so"), "--one-guid", md.get("guid"),
                  "--one-uri", (d / "resources").as_uri(), "--one-in", "0", "--one-link", "0", "--one-out", outs,
                  "--t-end", "20", "--h", "0.001", "--decim", "100", "--trace", str(trace)],
                 env=env, what=f"master one ClosedLoop ({tag})")
        traces[tag] = trace.read_bytes()
    rows = traces["host"].count(b"\n")
    check(rows == 201 and traces["chroot"] == traces["host"],
          f"ClosedLoop.fmu (container runtime, glibc 2.17 floor) in the Debian 11 root (glibc {GLIBC}) vs "
          f"the host: 20 s traces bitwise equal ({rows} rows)")


def main() -> int:
    t_start = time.time()
    if os.geteuid() != 0:
        return skip("chroot and debootstrap need root")
    missing = [n for n in ("debootstrap", "chroot") if not shutil.which(n)]
    if missing:
        return skip(f"missing {', '.join(missing)} (bash scripts/install_cross.sh --oldglibc)")
    cc = zig_cc()
    if cc is None:
        return skip("no zig in .venv-cross (bash scripts/install_cross.sh)")
    qemu = prun.tool("qemu-aarch64-static")
    url = mirror()
    if url is None:
        return skip("no Debian archive in /etc/apt/sources.list* (set DEBIAN_MIRROR)")
    try:
        urllib.request.urlopen(f"{url}/dists/{SUITE}/Release", timeout=30).close()
    except OSError as e:
        return skip(f"{url}/dists/{SUITE}/Release not reachable: {e}")
    print(f"oldglibc: Debian 11 ({SUITE}) roots from {url}", flush=True)

    arches = ["x86_64-linux"] + (["aarch64-linux"] if qemu else [])
    if not qemu:
        print("oldglibc: *** aarch64-linux skipped: no qemu-aarch64-static "
              "(bash scripts/install_cross.sh --qemu)", flush=True)
    roots = {a: make_root(ARCHES[a][0], url) for a in arches}
    for a, r in roots.items():
        print(f"  {r.relative_to(REPO)}: glibc {root_glibc(r, ARCHES[a][1])}", flush=True)

    # run.py's work directory (FMUs unpacked, masters, traces) for this test
    prun.WORK = CACHE / "work"
    shutil.rmtree(prun.WORK, ignore_errors=True)
    prun.WORK.mkdir(parents=True)
    bins = prun.binaries_under_test()
    for ed, edition in (("2", "FMI 2.0"), ("3", "FMI 3.0")):
        models = bins[ed]
        plats: list[prun.Platform] = [prun.Platform("x86_64-linux")]
        for a in arches:
            if any(models[mid][1].get(a) is None for mid in models):
                check(not REQUIRED, f"{edition}: no {a} binary in the FMUs")
                continue
            plats.append(Chroot(a, roots[a], cc, qemu if a == "aarch64-linux" else None))
        e = prun.Edition(ed, models, plats)
        for p in plats[1:]:
            folders = sorted({models[m][1][p.arch].parent.name for m in models})
            print(f"{edition} {p.name}: master built by zig cc for glibc 2.17, binaries/"
                  f"{', '.join(folders)}", flush=True)
            for m in (e.ctrl, e.plant):
                e.lifecycle(p, m)
        host = e.loop(plats[0], "host")
        host_bytes = (prun.WORK / f"runs{ed}" / "host.trace").read_bytes()
        x = e.names.index(f"{prun.PLANT}.x")
        for p in plats[1:]:
            rows = e.loop(p, p.tag)
            raw = (prun.WORK / f"runs{ed}" / f"{p.tag}.trace").read_bytes()
            check(raw == host_bytes and rows == host,
                  f"{edition} closed loop {prun.T_END:g} s, {p.name} vs the host run: traces "
                  f"bitwise equal ({len(rows)} rows x {len(e.names)} values; final x = "
                  f"{rows[-1][x]!r} m, host {host[-1][x]!r} m; {e.seconds[p.tag]:.1f} s)")
    closed_loop(roots["x86_64-linux"], cc)
    return prun.summary("oldglibc", t_start)


if __name__ == "__main__":
    sys.exit(main())
