"""Parameter studies on Dask: the full grid of closed loops, one Dask task per point.

  python -m knuckle_cosim sweep --param gamma_mit=10,100,1000 --param kp=3,7 --t-end 200 --out results/sweep
  python -m knuckle_cosim sweep ... --workers 2                 # LocalCluster with 2 worker processes
  python -m knuckle_cosim sweep ... --scheduler tcp://HOST:PORT  # a running dask scheduler

``--param NAME=v1,v2,...``: a parameter of either FMU (the name is looked up in both model
descriptions; ``ctrl.NAME`` or ``plant.NAME`` where both have it), its values as on the ``run``
command line (units, enumeration items). The grid is the Cartesian product of all ``--param``
lists, on top of the scenario (``--scenario nominal|lab``, from ``scenarios.SCENARIOS``).

Where the work runs: a ``dask.distributed.LocalCluster`` on 127.0.0.1 with one single-threaded
worker process per core (``--workers``), or any running scheduler (``--scheduler``). The two FMUs
travel with the work: the client reads the .fmu files and scatters their bytes once to every
worker (``Client.scatter(broadcast=True)``); a worker writes them to its temporary directory (named
by their SHA-256) before its first point, so the workers need no shared file system and no
checkout, only this package and its pinned dependencies.

Output: ``DIR/sweep.csv``, one row per point, appended (and flushed) as each point finishes: the
swept values, ``status`` (ok or error), the stability verdict, RMS and max |e| over the last 20 %
of the run, final z+/z-, the 2 % band times of z+/z-, the convergence time ``t_conv_s``
(``convergence_time``), the verdict's measures, the wall time on the worker and the error
message of a failed point. A point that raises (a value the FMU refuses, a failed step) is
recorded with ``status=error`` and its message; the other points go on, and the command exits with
status 1 at the end. A rerun with the same ``--out`` skips the points that already have an ``ok``
row for the same scenario, t-end and step, and runs the others again (failed points included).

Stability verdict (``stability_verdict``). W is the last 20 % of the run, P the path period
(measured from v_ref: the time between the last two starts of a retraction, 35.67 s by default),
and each adaptive state z is sampled once per period in W at the phase of the run's end
(z(T), z(T - P), ...):
* ``diverged``: a non-finite e or z anywhere, or max |e| over W above 0.25 m (more than half the
  path's travel; a loop with no feedforward at all lags by about 0.11 m);
* ``too_short``: fewer than two per-period samples in W or two periods in the run (T < 5 P =
  178 s with the default path);
* ``converged``: the per-period samples of each state differ by at most 2 % of |z(T)| (the
  "drift"), and e is periodic with the path: the RMS of e(t) - e(t - P) over the last period is at
  most 10 % of the RMS of e over it (the "defect"), or at most 0.5 mm (a third of the best RMS
  error of 1.6 mm: a slowly settling state changes a small e by more than 10 % per period). A
  ripple of z within each period (the states adapt during every move and rest in the dwells) of
  up to 50 % of |z(T)| is allowed: that is a steady state locked to the path; it is reported as
  ``z_ripple_pct`` (max - min over the last period relative to |z(T)|);
* ``unsettled``: not converged, and only two samples (W < 2 P, T < 10 P = 357 s): too short to
  tell drift from oscillation;
* ``drifting``: not converged, and every state that drifts by more than 2 % does so monotonically
  over the samples: still adapting, a longer run may converge;
* ``oscillating``: anything else: a state that goes up and down from period to period by more
  than 2 %, settled states with an e that is not periodic with the path (a limit cycle of its
  own), or a state whose ripple within each period exceeds 50 % of its value (it follows every
  move instead of estimating a gain).
"""

from __future__ import annotations

import contextlib
import csv
import hashlib
import itertools
import math
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from . import CTRL_FMU, PLANT_FMU
from .errors import UserError

ROW_METRICS = ["status", "verdict", "rms_e_mm", "max_abs_e_mm", "z_ff_pos_final", "z_ff_neg_final", "ff_share_pct",
               "t_band_z_pos_s", "t_band_z_neg_s", "t_conv_s", "z_drift_pct", "z_ripple_pct", "e_period_defect_pct",
               "wall_time_s", "worker", "engine", "error"]
