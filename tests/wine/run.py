#!/usr/bin/env python3
"""Platform tests: the win64 DLL of each FMU under Wine against its linux64 .so.

Both binaries are driven by the same small C master (tests/wine/master.c), compiled natively with
gcc (dlopen of the .so) and with mingw-w64 for Windows (LoadLibrary of the .dll, run by Wine):

  0. the DLLs as shipped: they export exactly the FMI 2.0 functions (the fmi2* names; the
     fmi3* ones of the same binary are checked by tests/platforms/run.py), import only
     Windows system DLLs (no libgcc_s / libwinpthread to ship), carry no time stamp and no
     symbol table, and contain the GUID of the packed modelDescription.xml;
  a. the lifecycle (instantiate/setup/init/step/terminate/free) with a logger, and refusals
     that must be logged, on both platforms;
  b. the nominal closed loop (controller law from the model description's default,
     mit_differential; 200 s at 1 ms; Gauss-Seidel, controller first): the decimated trace of
     every Real output of both FMUs, linux64 vs win64, equal within 1e-12 relative;
  c. FMU states serialized at 100 s by one platform are deserialized by the other (and by
     itself), serialized again to the same bytes, and both continue to the same results;
  d. target/fmu/ClosedLoop.fmu (written afresh with knuckle_cosim.system, the venv's package):
     its win64 container runtime, which loads the nested win64 DLLs, under Wine against its
     linux64 one and against part b's loop (20 s; `master one`).

Value references and GUIDs are read from the modelDescription.xml inside the FMUs. Only the
Python standard library is used. Exit status 0 when every check holds.

  python3 tests/wine/run.py           # skips (exit 0) if the FMUs have no win64 binary or Wine
                                      # is missing; WIN64=1 makes that a failure (CI)

Wine 8 lacks bcryptprimitives.dll (ProcessPrng, imported by Rust's std; Windows 10 and later
have it): a test-only stand-in (tests/wine/bcryptprimitives.c) is built next to master.exe.
It is never packed into an FMU. Work files go to target/wine/ (Wine prefix: target/wine/prefix).
"""

from __future__ import annotations

import os
import re
import shutil
import struct
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
HERE = REPO / "tests" / "wine"
WORK = REPO / "target" / "wine"
FMU_DIR = Path(os.environ.get("FMU_DIR", REPO / "target" / "fmu"))
CTRL, PLANT = "AdaptiveFeedforward", "KnuckleCylinder"
REQUIRE = os.environ.get("WIN64") == "1"

T_END, H, DECIM, T_SAVE = 200.0, 1e-3, 100, 100.0
RTOL = 1e-12

FMI2_CS_FUNCTIONS = {
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal", "fmi2GetInteger",
    "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean",
    "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives", "fmi2GetRealOutputDerivatives",
    "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus", "fmi2GetRealStatus", "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus", "fmi2GetStringStatus",
}
# The Model Exchange functions: every binary of the layer exports them (a co-simulation-only
# model answers fmi2Instantiate(fmi2ModelExchange) with NULL and a message).
FMI2_ME_FUNCTIONS = {
    "fmi2EnterEventMode", "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep", "fmi2SetTime", "fmi2SetContinuousStates",
    "fmi2GetDerivatives", "fmi2GetEventIndicators", "fmi2GetContinuousStates",
    "fmi2GetNominalsOfContinuousStates",
}
FMI2_FUNCTIONS = FMI2_CS_FUNCTIONS | FMI2_ME_FUNCTIONS
# DLLs that every Windows (10 and later) has in System32; the FMU must not need anything else.
SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll", "advapi32.dll",
    "bcrypt.dll", "bcryptprimitives.dll", "user32.dll", "shell32.dll", "ole32.dll",
}

failures: list[str] = []


def check(ok: bool, what: str) -> None:
    print(f"  {'ok  ' if ok else 'FAIL'} {what}", flush=True)
    if not ok:
        failures.append(what)


def skip_or_fail(why: str) -> None:
    if REQUIRE:
        print(f"wine tests: FAILED: {why} (WIN64=1 requires them)", file=sys.stderr)
        sys.exit(1)
    print(f"wine tests: SKIPPED: {why}", file=sys.stderr)
    sys.exit(0)


def run(cmd: list[str], env: dict | None = None, what: str = "") -> subprocess.CompletedProcess:
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        print(p.stdout, p.stderr, sep="\n", file=sys.stderr)
        raise SystemExit(f"wine tests: {what or cmd[0]} failed with exit status {p.returncode}")
    return p


