"""Benchmark of a study point: the engine against our Python master and a plain C master, and the
sweep on Dask with one and two workers (``python -m knuckle_cosim engine-bench``).

1. Per point, side by side in one process: the nominal closed loop (the FMUs' defaults, 1 ms,
   Gauss-Seidel) for ``--t-end`` seconds, best of ``--repeat`` runs each, wall time of the whole
   point (instantiation to the last sample, the one-time container build left out):
   * ``engine``: knuckle_cosim.engine, window mode (what a study point runs);
   * ``engine datalog``: the same with every 1 ms sample from the container's datalog;
   * ``python master``: knuckle_cosim.cosim.run_closed_loop;
   * ``C master``: tests/wine/master.c (the platform tests' FMI 2.0 master) compiled with cc -O2,
     the same binaries through dlopen, one trace line per simulated second.
   Printed as seconds, times real time and ratios against the Python master.
2. Dask: a grid of ``--grid-points`` points (gamma_mit x kp, ``--grid-t-end`` s each) through the
   engine on a LocalCluster of 1 and then 2 single-threaded workers, each worker warmed up first
   (container extracted); points per minute from the first submitted point to the last result.
The machine's load average is printed before and after: on a shared machine the ratios of one run
are the figures to compare.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import time
import zipfile
from pathlib import Path

from . import CTRL_FMU, PLANT_FMU, REPO
from .errors import UserError

MASTER_C = REPO / "tests" / "wine" / "master.c"


def _load():
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


class CMaster:
    """tests/wine/master.c built with cc, run on the two FMUs' linux64 binaries."""

    def __init__(self, ctrl_fmu, plant_fmu, work):
        from fmpy.model_description import read_model_description

        cc = shutil.which("cc") or shutil.which("gcc")
        if not cc:
            raise UserError("engine-bench: no C compiler (cc) for tests/wine/master.c")
        self.work = Path(work)
        self.exe = self.work / "master"
        subprocess.run([cc, "-O2", "-std=c99", "-o", str(self.exe), str(MASTER_C), "-ldl", "-lm"], check=True)
        self.side = {}
        for side, f, link_in, link_out in (("ctrl", ctrl_fmu, "x", "u"), ("plant", plant_fmu, "u", "x")):
            d = self.work / side
            with zipfile.ZipFile(f) as z:
                z.extractall(d)
            md = read_model_description(str(f))
            vr = {v.name: v.valueReference for v in md.modelVariables}
            mid = md.coSimulation.modelIdentifier
            self.side[side] = ["--" + side + "-lib", str(d / "binaries" / "linux64" / f"{mid}.so"),
                               f"--{side}-guid", md.guid, f"--{side}-uri", (d / "resources").as_uri(),
                               f"--{side}-in", str(vr[link_in]), f"--{side}-link", str(vr[link_out]),
                               f"--{side}-out", str(vr[link_out])]

    def run(self, t_end, h=1e-3):
        cmd = [str(self.exe), "loop", *self.side["ctrl"], *self.side["plant"], "--t-end", repr(t_end),
               "--h", repr(h), "--decim", str(int(round(1.0 / h))), "--trace", str(self.work / "trace.txt")]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        return time.perf_counter() - t0


def _best(fn, repeat):
    return min(fn() for _ in range(repeat))


def per_point(t_end, repeat, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU):
    """{name: best wall time [s]} of one nominal point by each way."""
    from .cosim import run_closed_loop
    from .engine import engine_for

    eng = engine_for(ctrl_fmu, plant_fmu)  # built (and cached) before the timing

    def timed(f):
        def g():
            t0 = time.perf_counter()
            f()
            return time.perf_counter() - t0
        return g

    work = Path(tempfile.mkdtemp(prefix="engine_bench_"))
    try:
        cm = CMaster(ctrl_fmu, plant_fmu, work)
        out = {}
        # interleaved, so that a change of the machine's load hits every way alike
        for _ in range(repeat):
            for name, f in (("engine", timed(lambda: eng.run({}, {}, t_end))),
                            ("engine datalog", timed(lambda: eng.run({}, {}, t_end, mode="datalog"))),
                            ("python master", timed(lambda: run_closed_loop({}, {}, t_end=t_end, h=1e-3))),
                            ("C master", lambda: cm.run(t_end))):
                out[name] = min(out.get(name, float("inf")), f())
        return out
    finally:
        shutil.rmtree(work, ignore_errors=True)