ENGINES = ("container", "python")  # engine.py (the toolbox's container, the default) or cosim.py (our master)
Z_TOL = 0.02  # states: max - min over W relative to |z(T)|
E_PERIODIC_TOL = 0.10  # e(t) - e(t-P) over the last period, relative RMS ...
E_PERIODIC_FLOOR = 0.5e-3  # m ... unless below 0.5 mm RMS (a third of the best RMS error, 1.6 mm)
Z_RIPPLE_MAX = 0.5  # a state swinging by more than half its value within every period
E_DIVERGED = 0.25  # m, max |e| over W: more than half the path's 0.46 m travel
WINDOW = 0.2  # the last 20 % of the run


# ---- the verdict ------------------------------------------------------------------------------
def path_period(t, v_ref):
    """Time between the last two starts of a retraction (v_ref from 0 to < 0), or nan."""
    starts = t[1:][(v_ref[:-1] == 0.0) & (v_ref[1:] < 0.0)]
    return float(starts[-1] - starts[-2]) if len(starts) >= 2 else math.nan


def stability_verdict(t, e, z_pos, z_neg, v_ref):
    """(verdict, z drift, z ripple, e periodicity defect), the last three as fractions; see the
    module docstring for the definition."""
    t, e = np.asarray(t), np.asarray(e)
    zs = [np.asarray(z_pos), np.asarray(z_neg)]
    nan = math.nan
    if not (np.all(np.isfinite(e)) and all(np.all(np.isfinite(z)) for z in zs)):
        return "diverged", nan, nan, nan
    w = t >= t[-1] - WINDOW * (t[-1] - t[0])
    if float(np.max(np.abs(e[w]))) > E_DIVERGED:
        return "diverged", nan, nan, nan
    P = path_period(t, np.asarray(v_ref))
    if not math.isfinite(P):
        return "too_short", nan, nan, nan
    dt = t[1] - t[0]
    k = int(round(P / dt))
    idx = np.arange(len(t) - 1, -1, -k)  # one sample per period, at the phase of the run's end
    idx = idx[w[idx]][::-1]
    if len(idx) < 2 or len(t) <= 2 * k:
        return "too_short", nan, nan, nan

    def rel(a, z_end):
        return 0.0 if a == 0.0 else (a / abs(z_end) if z_end != 0 else math.inf)

    drift = [rel(float(np.ptp(z[idx])), z[-1]) for z in zs]
    ripple = max(rel(float(np.ptp(z[-k:])), z[-1]) for z in zs)
    last, prev = e[-k:], e[-2 * k:-k]
    rms = float(np.sqrt(np.mean(last**2)))
    change = float(np.sqrt(np.mean((last - prev) ** 2)))
    defect = change / rms if rms > 0 else 0.0
    periodic = defect <= E_PERIODIC_TOL or change <= E_PERIODIC_FLOOR
    zd = max(drift)
    if zd <= Z_TOL and periodic:
        # locked to the path; but a state that swings by more than half its value in every period
        # no longer estimates a gain, it follows each move: an oscillation locked to the path
        return ("converged" if ripple <= Z_RIPPLE_MAX else "oscillating"), zd, ripple, defect
    if len(idx) < 3:
        return "unsettled", zd, ripple, defect
    moving = [z for z, d in zip(zs, drift) if d > Z_TOL]
    if moving and all(np.all(np.diff(z[idx]) > 0) or np.all(np.diff(z[idx]) < 0) for z in moving):
        return "drifting", zd, ripple, defect
    return "oscillating", zd, ripple, defect


def convergence_time(t, z_pos, z_neg, v_ref, band=Z_TOL):
    """The time from which on the per-period samples of both states (z(T - kP), k = 0, 1, ...) stay
    within ``band`` of their final value z(T); nan without a path period. Unlike the 2 % band of
    z itself this ignores the ripple within each period, which at high gains exceeds 2 %."""
    t = np.asarray(t)
    P = path_period(t, np.asarray(v_ref))
    if not math.isfinite(P):
        return math.nan
    k = int(round(P / (t[1] - t[0])))
    idx = np.arange(len(t) - 1, -1, -k)[::-1]
    out = t[idx[0]]
    for z in (np.asarray(z_pos), np.asarray(z_neg)):
        zi = z[idx]
        outside = np.abs(zi - z[-1]) > band * abs(z[-1])
        if outside.any():
            j = int(np.flatnonzero(outside)[-1])
            out = max(out, t[idx[j + 1]] if j + 1 < len(idx) else math.nan)
    return float(out)


# ---- one point, on a worker -------------------------------------------------------------------
_FMU_CACHE: dict = {}