# ---- the FMUs ----------------------------------------------------------------------------

class Fmu:
    def __init__(self, mid: str):
        self.id = mid
        path = FMU_DIR / f"{mid}.fmu"
        if not path.is_file():
            raise SystemExit(f"wine tests: {path} is missing: run bash scripts/build_fmus.sh")
        self.dir = WORK / "fmu" / mid
        shutil.rmtree(self.dir, ignore_errors=True)
        with zipfile.ZipFile(path) as z:
            self.names = z.namelist()
            z.extractall(self.dir)
        self.xml = (self.dir / "modelDescription.xml").read_text()
        root = ET.fromstring(self.xml)
        self.guid = root.get("guid")
        self.vars = {}
        self.real_outputs = []
        for sv in root.iter("ScalarVariable"):
            name, vr = sv.get("name"), int(sv.get("valueReference"))
            typ = next(iter(sv)).tag
            self.vars[name] = (vr, sv.get("causality"), typ, next(iter(sv)).get("start"))
            if sv.get("causality") == "output" and typ == "Real":
                self.real_outputs.append(name)
        self.so = self.dir / "binaries" / "linux64" / f"{mid}.so"
        self.dll = self.dir / "binaries" / "win64" / f"{mid}.dll"

    def vr(self, name: str) -> int:
        return self.vars[name][0]

    def out_vrs(self) -> str:
        return ",".join(str(self.vr(n)) for n in self.real_outputs)


# ---- building the masters and the Wine prefix --------------------------------------------

def tool(*names: str) -> str | None:
    for n in names:
        p = shutil.which(n) or (n if os.path.isabs(n) and os.access(n, os.X_OK) else None)
        if p:
            return p
    return None


def build_masters(gcc: str, mingw: str) -> tuple[Path, Path]:
    (WORK / "linux").mkdir(parents=True, exist_ok=True)
    (WORK / "win").mkdir(parents=True, exist_ok=True)
    flags = ["-O2", "-std=c99", "-Wall", "-Wextra", "-Werror"]
    native = WORK / "linux" / "master"
    run([gcc, *flags, "-o", str(native), str(HERE / "master.c"), "-ldl", "-lm"],
        what="gcc master.c")
    exe = WORK / "win" / "master.exe"
    run([mingw, *flags, "-static", "-o", str(exe), str(HERE / "master.c")],
        what="mingw master.c")
    run([mingw, "-O2", "-Wall", "-Wextra", "-Werror", "-shared", "-static-libgcc", "-o",
         str(WORK / "win" / "bcryptprimitives.dll"), str(HERE / "bcryptprimitives.c"),
         "-lbcrypt"], what="mingw bcryptprimitives.c")
    return native, exe


def wine_env() -> dict:
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.update(WINEPREFIX=str(WORK / "prefix"), WINEDEBUG="-all", WINEARCH="win64",
               # no Mono / Gecko installers (they would want the network)
               WINEDLLOVERRIDES="mscoree=;mshtml=")
    return env


def winpath(p: Path) -> str:
    """The Wine path of a Unix path (drive Z: is the Unix root)."""
    return "Z:" + str(p.resolve())


# ---- traces ------------------------------------------------------------------------------

def read_trace(path: Path) -> list[list[float]]:
    rows = []
    for line in path.read_text().split("\n"):
        if line.strip():
            rows.append([struct.unpack("<d", struct.pack("<Q", int(h, 16)))[0]
                         for h in line.split()])
    return rows


def compare(a: list[list[float]], b: list[list[float]], names: list[str]):
    """(max relative difference, where, values not bitwise equal per variable, total values).

    Relative to max(|a|, |b|) of the value itself; for values that pass through zero (errors,
    velocities) the denominator is at least 1e-6 of the largest magnitude of that variable in
    the trace, so that a difference of 1e-20 next to a zero crossing does not count as large."""
    assert len(a) == len(b), f"{len(a)} vs {len(b)} rows"
    ncol = len(a[0])
    scale = [max(max(abs(r[j]), abs(s[j])) for r, s in zip(a, b)) for j in range(ncol)]
    worst, where, differ, total = 0.0, "", {}, 0
    for r, s in zip(a, b):
        assert len(r) == len(s) == ncol
        for j in range(ncol):
            total += 1
            x, y = r[j], s[j]
            if x == y:
                continue
            differ[names[j]] = differ.get(names[j], 0) + 1
            den = max(abs(x), abs(y), 1e-6 * scale[j])
            rel = abs(x - y) / den if den > 0 else float("inf")
            if not (rel <= worst):
                worst, where = rel, f"{names[j]} at t = {r[0]:.3f} s ({x!r} vs {y!r})"
    return worst, where, differ, total