def _warm(ctrl_bytes, plant_bytes):
    """On a worker: the engine of these FMUs built/extracted before the timed points."""
    from .engine import engine_for
    from .sweep import _local_fmus

    f = _local_fmus({"ctrl": ("AdaptiveFeedforward.fmu", ctrl_bytes), "plant": ("KnuckleCylinder.fmu", plant_bytes)})
    engine_for(f["ctrl"], f["plant"])
    return os.getpid()


def dask_scaling(n_points, t_end, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU):
    """{workers: (points, wall [s], points per minute)} for 1 and 2 workers, through the engine."""
    from . import sweep

    gammas = ["300", "1000", "3000", "10000"]
    kps = [str(k) for k in (3.5, 7, 10, 14, 5, 9, 12, 4)]
    params = [("gamma_mit", "ctrl", "gamma_mit", gammas[:min(4, n_points)]),
              ("kp", "ctrl", "kp", kps[:max(1, -(-n_points // 4))])]
    points = sweep.grid(params, "nominal", t_end, 1e-3)[:n_points]
    cols = ["scenario", "t_end_s", "h_s", "gamma_mit", "kp"]
    out = {}
    cb, pb = Path(ctrl_fmu).read_bytes(), Path(plant_fmu).read_bytes()
    for workers in (1, 2):
        with tempfile.TemporaryDirectory(prefix="engine_bench_dask_") as d, \
                sweep.dask_client(workers=workers) as client:
            client.wait_for_workers(workers, timeout=60)
            client.run(_warm, cb, pb)
            rows, _, wall = sweep.run_points(points, cols, Path(d) / "sweep.csv", client, progress=False,
                                             ctrl_fmu=ctrl_fmu, plant_fmu=plant_fmu, engine="container")
            bad = [r for r in rows if r["status"] != "ok"]
            if bad:
                raise UserError(f"engine-bench: a point failed: {bad[0]['error']}")
            out[workers] = (len(rows), wall, 60.0 * len(rows) / wall)
    return out


def add_arguments(ap):
    ap.add_argument("--t-end", type=float, default=1000.0, help="simulated seconds per point (default 1000)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of each way, the best counts (default 3)")
    ap.add_argument("--grid-points", type=int, default=8, help="points of the Dask grid (default 8)")
    ap.add_argument("--grid-t-end", type=float, default=1000.0, help="simulated seconds per grid point (default 1000)")
    ap.add_argument("--no-dask", action="store_true", help="per point only")


def run(a):
    print(f"engine-bench: {_load()} (before)", flush=True)
    pp = per_point(a.t_end, a.repeat)
    base = pp["python master"]
    print(f"per point: nominal loop, {a.t_end:g} s at 1 ms, best of {a.repeat}")
    print(f"  {'way':<16} {'wall [s]':>9} {'x real time':>12} {'speed vs python master':>23}")
    for name, w in pp.items():
        print(f"  {name:<16} {w:>9.3f} {a.t_end / w:>12.0f} {base / w:>22.2f}x")
    print(f"  engine vs C master: {pp['C master'] / pp['engine']:.2f}x the C master's speed", flush=True)
    if not a.no_dask:
        ds = dask_scaling(a.grid_points, a.grid_t_end)
        print(f"Dask: {a.grid_points} points of {a.grid_t_end:g} s through the engine, LocalCluster")
        for w, (n, wall, rate) in ds.items():
            print(f"  {w} worker{'s' if w > 1 else ''}: {n} points in {wall:.1f} s, {rate:.1f} points/min")
        print(f"  2 workers / 1 worker: {ds[2][2] / ds[1][2]:.2f}x")
    print(f"engine-bench: {_load()} (after)")
    return 0