def _local_fmus(blobs):
    """The scattered FMU bytes as files in this worker's temporary directory (once per content)."""
    out = {}
    for key, (name, data) in blobs.items():
        digest = hashlib.sha256(data).hexdigest()[:16]
        path = _FMU_CACHE.get(digest)
        if path is None or not Path(path).is_file():
            d = Path(tempfile.gettempdir()) / f"knuckle_cosim_fmus_{digest}"
            d.mkdir(exist_ok=True)
            path = d / name
            if not path.is_file():
                tmp = d / f".{name}.{os.getpid()}"
                tmp.write_bytes(data)
                tmp.replace(path)
            _FMU_CACHE[digest] = str(path)
        out[key] = Path(path)
    return out


def run_point(point, blobs):
    """Run one grid point (a Dask task); never raises: a failure is a row with status=error."""
    from . import metrics
    from .cosim import run_closed_loop

    row = dict(point["key"])
    row["worker"] = f"{os.uname().nodename}:{os.getpid()}"
    t0 = time.perf_counter()
    try:
        fmus = _local_fmus(blobs)
        T = point["t_end"]
        row["engine"] = point.get("engine", "container")
        if row["engine"] == "container":
            from .engine import engine_for

            res = engine_for(fmus["ctrl"], fmus["plant"]).run(point["ctrl"], point["plant"], T, point["h"],
                                                               label="sweep")
        else:
            res = run_closed_loop(point["ctrl"], point["plant"], t_end=T, h=point["h"], ctrl_fmu=fmus["ctrl"],
                                  plant_fmu=fmus["plant"], label="sweep")
        m = metrics.compute(res, window=((1 - WINDOW) * T, T))
        e = res.ctrl["e"]
        if res.extra.get("span_start"):  # the engine's window mode: no e before its span (NaN there)
            e = e.copy()
            e[:res.extra["span_start"]] = 0.0
        verdict, drift, ripple, defect = stability_verdict(res.t, e, res.ctrl["z_ff_pos"], res.ctrl["z_ff_neg"],
                                                           res.ctrl["v_ref"])
        row.update(status="ok", verdict=verdict, rms_e_mm=m["rms_e_mm"], max_abs_e_mm=m["max_abs_e_mm"],
                   z_ff_pos_final=m["z_ff_pos_final"], z_ff_neg_final=m["z_ff_neg_final"],
                   ff_share_pct=m["ff_share_pct"],
                   t_band_z_pos_s=m["t_band_z_pos_s"], t_band_z_neg_s=m["t_band_z_neg_s"],
                   t_conv_s=convergence_time(res.t, res.ctrl["z_ff_pos"], res.ctrl["z_ff_neg"], res.ctrl["v_ref"]),
                   z_drift_pct=100 * drift, z_ripple_pct=100 * ripple, e_period_defect_pct=100 * defect,
                   error="")
    except Exception as exc:  # recorded, the sweep goes on
        row.update(status="error", verdict="failed", error=f"{type(exc).__name__}: {exc}".replace("\n", " "))
    row["wall_time_s"] = time.perf_counter() - t0
    return row


# ---- the grid, on the client ------------------------------------------------------------------
def _variables(path):
    from fmpy.model_description import read_model_description

    return {v.name for v in read_model_description(str(path)).modelVariables}


def parse_params(items, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU):
    """['gamma_mit=10,100', 'plant.K_in=1,1.2'] -> [(column, side, name, [values as text])]."""
    names = {"ctrl": _variables(ctrl_fmu), "plant": _variables(plant_fmu)}
    out = []
    for it in items:
        if "=" not in it:
            raise UserError(f"--param {it!r}: expected NAME=v1,v2,...")
        col, vals = (s.strip() for s in it.split("=", 1))
        values = [v.strip() for v in vals.split(",") if v.strip()]
        if not values:
            raise UserError(f"--param {it!r}: no values")
        if len(set(values)) != len(values):
            raise UserError(f"--param {it!r}: a value is repeated")
        side, name = (col.split(".", 1) if "." in col else (None, col))
        if side is not None and side not in names:
            raise UserError(f"--param {it!r}: prefix must be ctrl. or plant.")
        found = [s for s in names if name in names[s] and (side is None or s == side)]
        if not found:
            raise UserError(f"--param {it!r}: no variable {name!r} in either FMU "
                            f"(see: python -m knuckle_cosim run --list)")
        if len(found) > 1:
            raise UserError(f"--param {it!r}: {name!r} is in both FMUs; write ctrl.{name} or plant.{name}")
        if any(c == col for c, *_ in out):
            raise UserError(f"--param {col} given twice")
        out.append((col, found[0], name, values))
    if not out:
        raise UserError("give at least one --param NAME=v1,v2,...")
    return out