def differing(differ: dict, total: int) -> str:
    n = sum(differ.values())
    if not n:
        return f"all {total} values bitwise equal"
    per = ", ".join(f"{k} {v}" for k, v in sorted(differ.items()))
    return f"{n} of {total} values not bitwise equal ({per})"


# ---- the checks --------------------------------------------------------------------------

def check_dll(f: Fmu, objdump: str) -> None:
    print(f"{f.id}: the win64 DLL as shipped", flush=True)
    data = f.dll.read_bytes()
    check(f.guid.encode() in data, f"{f.dll.name} contains the GUID {f.guid} of the packed XML")
    check(f.guid.encode() in f.so.read_bytes(), f"{f.so.name} contains the same GUID")
    p = run([objdump, "-p", str(f.dll)], what="objdump -p").stdout
    exports = set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)$", p.split("Ordinal/Name Pointer")[-1]
                             if "Ordinal/Name Pointer" in p else p, re.M))
    exports = {e for e in exports if not e.startswith("+")}
    # The same binary also carries the FMI 3.0 entry points (fmi3*, checked by
    # tests/platforms/run.py): count only the fmi2* names here.
    fmi2 = {e for e in exports if e.startswith("fmi2")}
    check(fmi2 == FMI2_FUNCTIONS,
          f"exports exactly the {len(FMI2_FUNCTIONS)} FMI 2.0 functions (co-simulation and model "
          f"exchange) ({len(fmi2)} fmi2* exported; extra {sorted(fmi2 - FMI2_FUNCTIONS)}, "
          f"missing {sorted(FMI2_FUNCTIONS - fmi2)})")
    other = sorted(e for e in exports - fmi2 if not e.startswith("fmi3"))
    check(not other, "exports nothing but fmi2*/fmi3* functions"
          + (f" (also {other[:10]})" if other else ""))
    imports = [m.lower() for m in re.findall(r"DLL Name: (\S+)", p)]
    foreign = [d for d in imports if d not in SYSTEM_DLLS and not d.startswith("api-ms-win-")]
    check(not foreign, f"imports only Windows system DLLs: {', '.join(imports)}"
          + (f" (NOT system: {foreign})" if foreign else ""))
    stamp = re.search(r"^Time/Date\s+(.*)$", p, re.M)
    check(stamp is not None and "1970" in stamp.group(1),
          f"PE time stamp is 0 ({stamp.group(1).strip() if stamp else '?'})")
    home = Path(os.environ.get("CARGO_HOME", Path.home() / ".cargo"))
    leaks = [str(d) for d in (REPO, home, Path("/usr/lib/rustlib/src")) if str(d).encode() in data]
    check(not leaks, "records none of the clone, cargo home and std source paths"
          + (f" (found {leaks})" if leaks else ""))
    syms = run([objdump, "-t", str(f.dll)], what="objdump -t").stdout
    check("no symbols" in syms, "no COFF symbol table")
    check(f"binaries/linux64/{f.id}.so" in f.names and f"binaries/win64/{f.id}.dll" in f.names,
          "the FMU holds binaries/linux64 and binaries/win64")
    print(f"  DLL {len(data)} bytes, .so {f.so.stat().st_size} bytes")


def lifecycle(f: Fmu, native: Path, exe: Path, wine: str, env: dict) -> None:
    out = f.out_vrs()
    for plat, cmd in (
        ("linux64", [str(native), "lifecycle", "--lib", str(f.so), "--guid", f.guid,
                     "--uri", (f.dir / "resources").as_uri(), "--out", out]),
        ("win64", [wine, str(exe), "lifecycle", "--lib", winpath(f.dll), "--guid", f.guid,
                   "--uri", "file:///" + winpath(f.dir / "resources"),
                   "--out", out]),
    ):
        t0 = time.time()
        p = subprocess.run(cmd, env=env if plat == "win64" else None, capture_output=True,
                           text=True)
        lines = [ln for ln in p.stdout.splitlines() if ln.startswith(("ok", "FAIL"))]
        check(p.returncode == 0 and lines and not any(ln.startswith("FAIL") for ln in lines),
              f"{f.id} {plat}: lifecycle, {len(lines)} checks of the master "
              f"({time.time() - t0:.1f} s)")
        if p.returncode != 0:
            print(p.stdout, p.stderr, sep="\n")


class Loop:
    """Runs the closed loop through one of the two masters."""

    def __init__(self, ctrl: Fmu, plant: Fmu, native: Path, exe: Path, wine: str, env: dict):
        self.ctrl, self.plant, self.native, self.exe, self.wine, self.env = (
            ctrl, plant, native, exe, wine, env)
        self.names = (["t"] + [f"{CTRL}.{n}" for n in ctrl.real_outputs]
                      + [f"{PLANT}.{n}" for n in plant.real_outputs])
        self.seconds: dict[str, float] = {}

    def __call__(self, plat: str, tag: str, *extra: str) -> list[list[float]]:
        """Run on `plat`; `extra` are further options, "@/unix/path" for a path argument."""
        win = plat == "win64"
        path = winpath if win else str
        trace = WORK / "runs" / f"{tag}.trace"
        trace.parent.mkdir(parents=True, exist_ok=True)
        args = ["loop"]
        for side, f in (("ctrl", self.ctrl), ("plant", self.plant)):
            link_in, link_out = ("x", "u") if side == "ctrl" else ("u", "x")
            uri = ("file:///" + winpath(f.dir / "resources")) if win else (
                f.dir / "resources").as_uri()
            args += [f"--{side}-lib", path(f.dll if win else f.so), f"--{side}-guid", f.guid,
                     f"--{side}-uri", uri, f"--{side}-in", str(f.vr(link_in)),
                     f"--{side}-link", str(f.vr(link_out)), f"--{side}-out", f.out_vrs()]
        args += ["--t-end", repr(T_END), "--h", repr(H), "--decim", str(DECIM),
                 "--trace", path(trace)]
        for e in extra:
            args.append(path(Path(e[1:])) if e.startswith("@") else e)
        cmd = [self.wine, str(self.exe)] + args if win else [str(self.native)] + args
        t0 = time.time()
        run(cmd, env=self.env if win else None, what=f"master loop ({tag})")
        self.seconds[tag] = time.time() - t0
        return read_trace(trace)


T_LOOP = 20.0


def closed_loop(native: Path, exe: Path, wine: str, env: dict, lin: list[list[float]],
                b_names: list[str]) -> None:
    """ClosedLoop.fmu, written afresh by knuckle_cosim.system.write_container_fmu (the venv's
    package; skipped without it), stepped alone by `master one` on both platforms every 1 ms:
    its win64 runtime loads the nested win64 DLLs under Wine, and the traces agree within RTOL,
    with each other and with part b's loop of the two FMUs (the same Gauss-Seidel loop)."""
    try:
        from knuckle_cosim import system
    except ImportError:
        skip_or_fail("knuckle_cosim is not importable (run with the venv's python: bash scripts/venv.sh)")
        return
    d = WORK / "fmu" / "ClosedLoop"
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    path = system.write_container_fmu(d / "ClosedLoop.fmu", FMU_DIR / f"{CTRL}.fmu", FMU_DIR / f"{PLANT}.fmu")
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        z.extractall(d)
    if "binaries/win64/ClosedLoop.dll" not in names:
        skip_or_fail("ClosedLoop.fmu has no binaries/win64 (scripts/build_container.sh: mingw-w64 missing)")
        return
    root = ET.fromstring((d / "modelDescription.xml").read_text())
    vrs = {sv.get("name"): sv.get("valueReference") for sv in root.iter("ScalarVariable")}
    outs = ["plant.x", "controller.u", "controller.e", "controller.z_ff_pos"]
    traces = {}
    for plat in ("linux64", "win64"):
        win = plat == "win64"
        path = winpath if win else str
        lib = d / "binaries" / plat / ("ClosedLoop.dll" if win else "ClosedLoop.so")
        uri = ("file:///" + winpath(d / "resources")) if win else (d / "resources").as_uri()
        trace = WORK / "runs" / f"closedloop-{plat}.trace"
        args = ["one", "--one-lib", path(lib), "--one-guid", root.get("guid"), "--one-uri", uri,
                "--one-in", "0", "--one-link", "0", "--one-out", ",".join(vrs[n] for n in outs),
                "--t-end", repr(T_LOOP), "--h", repr(H), "--decim", str(DECIM), "--trace", path(trace)]
        cmd = [wine, str(exe)] + args if win else [str(native)] + args
        # The runtime loads the nested DLLs with LOAD_WITH_ALTERED_SEARCH_PATH, which searches
        # the DLL's own folder, the system folders and PATH but not the folder of master.exe,
        # where the test-only bcryptprimitives.dll stand-in is: WINEPATH puts it on the PATH.
        # (Windows 10 and later have bcryptprimitives.dll in System32.)
        win_env = dict(env, WINEPATH=winpath(WORK / "win"))
        run(cmd, env=win_env if win else None, what=f"master one ClosedLoop ({plat})")
        traces[plat] = read_trace(trace)
    names = ["t"] + outs
    n = round(T_LOOP / H) // DECIM + 1
    check(len(traces["linux64"]) == len(traces["win64"]) == n, f"both ClosedLoop traces have {n} rows")
    worst, where, differ, total = compare(traces["linux64"], traces["win64"], names)
    check(worst <= RTOL, f"ClosedLoop.dll under Wine vs ClosedLoop.so: max relative difference {worst:.3g}"
          + (f", at {where}" if where else "") + f"; {differing(differ, total)}")
    # the same loop as part b (two FMUs, our C master): plant.x and controller.u every 0.1 s
    cols = {"plant.x": f"{PLANT}.x", "controller.u": f"{CTRL}.u"}
    rows_b = [[r[0]] + [r[b_names.index(cols[c])] for c in cols] for r in lin[:n]]
    rows_w = [[r[0]] + [r[names.index(c)] for c in cols] for r in traces["win64"]]
    worst, where, differ, total = compare(rows_b, rows_w, ["t"] + list(cols))
    check(worst <= RTOL, f"ClosedLoop.dll under Wine vs part b's loop of the two FMUs: max relative "
          f"difference {worst:.3g}" + (f", at {where}" if where else ""))