def grid(params, scenario, t_end, h):
    """Every point of the Cartesian product, each with its key (scenario, t_end, h, swept values)."""
    from .scenarios import SCENARIOS

    if scenario not in SCENARIOS:
        raise UserError(f"--scenario {scenario}: allowed: {', '.join(SCENARIOS)}")
    points = []
    for combo in itertools.product(*(p[3] for p in params)):
        ctrl = dict(SCENARIOS[scenario]["ctrl"])
        plant = dict(SCENARIOS[scenario]["plant"])
        key = {"scenario": scenario, "t_end_s": repr(float(t_end)), "h_s": repr(float(h))}
        for (col, side, name, _), v in zip(params, combo):
            (ctrl if side == "ctrl" else plant)[name] = v
            key[col] = v
        points.append({"key": key, "ctrl": ctrl, "plant": plant, "t_end": float(t_end), "h": float(h)})
    return points


def _key(row, cols):
    return tuple(str(row.get(c, "")) for c in cols)


def _fmt(v):
    if isinstance(v, float):
        return "nan" if v != v else f"{v:.10g}"
    return str(v)


@contextlib.contextmanager
def dask_client(workers=None, scheduler=None):
    """A dask.distributed Client: on ``scheduler`` if given, else on a LocalCluster on 127.0.0.1
    with ``workers`` single-threaded worker processes (default: the cores available)."""
    from dask.distributed import Client, LocalCluster

    from .scenarios import default_workers

    def forget(client):
        for k in [k for k in _SCATTERED if k[1] == client.id]:
            del _SCATTERED[k]

    if scheduler:
        with Client(scheduler, timeout="20s") as client:
            try:
                yield client
            finally:
                forget(client)
        return
    n = workers or default_workers()
    # dashboard_address: the scheduler's HTTP server on a free loopback port (with None it takes
    # 8787, which another engineer's cluster may hold)
    with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0", silence_logs=40) as cluster, Client(cluster) as client:
        try:
            yield client
        finally:
            forget(client)


_SCATTERED: dict = {}


def _scattered(client, blobs):
    """The FMU bytes scattered to every worker once per client and content, the future kept for
    the client's life. (A second scatter of the same bytes on one client hung the run with
    distributed 2026.11.0, with and without hash=False: no task reached a worker.)"""
    digest = hashlib.sha256(b"".join(data for _, data in blobs.values())).hexdigest()
    key = (id(client), client.id, digest)
    if key not in _SCATTERED:
        _SCATTERED[key] = client.scatter(blobs, broadcast=True)
    return _SCATTERED[key]


def run_points(points, key_cols, csv_path, client, progress=True, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU,
               engine="container"):
    """Run ``points`` (dicts with key, ctrl, plant, t_end, h) on ``client`` with ``engine`` (one of
    ENGINES); rows appended to
    ``csv_path`` as they finish, points with an ok row of the same key skipped. Returns (rows of
    this run, points skipped, wall time [s] from the first submitted point to the last result)."""
    from dask.distributed import as_completed
    from tqdm import tqdm

    header = key_cols + ROW_METRICS
    csv_path = Path(csv_path)
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    kept = []
    if csv_path.is_file():
        with open(csv_path, newline="") as f:
            old = list(csv.DictReader(f))
        if old and set(key_cols) - set(old[0]):
            raise UserError(f"{csv_path} holds a sweep over other parameters "
                            f"({', '.join(k for k in old[0] if k not in ROW_METRICS)}); use another --out")
        kept = [r for r in old if r.get("status") == "ok"]  # failed points run again
    done = {_key(r, key_cols) for r in kept}
    todo = [p for p in points if _key(p["key"], key_cols) not in done]
    # rewrite: the ok rows of earlier runs (in any column order), then this run's rows appended
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore")
        w.writeheader()
        w.writerows(kept)
    skipped = len(points) - len(todo)
    if not todo:
        return [], skipped, 0.0
    for f in (ctrl_fmu, plant_fmu):
        if not Path(f).is_file():
            raise UserError(f"FMU not found: {f} (build it with: bash scripts/build_fmus.sh)")
    blobs = {"ctrl": (Path(ctrl_fmu).name, Path(ctrl_fmu).read_bytes()),
             "plant": (Path(plant_fmu).name, Path(plant_fmu).read_bytes())}
    client.wait_for_workers(1, timeout=60)
    blob_f = _scattered(client, blobs)
    rows = []
    wall0 = time.perf_counter()
    if engine not in ENGINES:
        raise UserError(f"--engine {engine}: allowed: {', '.join(ENGINES)}")
    futures = [client.submit(run_point, {**p, "engine": engine}, blob_f, pure=False) for p in todo]
    live = progress and sys.stderr.isatty()
    bar = tqdm(total=len(points), initial=skipped, desc="points", unit="pt", disable=not live,
               file=sys.stderr, dynamic_ncols=True)
    swept = [c for c in key_cols if c not in ("scenario", "t_end_s", "h_s")]
    with open(csv_path, "a", newline="") as f, bar:
        w = csv.DictWriter(f, fieldnames=header, extrasaction="ignore")
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except Exception as exc:  # the worker itself was lost
                row = dict(todo[futures.index(fut)]["key"], status="error", verdict="failed",
                           error=f"{type(exc).__name__}: {exc}".replace("\n", " "))
            rows.append(row)
            w.writerow({k: _fmt(v) for k, v in row.items()})
            f.flush()
            bar.update(1)
            if progress and not live:
                print(f"[{skipped + len(rows)}/{len(points)}] "
                      + " ".join(f"{c}={row[c]}" for c in swept)
                      + f": {row['status']}, {row.get('verdict')}"
                      + (f", RMS e {row['rms_e_mm']:.3f} mm" if row["status"] == "ok" else f": {row['error']}"),
                      flush=True)
    return rows, skipped, time.perf_counter() - wall0