def main() -> int:
    t_start = time.time()
    for mid in (CTRL, PLANT):
        p = FMU_DIR / f"{mid}.fmu"
        if not p.is_file():
            raise SystemExit(f"wine tests: {p} is missing: run bash scripts/build_fmus.sh")
        with zipfile.ZipFile(p) as z:
            if f"binaries/win64/{mid}.dll" not in z.namelist():
                skip_or_fail(f"{p.name} has no binaries/win64 (the cross tools were missing at "
                             "build time: bash scripts/install_cross.sh, then build_fmus.sh)")
    wine = tool("wine", "wine64", "/usr/lib/wine/wine64")
    mingw = tool("x86_64-w64-mingw32-gcc")
    objdump = tool("x86_64-w64-mingw32-objdump")
    gcc = tool("gcc", "cc")
    missing = [n for n, t in (("wine (apt-get install wine64 wine)", wine),
                              ("x86_64-w64-mingw32-gcc", mingw),
                              ("x86_64-w64-mingw32-objdump", objdump), ("gcc", gcc)) if not t]
    if missing:
        skip_or_fail(f"missing {', '.join(missing)} (bash scripts/install_cross.sh --wine)")

    WORK.mkdir(parents=True, exist_ok=True)
    ctrl, plant = Fmu(CTRL), Fmu(PLANT)
    for f in (ctrl, plant):
        check_dll(f, objdump)
    native, exe = build_masters(gcc, mingw)
    env = wine_env()
    t0 = time.time()
    fresh = not (WORK / "prefix" / "system.reg").is_file()
    if fresh:
        run([wine, "wineboot", "--init"], env=env, what="wineboot --init")
    t_prefix = time.time() - t0
    print(f"Wine prefix {'created' if fresh else 'reused'} in {t_prefix:.1f} s "
          f"({WORK / 'prefix'})", flush=True)

    print("a. lifecycle with a logger", flush=True)
    for f in (ctrl, plant):
        lifecycle(f, native, exe, wine, env)

    print(f"b. nominal closed loop, {T_END:g} s at {H * 1e3:g} ms, Gauss-Seidel, controller "
          "first", flush=True)
    law = ctrl.vars.get("law")
    check(law is not None and law[3] == "4",
          "the controller's default law is 4 = mit_differential (the loop runs the default)")
    loop = Loop(ctrl, plant, native, exe, wine, env)
    lin = loop("linux64", "linux")
    win = loop("win64", "win")
    n_steps = round(T_END / H)
    check(len(lin) == len(win) == n_steps // DECIM + 1,
          f"both traces have {n_steps // DECIM + 1} rows (every {DECIM} steps)")
    worst, where, differ, total = compare(lin, win, loop.names)
    check(worst <= RTOL, f"linux64 vs win64 trace: max relative difference {worst:.3g} <= {RTOL:g}"
          + (f", at {where}" if where else "")
          + f"; {differing(differ, total)}")
    worst_f, where_f, _, _ = compare(lin[-1:], win[-1:], loop.names)
    check(worst_f <= RTOL, f"final values (t = {T_END:g} s): max relative difference "
          f"{worst_f:.3g}" + (f", at {where_f}" if where_f else ""))
    x_col = loop.names.index(f"{PLANT}.x")
    z_col = loop.names.index(f"{CTRL}.z_ff_pos")
    xs = [r[x_col] for r in lin]
    check(max(xs) - min(xs) > 0.2 and lin[-1][z_col] != lin[0][z_col],
          f"the loop did run: x between {min(xs):.4f} and {max(xs):.4f} m, z_ff_pos adapted "
          f"from {lin[0][z_col]:.4f} to {lin[-1][z_col]:.4f} s/m")

    print(f"c. FMU states serialized at t = {T_SAVE:g} s, restored across platforms", flush=True)
    k = round(T_SAVE / H) // DECIM
    st = WORK / "states"
    st.mkdir(exist_ok=True)
    save = ["--save-at", repr(T_SAVE), "--save"]
    lin_s = loop("linux64", "linux-save", *save, f"@{st / 'linux'}")
    win_s = loop("win64", "win-save", *save, f"@{st / 'win'}")
    check(lin_s == lin and win_s == win,
          "getting and serializing the states did not change either run (bitwise)")
    for side in ("ctrl", "plant"):
        lb, wb = (st / f"linux.{side}").read_bytes(), (st / f"win.{side}").read_bytes()
        print(f"  {side} state: {len(lb)} bytes; linux64 and win64 states at {T_SAVE:g} s "
              f"{'bitwise equal' if lb == wb else 'differ (the runs differ in the last bits)'}")
    resume = ["--t-start", repr(T_SAVE), "--resume"]
    runs = {}
    for plat, src in (("linux64", "linux"), ("linux64", "win"), ("win64", "win"),
                      ("win64", "linux")):
        tag = f"{plat}-from-{src}"
        runs[tag] = loop(plat, tag, *resume, f"@{st / src}", "--reserialize",
                         f"@{st / (tag + '.re')}")
        for side in ("ctrl", "plant"):
            same = (st / f"{tag}.re.{side}").read_bytes() == (st / f"{src}.{side}").read_bytes()
            check(same, f"{plat} restores the {src} {side} state and serializes it again to the "
                  "same bytes")
    check(runs["linux64-from-linux"] == lin[k:],
          "linux64 from its own state continues bitwise as the uninterrupted linux64 run")
    check(runs["win64-from-win"] == win[k:],
          "win64 from its own state continues bitwise as the uninterrupted win64 run")
    for a, b in (("win64-from-linux", "linux64-from-linux"), ("linux64-from-win", "win64-from-win")):
        worst, where, differ, total = compare(runs[a], runs[b], loop.names)
        check(worst <= RTOL, f"{a} vs {b}: max relative difference {worst:.3g}"
              + (f" at {where}" if where else "") + f"; {differing(differ, total)}")
    w1, _, _, _ = compare(runs["win64-from-linux"][:1], lin[k:k + 1], loop.names)
    check(w1 <= RTOL, f"outputs right after the restore on win64 match the linux64 run at "
          f"{T_SAVE:g} s (max relative difference {w1:.3g})")

    print("d. the loop FMU target/fmu/ClosedLoop.fmu (the toolbox's container runtime, "
          f"{T_LOOP:g} s): win64 vs linux64", flush=True)
    closed_loop(native, exe, wine, env, lin, loop.names)

    native_s = loop.seconds["linux"]
    wine_s = loop.seconds["win"]
    print(f"timing: closed loop {native_s:.2f} s native, {wine_s:.2f} s under Wine; "
          f"prefix {t_prefix:.1f} s; all {time.time() - t_start:.1f} s", flush=True)
    wineserver = tool("wineserver", "/usr/lib/wine/wineserver64", "/usr/lib/wine/wineserver")
    if wineserver:
        subprocess.run([wineserver, "-k"], env=env, capture_output=True)
    if failures:
        print(f"wine tests: FAILED, {len(failures)} check(s):", file=sys.stderr)
        for f in failures:
            print(f"  {f}", file=sys.stderr)
        return 1
    print("wine tests: passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