def run_sweep(params, scenario="nominal", t_end=200.0, h=1e-3, out=Path("results/sweep"), workers=None,
              scheduler=None, progress=True, ctrl_fmu=CTRL_FMU, plant_fmu=PLANT_FMU, engine="container"):
    """The grid of ``params`` on Dask into ``out/sweep.csv``; returns what ``run_points`` does."""
    points = grid(params, scenario, t_end, h)
    key_cols = ["scenario", "t_end_s", "h_s"] + [p[0] for p in params]
    csv_path = Path(out) / "sweep.csv"
    # nothing to do: no cluster is started
    if csv_path.is_file():
        with open(csv_path, newline="") as f:
            old = list(csv.DictReader(f))
        done = {_key(r, key_cols) for r in old if r.get("status") == "ok"}
        if all(_key(p["key"], key_cols) in done for p in points):
            return run_points(points, key_cols, csv_path, None, progress, ctrl_fmu, plant_fmu, engine)
    with dask_client(workers, scheduler) as client:
        return run_points(points, key_cols, csv_path, client, progress, ctrl_fmu, plant_fmu, engine)


def add_arguments(ap):
    ap.add_argument("--param", action="append", default=[], metavar="NAME=v1,v2,...",
                    help="a swept parameter of either FMU (ctrl.NAME / plant.NAME if ambiguous); repeat for a grid")
    ap.add_argument("--scenario", default="nominal", help="base scenario: nominal or lab (default nominal)")
    ap.add_argument("--t-end", type=float, default=200.0, help="simulated time per point [s] (default 200)")
    ap.add_argument("--h", type=float, default=1e-3, help="communication step [s] (default 1e-3)")
    ap.add_argument("--out", type=Path, required=True, help="output directory: DIR/sweep.csv")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, help="LocalCluster worker processes (default: the cores available)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="address of a running dask scheduler, e.g. tcp://127.0.0.1:8786")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar or per-point lines")
    add_engine_argument(ap)


def add_engine_argument(ap):
    ap.add_argument("--engine", choices=ENGINES, default="container",
                    help="container: each point inside the FMU Manipulation Toolbox's container (default); "
                         "python: our fmpy master (knuckle_cosim.cosim); the same rows to the last bit")


def run(a):
    if a.workers is not None and a.workers < 1:
        raise UserError(f"--workers {a.workers}: must be >= 1")
    params = parse_params(a.param)
    rows, skipped, wall = run_sweep(params, a.scenario, a.t_end, a.h, a.out, a.workers, a.scheduler,
                                    progress=not a.no_progress, engine=a.engine)
    failed = [r for r in rows if r["status"] != "ok"]
    where = f"scheduler {a.scheduler}" if a.scheduler else f"LocalCluster, {a.workers or 'all'} workers"
    rate = 60.0 * len(rows) / wall if wall > 0 else math.nan
    print(f"sweep: {len(rows)} points run ({where}), {skipped} skipped as done, {len(failed)} failed; "
          f"wall {wall:.1f} s, {rate:.1f} runs/min; rows in {Path(a.out) / 'sweep.csv'}")
    if failed:
        for r in failed[:5]:
            print(f"  failed: {' '.join(f'{k}={v}' for k, v in r.items() if k not in ROW_METRICS)}: {r['error']}",
                  file=sys.stderr)
        return 1
    return 0
